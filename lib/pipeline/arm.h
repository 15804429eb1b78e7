// `depthgrasp arm`: the two-joint arm follows one tracked point, from a track
// folder (track.csv), a recording (tracked here), or a skeleton's joints CSV
// (forward mode). Writes angles.csv, angles.png and summary.json (and, from a
// recording, track.csv); with a serial device, sends each frame's 2-byte packet.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/app_run.h"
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

ArmSummary RunArm(const ArmRunOptions& options);

}  // namespace depthgrasp
