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

#include "apps/pen.h"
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
  // The closest-point tracker with a filter for a pen: its measurements are
  // the mean of the nearest pixels, steadier than a hand's contour points.
  static TrackerOptions PenTrackerDefaults();
};

struct PenSummary {
  int64_t frames = 0;
  int strokes = 0;
  int64_t pen_points = 0;  // frames with the pen down
  double ink_m = 0;        // total stroke length
  nlohmann::json zones = nlohmann::json::object();
  std::optional<PenScore> score;
  TrackSummary track;
  double seconds = 0;
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

PenSummary RunPen(const PenRunOptions& options);

}  // namespace depthgrasp
