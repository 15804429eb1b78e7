// What flows between the hand detector's stages (tracking/hand/*.h): the
// camera they see through, the depth image they read, one frame's working
// memory, and the results each stage hands on. Each stage is a set of free
// functions from these inputs to these outputs; tracking/hand_detector.cc
// calls them in order.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/back_projector.h"
#include "camera/depth_model.h"
#include "camera/pinhole.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

// The camera the stages see through: its intrinsics, the undistorted ray of
// each pixel, and the side of the window depth is sampled in.
class Sensor {
 public:
  Sensor(const PinholeCamera& camera, double depth_window_m)
      : camera_(camera), projector_(camera), depth_window_m_(depth_window_m) {}
  double fx() const { return camera_.fx; }
  double fy() const { return camera_.fy; }
  // Each pixel's undistorted ray (x/z, y/z).
  const cv::Mat2f& rays() const { return projector_.rays(); }
  // The camera-frame point seen at `pixel` at depth z.
  cv::Vec3d BackProject(cv::Point2f pixel, double z) const;
  // Half side of the depth sampling window at an image scale (pixels per metre).
  int DepthWindow(double px_per_m) const {
    return std::max(1, static_cast<int>(0.5 * depth_window_m_ * px_per_m));
  }

 private:
  PinholeCamera camera_;
  BackProjector projector_;
  double depth_window_m_;
};

// The depth image the detector reads: metric `z`, or 11-bit `raw` codes
// converted through `table` where they are read (then `z` is the buffer they
// are converted into). `foreground`, with a learned background: the pixels
// that can be a hand (z holds the whole frame).
struct DepthInput {
  const cv::Mat1f& z;
  const cv::Mat1w* raw;
  const DepthTable* table;
  const cv::Mat1b* foreground = nullptr;
};

// Segment: the nearest blob and its depth band.
struct NearestBlob {
  int label;      // in the half-resolution labels (Work::labels)
  double near_m;  // the band: from the nearest depth considered ...
  double back_m;  // ... to its far end
  cv::Rect roi;   // the blob's box at full resolution, with a margin
};

// Segment: the shares of the hand's outline where the surface goes on:
// beyond the band's far end; that or (with a background) into the background
// at the outline's own depth.
struct CutShares {
  double band = 0, band_or_background = 0;
};

// Support plane: the planes set aside (n . p + d, n towards the camera). A
// point with n . p + d < tol_m is on or behind one.
struct SupportPlanes {
  std::vector<cv::Vec4f> planes;
  double tol_m = 0;
  bool Holds(const cv::Vec3f& p) const {
    for (const cv::Vec4f& q : planes)
      if (q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] < tol_m) return true;
    return false;
  }
};

// Palm: its depth and scale.
struct Palm {
  double px_per_m = 0;  // image scale at the palm's depth
  int window = 1;       // half side of depth sampling windows, pixels
  cv::Vec3d skin_m;     // the palm's front surface
};

// Fingertips: a candidate fingertip at a valley's end.
struct TipCandidate {
  cv::Point2f p;
  double valley = 0;       // deepest adjacent valley, metres
  int outline_index = -1;  // the finger's end on the outline (-1: not on it)
};

// Fingertips: a valley between two candidates.
struct Valley {
  int a, b;  // the candidates at its two ends
  double depth_m;
  cv::Point2f bottom;
};

// Fingertips: a fingertip seen end-on (EndOnTips).
struct EndOnTip {
  cv::Point2f p;      // the cap's front
  float z;            // its depth (smoothed)
  int open_rays = 0;  // of 16 directions, those in which the mask ends
  cv::Vec3d p_m;      // the front in the camera frame
};

// Fingertips: the candidates and the valleys between them.
struct Fingertips {
  std::vector<TipCandidate> candidates;
  std::vector<Valley> valleys;
  // The outline the candidates' outline_index counts along (Work::outline).
  const std::vector<cv::Point>* outline = nullptr;
};

// Identity: one reading of the hand: valley `valley` is the web between thumb
// and index, its end a (else b) the thumb; `score`, the hand's shape's
// support for it (ScoreWebs).
struct WebHypothesis {
  size_t valley = 0;
  bool a_is_thumb = true;
  double score = 0;
};

// Identity: the valley between thumb and index and which of its ends is the
// thumb: last frame's identities where they are followed, unless the shape
// has clearly said otherwise for a few frames.
struct WebChoice {
  size_t valley = 0;
  bool a_is_thumb = true;
  const IdentityHint* hint = nullptr;  // last frame's identities it follows, if any
  bool hinted_a_is_thumb = false;      // what they say, with a hint
  bool one_end = false;                // followed by one of the valley's ends alone
  int contradicted = 0;                // as IdentityHint's, for this frame
  bool borne_out = false;
};

// One frame's working memory. Each stage is given it in its signature:
// `Work&` where it writes it, `const Work&` where it reads what an earlier
// stage wrote. The detector holds one so that its images are allocated once
// (fresh 300 KB buffers every frame cost page faults).
struct Work {
  cv::Mat1f z;  // metric depth of the raw path, valid in the hand's region only
  // Segment (HalfResolutionValid): the depth at half resolution, and its
  // pixels within near_m..far_m that are neither excluded nor on a plane set
  // aside.
  cv::Mat1f zh;
  cv::Mat1b valid;
  cv::Mat1b band;        // Segment (FindNearestBlob): the nearest blob's band, half resolution
  cv::Mat labels;        // ... and its components (the blob's label is NearestBlob::label)
  cv::Mat1b excluded;    // Segment (ExcludeBlob): half resolution, blobs found not to be a hand
  SupportPlanes planes;  // Support plane: the surfaces set aside
  // Segment (ExtractHandMask): the hand's full-resolution mask, non-zero in
  // mask_roi only; the band in that ROI before the opening (ROI-sized); the
  // components the mask was chosen from.
  cv::Mat1b mask;
  cv::Rect mask_roi;
  cv::Mat1b band_roi;
  cv::Mat sub_labels;
  std::vector<cv::Point> outline;  // Palm (ContourFeatures): the hand's contour, every pixel
  cv::Mat1b palm_band;  // Palm (PalmCentre): the mask with its band's shadows near it filled
  cv::Mat1b near_mask;  // and the mask dilated
  // Fingertips (EndOnTips), frame-sized: the mask's smoothed depth, its
  // weight (the share of the 5x5 window in the mask) and the depth's minimum
  // nearby.
  cv::Mat1f end_on_z, end_on_weight, end_on_min;
  std::vector<EndOnTip> end_on;  // EndOnTips' result
  // Fingertips (CurledTip): scratch.
  std::vector<uchar> curl_region;
  std::vector<cv::Point> curl_todo;
  std::vector<float> curl_depths;
  std::vector<cv::Point2f> curl_votes;
};

inline double Dist(cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); }

// Robust depth near `pixel`: a quantile (the median by default) of the mask's
// depths in a window, grown when it holds too few (NaN if none).
double SampleDepth(const cv::Mat1f& z_m, const cv::Mat1b& mask, cv::Point2f pixel, int half_window,
                   double quantile = 0.5);

}  // namespace depthgrasp::hand
