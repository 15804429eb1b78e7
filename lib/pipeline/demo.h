// `depthgrasp demo`: the whole pipeline on built-in synthetic data. A synthetic
// Kinect is calibrated from chessboard captures; the paper's pinch experiment
// is rendered, converted, tracked and scored through that fitted calibration;
// the tracked fingertips (and the ground truth) drive the grasp simulation.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "camera/calibration.h"
#include "haptics/driver.h"
#include "pipeline/calibrate.h"
#include "pipeline/convert.h"
#include "pipeline/track.h"
#include "tracking/evaluation.h"

namespace depthgrasp {

struct DemoOptions {
  std::filesystem::path output = "out/demo";  // every step's folder and summary.json
  bool overwrite = false;
  bool figures = true;  // draw the figures (Debian's python3-matplotlib)
  std::function<void(const std::string&)> on_stage;  // told as each long step starts; may be empty

  nlohmann::json ToJson() const;
};

struct DemoSummary {
  std::filesystem::path calibration_file, recording, clouds, track, evaluate, simulate_track,
      simulate_groundtruth;
  CalibrateReport calibration;
  Calibration truth;  // the rendering's calibration, against which the fit is judged
  int64_t recording_frames = 0;
  ConvertSummary convert;
  TrackSummary tracking;
  Evaluation evaluation;
  haptics::GraspSummary from_track, from_groundtruth;
  std::string figures;  // their folder, "skipped" or why they failed
  // Where each result is, with its headline figures (the calibration beside the truth).
  std::string Report() const;
  nlohmann::json ToJson() const;
};

DemoSummary RunDemo(const DemoOptions& options);

}  // namespace depthgrasp
