// What a tracker reports for one frame. Points are named as in groundtruth.csv
// (thumb_tip, index_tip, middle_tip, ring_tip, pinky_tip, palm_center,
// wrist_radial, wrist_ulnar; the closest-point tracker reports "closest"), in
// metres in the depth camera frame, with the definitions of datasets/README.md.
#pragma once

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/point_state.h"

namespace depthgrasp {

// The hand's named points, in the order the track, the evaluation and the
// labels list them.
inline const std::vector<std::string>& HandPointNames() {
  static const std::vector<std::string> names = {"thumb_tip",    "index_tip",  "middle_tip",
                                                 "ring_tip",     "pinky_tip",  "palm_center",
                                                 "wrist_radial", "wrist_ulnar"};
  return names;
}

enum class TrackStatus {
  kTracked,   // measured this frame
  kCoasting,  // not measured this frame; filtered points are predictions
  kPalm,      // a tracked hand's palm measured this frame, its fingertips not (fingers closed)
  kLost,      // a tracked hand is still in the band, but neither fingertips nor palm are measured
  kNoHand,    // nothing hand-like (a palm with fingertips) in the depth band
};
// Every status, in the order above.
inline constexpr TrackStatus kTrackStatuses[] = {TrackStatus::kTracked, TrackStatus::kCoasting,
                                                 TrackStatus::kPalm, TrackStatus::kLost,
                                                 TrackStatus::kNoHand};
const char* ToString(TrackStatus status);
// The status a track.csv row spells (as ToString writes it), if it is one.
std::optional<TrackStatus> ParseTrackStatus(const std::string& text);
// Whether the hand's palm was measured in a frame of this status: with its
// fingertips (tracked), or alone, the fingers closed (palm).
inline bool PalmMeasured(TrackStatus s) {
  return s == TrackStatus::kTracked || s == TrackStatus::kPalm;
}

struct PointObservation {
  cv::Point2f pixel;     // where it was found in the depth image
  cv::Vec3d position_m;  // unfiltered 3D position
};

// The 2D features behind an observation, for overlays and debugging.
struct HandFeatures {
  cv::Rect bounding_box;
  std::vector<cv::Point> contour, hull;
  std::vector<cv::Vec4i> defects;  // start, end, farthest index into contour, depth * 256
  cv::Point2f circle_centre;
  float circle_radius = 0;
  cv::RotatedRect oriented_box;
  cv::Point2f palm_pixel;
  float palm_radius_px = 0;
  double band_near_m = 0, band_far_m = 0;
  cv::Vec3d box_min_m{0, 0, 0}, box_max_m{0, 0, 0};  // the hand's 3D bounding box (camera frame)
};

// Thumb and index as the tracker last saw them (the ends of their outlines,
// pixels), to keep identities over time.
struct IdentityHint {
  cv::Point2f thumb, index;
  // Frames in a row that the hand's shape has clearly said the other way round
  // (a wrong start, kept since): after a few, the shape wins.
  int contradicted = 0;
  // Whether the shape has ever clearly said these identities (by the
  // detector's identity margin). One never borne out, taken where it was
  // unclear, gives way to the first frame that clearly says otherwise.
  bool borne_out = true;
  double thumb_depth_m = NAN;  // the thumb tip's depth (NaN: not known)
};

struct HandObservation {
  bool hand_found = false;
  // Why no thumb and index were found (empty when they were): the first test
  // the frame failed, e.g. "no palm-sized region" for a table edge or a body.
  std::string rejected;
  std::map<std::string, PointObservation> points;  // only points that were found
  std::optional<IdentityHint> identity;            // with thumb and index
  HandFeatures features;
};

// A filtered frame: status and, per point, the filtered and raw estimates.
struct TrackedPoint {
  std::optional<PointState> filtered;  // the filter's, at the frame's t_s
  std::optional<cv::Vec3d> raw_m;
  std::optional<cv::Point2f> pixel;
  std::optional<cv::Vec3d> FilteredPosition() const {
    return filtered ? std::optional(filtered->position_m) : std::nullopt;
  }
};

struct TrackFrame {
  int64_t frame = 0;
  uint32_t device_ts = 0;
  double host_s = 0;
  double t_s =
      0;  // the filter's clock: device clock unwrapped, seconds since the run's first frame
  TrackStatus status = TrackStatus::kNoHand;
  // The track's hand as decided so far (ChiralityVote): +1 right, -1 left, 0 not yet.
  int chirality = 0;
  std::map<std::string, TrackedPoint> points;
  double cpu_ms = 0;
};

// A chirality's name, as track.csv, summary.json and the overlay write it:
// "right" (> 0), "left" (< 0) or "" (not decided).
inline const char* HandName(int chirality) {
  return chirality > 0 ? "right" : chirality < 0 ? "left" : "";
}

}  // namespace depthgrasp
