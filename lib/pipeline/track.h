// `depthgrasp track` and `depthgrasp evaluate`: a tracker over a recording, and
// its accuracy against groundtruth.csv.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "camera/calibration.h"
#include "camera/depth_model.h"
#include "io/open_recording.h"
#include "tracking/evaluation.h"
#include "tracking/labels.h"
#include "tracking/session.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct TrackOptions {
  std::filesystem::path input;   // recording
  std::string calibration;       // calibration YAML or preset:NAME
  std::filesystem::path output;  // folder: track.csv, summary.json, calibration.yaml, overlay
  TrackerOptions tracker;
  TrackOutputOptions outputs;  // overlay video and PNGs
  bool overwrite = false;
  bool skip_bad_frames = false;
  RecordingOptions recording;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

TrackSummary RunTrack(const TrackOptions& options);

struct EvaluateOptions {
  std::filesystem::path track;        // folder written by track
  std::filesystem::path groundtruth;  // groundtruth.csv (3D truth) ...
  std::filesystem::path labels;       // ... or labels.csv (2D pixel labels, tracking/labels.h)
  std::filesystem::path input;        // with labels: the recording (default: the track's own input)
  std::filesystem::path output;       // evaluation.json, errors.csv
  bool overwrite = false;
  bool Check(std::string* error) const;
  // The inputs (evaluation.json's "options").
  nlohmann::json ToJson() const;
};

// With labels, their score goes to *labels_score (if given) and evaluation.json
// "labels"; the 3D errors are through the depth at the labelled pixels.
Evaluation RunEvaluate(const EvaluateOptions& options, LabelScore* labels_score = nullptr);

}  // namespace depthgrasp
