// `depthgrasp track` and `depthgrasp evaluate`: a tracker over a recording, and
// its accuracy against groundtruth.csv.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "io/open_recording.h"
#include "tracking/evaluation.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct TrackOptions {
  std::filesystem::path input;     // recording
  std::string calibration;         // calibration YAML or preset:NAME
  std::filesystem::path output;    // folder: track.csv, summary.json, calibration.yaml, overlay
  TrackerOptions tracker;
  bool overlay = false;            // overlay.avi (MJPEG) of the tracking window
  int overlay_png_every = 0;       // also PNG frames, every N-th frame (0 = none)
  bool overwrite = false;
  bool skip_bad_frames = false;
  RecordingOptions recording;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct TrackSummary {
  int64_t frames = 0;
  std::map<std::string, int64_t> status_counts;
  double cpu_ms_median = 0, cpu_ms_p99 = 0;
  double seconds = 0;
  std::vector<std::pair<int64_t, std::string>> skipped;
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

TrackSummary RunTrack(const TrackOptions& options);

// Header and one row of track.csv.
std::string TrackCsvHeader(const std::vector<std::string>& points);
std::string TrackCsvRow(const TrackFrame& frame, const std::vector<std::string>& points);

struct EvaluateOptions {
  std::filesystem::path track;        // folder written by track
  std::filesystem::path groundtruth;  // groundtruth.csv
  std::filesystem::path output;       // evaluation.json, errors.csv
  bool overwrite = false;
};

Evaluation RunEvaluate(const EvaluateOptions& options);

}  // namespace depthgrasp
