// Trackers behind one interface: frames in, filtered points with a status out.
// HandTracker is the source paper's pipeline (HandDetector + Kalman); the
// ClosestPointTracker follows the nearest surface, as the second source paper does.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "camera/calibration.h"
#include "camera/depth_frame.h"
#include "core/frame.h"
#include "tracking/background.h"
#include "tracking/hand_detector.h"
#include "tracking/kalman.h"

namespace depthgrasp {

class Tracker {
 public:
  virtual ~Tracker() = default;
  // Points this tracker reports, in CSV column order.
  virtual std::vector<std::string> PointNames() const = 0;
  // One frame: its raw data, and its depth through the calibration's table
  // (computed by the first step that needs all of it).
  virtual TrackFrame Process(const DepthFrame& frame) = 0;
  // Features of the last frame (for overlays); may be empty.
  virtual const HandObservation& last_observation() const = 0;
  // The metric depth the last frame was searched in: with a learned background,
  // the closest tracker's holds the foreground only, the hand tracker's the
  // whole frame (its detector is given the foreground as a mask). Empty while
  // the background is being learned, and where the tracker worked on the raw
  // codes directly.
  virtual const cv::Mat1f& last_depth() const = 0;
};

struct TrackerOptions {
  std::string kind = "hand";  // hand | closest
  HandDetectorOptions detector;
  KalmanOptions kalman;
  int closest_pixels = 60;         // closest tracker: nearest pixels averaged
  double closest_min_blob_m2 = 0;  // closest tracker: connected surfaces smaller than this
                                   // (metric area seen by the camera) are noise
  BackgroundOptions background;    // static scene learned first; then only foreground is tracked
  // The images are mirrored left to right (as OpenNI records by default): the
  // hand reported (TrackFrame::chirality) is the other one.
  bool mirrored = false;

  bool Check(std::string* error) const;
  // Every setting, with the filter's clock.
  nlohmann::json ToJson() const;
};

// The reasons a frame the background learns from gives for its lack of a
// hand: the hand tracker learns it, and says whether a hand was in view.
inline constexpr const char* kLearning = "the background learns this frame";
inline constexpr const char* kHandWhileLearning = "a hand in view while the background learns";

std::unique_ptr<Tracker> MakeTracker(const Calibration& calibration, const TrackerOptions& options);

}  // namespace depthgrasp
