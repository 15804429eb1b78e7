// Hand-made 2D labels of recorded frames, and a track scored against them.
//
// labels.csv has the columns frame,point,u,v: one row per labelled point, in
// depth-image pixels (u right, v down, pixel centres at whole numbers), with
// point one of the tracker's names (thumb_tip, index_tip, ..., palm_center,
// wrist_radial, wrist_ulnar); a row `frame,none,,` says the frame shows no
// hand. Frames without rows are not labelled.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "core/csv.h"
#include "tracking/evaluation.h"

namespace depthgrasp {

struct PixelLabels {
  // Labelled frames and their points; an empty map is a frame without a hand.
  std::map<int64_t, std::map<std::string, cv::Point2d>> frames;
  // Throws DataError naming the file and line of a bad row.
  static PixelLabels Read(const std::filesystem::path& path);
};

// Per labelled point: the tracker's pixel against the label's.
struct LabelPointScore {
  int64_t labelled = 0;    // frames with this point labelled
  int64_t with_depth = 0;  // ... and depth at the label (scored in 3D)
  int64_t reported = 0;    // ... and the track tracked the hand and reported the point
  ErrorStats error_px;     // over `reported`
};

struct LabelScore {
  int64_t hand_frames = 0, hand_frames_tracked = 0;  // frames labelled with a hand
  int64_t none_frames = 0, false_hands = 0;          // frames labelled without; tracked there
  std::map<std::string, LabelPointScore> points;
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// The depth (m) near a labelled pixel: the front surface (the 25th percentile
// of the valid depths within 2 px), as a hand's edge pixel may look past it;
// NaN where none of them has depth.
double DepthNearPixel(const cv::Mat1f& depth_m, cv::Point2d pixel);

// Scores `track` (track.csv) against `labels` in pixels, and writes the labels
// as a groundtruth.csv table for every frame of the track (the labelled
// pixels back-projected through depth_at(frame) with `camera`; points without
// depth not visible) for EvaluateTrack's 3D errors. Throws DataError for a
// labelled frame the track does not hold.
LabelScore ScoreLabels(const CsvTable& track, const PixelLabels& labels,
                       const PinholeCamera& camera,
                       const std::function<cv::Mat1f(int64_t frame)>& depth_at,
                       std::string* groundtruth_csv);

}  // namespace depthgrasp
