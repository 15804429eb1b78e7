// The source paper's heuristic hand detector, per frame, without memory: the
// hand is the nearest significant blob; its band of depth is segmented and
// cleaned, then contour, convex hull and convexity defects give the fingertips,
// the distance transform the palm centre, and the wrist line the wrist points.
// 3D points follow the ground truth's definitions (datasets/README.md). The
// stages are in tracking/hand/, one a file: segment, support_plane, palm,
// fingertips, identity, wrist.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "tracking/hand/fingertips.h"
#include "tracking/hand/identity.h"
#include "tracking/hand/palm.h"
#include "tracking/hand/segment.h"
#include "tracking/hand/stage.h"
#include "tracking/hand/support_plane.h"
#include "tracking/observation.h"

namespace depthgrasp {

// The options of each stage (tracking/hand/*.h), and the detector's own: how
// depth is sampled, and what makes a blob a hand between the stages.
struct HandDetectorOptions {
  hand::SegmentOptions segment;
  hand::SupportPlaneOptions support_plane;
  hand::PalmOptions palm;
  hand::FingertipOptions fingertips;
  hand::IdentityOptions identity;
  double depth_window_m = 0.012;  // side of the window depth is sampled in
  // What makes a blob a hand, in metric units (else the frame is no_hand and
  // the next nearest blob is tried, up to max_blobs):
  double min_hand_area_m2 = 0.002;  // its surface seen at its depth: a hand end-on (20-35 cm^2) ...
  double max_hand_area_m2 = 0.08;   // ... up to a hand and its forearm in the band
  double max_end_on_area_m2 = 0.02;  // fingers seen end-on (no valley, or the palm edge-on)
                                     // are a hand's only if the blob is no larger than a
                                     // hand seen face-on
  int max_blobs = 3;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

class HandDetector {
 public:
  HandDetector(const PinholeCamera& camera, const HandDetectorOptions& options);
  // Detection reuses working images held by the detector: one detector per thread.
  // `z_m`: metric depth (NaN = none).
  HandObservation Detect(const cv::Mat1f& z_m,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  // The same with a learned background: only `foreground` (255, z_m's size)
  // can be a hand, and the whole of z_m is what lies around it. Where the
  // hand's outline meets a surface the background holds at its own depth, the
  // blob ends because the foreground does, not the surface (a still forearm
  // beside a moving part, a body part that moved only partly): that is no
  // fingertip, and counts with the band's cut towards a surface's slice.
  HandObservation Detect(const cv::Mat1f& z_m, const cv::Mat1b& foreground,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  // The same from 11-bit raw codes through `table`, converting only the pixels it
  // looks at (every second pixel, then the hand's region).
  HandObservation Detect(const cv::Mat1w& raw, const DepthTable& table,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  const HandDetectorOptions& options() const { return options_; }

 private:
  // What the stages say of one blob: a hand with thumb and index; a palm
  // whose fingers were not found; something in front that may hide a hand;
  // or no hand (obs->rejected says why). The next nearest blob is tried after
  // the middle two. kSurface: no hand, and wider than one or cut by the band
  // (a surface it may be held over). kClipped: no hand, its palm cut by the
  // image's border (a surface a hand may be held over, or something at the
  // image's edge in front of one).
  enum class BlobVerdict { kHand, kMaybeHand, kOccluder, kSurface, kClipped, kNotHand };
  HandObservation DetectImpl(const hand::DepthInput& in, const std::optional<IdentityHint>& hint,
                             hand::Work& w) const;
  BlobVerdict DetectInBlob(const hand::DepthInput& in, const hand::NearestBlob& blob,
                           const std::optional<IdentityHint>& hint, hand::Work& w,
                           HandObservation* obs) const;
  mutable hand::Work work_;  // the entry points' (Detect): one detector per thread
  hand::Sensor sensor_;
  HandDetectorOptions options_;
};

}  // namespace depthgrasp
