// `depthgrasp arm`: the two-joint arm follows one tracked point, from a track
// folder (track.csv), a recording (tracked here), or a skeleton's joints CSV
// (forward mode). Writes angles.csv, angles.png and summary.json (and, from a
// recording, track.csv); with a serial device, sends each frame's 2-byte packet.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/arm.h"
#include "io/open_recording.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct ArmRunOptions {
  std::filesystem::path track;   // a folder written by track, or
  std::filesystem::path input;   // a recording (needs calibration), or
  std::filesystem::path joints;  // frame, shoulder_x..z, elbow_x..z, hand_x..z [, neck_*, hip_*]
  std::string calibration;       // with input: calibration YAML or preset:NAME
  std::filesystem::path output;
  std::string point = "palm_center";  // the tracked point followed (a track.csv point name)
  ArmOptions arm;
  std::filesystem::path servo_calibration;  // YAML of pulse widths; default the Servo library's
  std::string serial;                       // device to send packets to; empty = none
  int baud = 9600;
  bool realtime = false;   // send at the recording's pace (always so on a serial link)
  TrackerOptions tracker;  // with input
  bool overwrite = false;
  RecordingOptions recording;
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct ArmSummary {
  int64_t frames = 0, with_point = 0, unreachable = 0;
  int64_t packets_sent = 0, packets_dropped = 0;
  double shoulder_min_deg = 0, shoulder_max_deg = 0, elbow_min_deg = 0, elbow_max_deg = 0;
  double seconds = 0;
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

ArmSummary RunArm(const ArmRunOptions& options);

}  // namespace depthgrasp
