// `depthgrasp gestures`: robot commands from hand gestures over a recording
// (tracked here with the hand tracker) or a track folder. Writes events.csv
// and summary.json (with a confusion matrix when labels are given); with an
// NXT serial device, sends each command's direct-command telegrams.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/app_run.h"
#include "io/open_recording.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct GesturesRunOptions {
  std::filesystem::path input;   // a recording (with calibration), or
  std::filesystem::path track;   // a folder written by track
  std::string calibration;       // calibration YAML or preset:NAME
  std::filesystem::path output;  // folder
  std::filesystem::path labels;  // optional gestures.csv: start_frame,end_frame,command
  GestureOptions gestures;
  TrackerOptions tracker;
  std::string nxt;  // serial device of the NXT (Bluetooth RFCOMM: /dev/rfcomm0); empty = none
  int baud = 115200;
  NxtOptions motors;
  bool overwrite = false;
  bool skip_bad_frames = false;
  RecordingOptions recording;
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

GesturesSummary RunGestures(const GesturesRunOptions& options);

}  // namespace depthgrasp
