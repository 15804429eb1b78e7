// `depthgrasp pen`: the invisible pen over a recording. The closest-point
// tracker (with its background model and filter) finds the pen; PenSession
// turns its points into strokes and zone counts. Writes track.csv,
// strokes.csv, zones.csv (with zones), drawing.svg and drawing.png (with the
// faint depth image it links, background.png), and summary.json.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/app_run.h"
#include "io/open_recording.h"
#include "tracking/session.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct PenRunOptions {
  std::filesystem::path input;   // recording
  std::string calibration;       // calibration YAML or preset:NAME
  std::filesystem::path output;  // folder
  TrackerOptions tracker = PenTrackerDefaults();
  PenOptions pen;
  std::filesystem::path truth;  // optional pen-truth.csv to score the strokes against
  bool overwrite = false;
  bool skip_bad_frames = false;
  RecordingOptions recording;
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

PenSummary RunPen(const PenRunOptions& options);

}  // namespace depthgrasp
