// `depthgrasp simulate`: thumb and index trajectories (a track or the ground
// truth) drive the grasp simulation at the haptic rate; fingertip positions
// between 30 Hz samples are the filter state's extrapolation, as in live mode.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "haptics/driver.h"

namespace depthgrasp {

struct SimulateOptions {
  std::filesystem::path track;        // folder written by track (track.csv), or
  std::filesystem::path groundtruth;  // a groundtruth.csv
  std::filesystem::path scenario;     // scenario JSON (cube, floor, haptics, gravity)
  std::filesystem::path output;       // object.csv, forces.csv, timing.csv, summary.json
  int decimation = 10;                // object/forces rows every N-th step
  std::string udp;                    // HOST:PORT to stream datagrams to; empty = none
  bool overwrite = false;
  double stiffness_n_per_m = 0;  // > 0 overrides the scenario's K
  double friction = -1;          // >= 0 overrides the scenario's mu

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Replays the track's filter state (positions and velocities at t_s, taken up
// at haptic_s where a live run recorded it) or filters the ground truth.
haptics::GraspSummary RunSimulate(const SimulateOptions& options);

}  // namespace depthgrasp
