// Tracker accuracy against groundtruth.csv: per point and overall 3D error (mm)
// and 2D error (px), detection rate, identity swaps, jitter raw vs filtered,
// filter lag and error against distance.
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "camera/pinhole.h"
#include "core/csv.h"
#include "core/stats.h"

namespace depthgrasp {

struct ErrorStats {
  int64_t count = 0;
  double mean = 0, median = 0, p95 = 0, max = 0;
  static ErrorStats Of(std::vector<double> values);
  nlohmann::json ToJson() const;
};

struct PointEvaluation {
  ErrorStats error_3d_mm, error_2d_px, raw_error_3d_mm;
  // The filtered error on the frames with a measurement: like for like with
  // raw_error_3d_mm (error_3d_mm also holds the frames the filter coasts through).
  ErrorStats measured_frames_error_3d_mm;
  // What the filter does to the error on those frames: filtered minus raw,
  // in median and p95, each with its 95 % interval (a bootstrap over runs of
  // kFilterEffectBlockFrames frames). An interval above zero: the filter is
  // worse than its measurements by more than the sequence's own scatter.
  QuantileDifference filter_effect_median_mm, filter_effect_p95_mm;
  int64_t frames_visible = 0, frames_detected = 0;
  double jitter_raw_mm = 0,
         jitter_filtered_mm = 0;  // median |p[t+1] - 2 p[t] + p[t-1]| (robust to jumps)
  double jitter_raw_mean_mm = 0, jitter_filtered_mean_mm = 0;  // the same, mean (jumps included)
  // The median jitter where the true point is at rest (under 1 cm/s), and how many frames that is.
  double jitter_rest_raw_mm = 0, jitter_rest_filtered_mm = 0;
  int64_t rest_frames = 0;
  int lag_frames = 0;  // shift of filtered vs truth that fits best
};

// Detection of both tips over the frames where both are visible at a distance
// (the tips' mean true z) in [from_m, to_m).
struct DetectionBin {
  double from_m, to_m;
  int64_t visible, detected;
};

struct Evaluation {
  std::map<std::string, PointEvaluation> points;
  ErrorStats tips_3d_mm;  // thumb and index together
  int64_t frames = 0;
  int64_t frames_both_tips_visible = 0, frames_both_tips_detected = 0;
  int64_t identity_swaps = 0;  // frames where thumb and index are exchanged
  // Frames where the thumb or the index is on another finger (swapped with
  // each other, or one taken for the middle, ring or little finger): more
  // than 15 mm from its own finger's truth and nearer another's.
  int64_t wrong_finger = 0;
  std::vector<std::pair<double, ErrorStats>> tips_error_by_distance;  // bin centre (m), stats
  std::vector<DetectionBin> detection_by_distance;                    // 25 cm bins, nearest first
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// Frames per bootstrap run for the filter's effect: half a second. The raw
// errors stay correlated over about 9 frames (median over the synthetic
// scenes, up to 30); the filtered-minus-raw differences over 1-4.
constexpr size_t kFilterEffectBlockFrames = 15;
constexpr int kFilterEffectResamples = 2000;

// One scored point of one frame (only frames where the point is visible are scored).
struct ErrorRow {
  int64_t frame;
  std::string point;
  double gt_z_m, error_3d_mm, error_2d_px;  // the filtered point's
  double raw_error_3d_mm = NAN;             // the measurement's; NaN where there is none
};

// Each point's 3D error over the frames (one panel per point that was scored),
// filtered and measured, for the figure beside errors.csv.
cv::Mat3b DrawErrorTraces(const std::vector<ErrorRow>& rows, int64_t frames);

// Throws DataError if the tables do not match frame for frame.
Evaluation EvaluateTrack(const CsvTable& track, const CsvTable& groundtruth,
                         const PinholeCamera& camera, std::vector<ErrorRow>* rows);

}  // namespace depthgrasp
