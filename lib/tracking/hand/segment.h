// The detector's first stage: the nearest blob in the depth band at half
// resolution, the hand's full-resolution mask inside it, and what the mask's
// outline says of where the surface goes on.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "tracking/hand/stage.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

struct SegmentOptions {
  double near_m = 0.45;   // nothing nearer is considered
  double far_m = 1.6;     // nothing further is considered
  double band_m = 0.15;   // depth kept behind the nearest blob's front
  int min_blob_px = 300;  // smaller blobs are noise, not a hand
  int morphology_px = 2;  // opening radius that removes speckle
  // Of the outline, the share that ends where the band does (a surface's
  // slice): a forearm leaving the band is 7 cm of a hand's 30 cm (a fist) to
  // 70 cm (fingers spread), a fifth at most.
  double max_band_cut_share = 0.25;
  // With a learned background, the share that ends where the band does or
  // where the foreground does on a surface the background holds at the
  // outline's depth (a body that moved only partly). A hand that moved beside
  // a still forearm, or whose forearm moved only partly, borders its learned
  // self along one side of the forearm at most: 20-25 cm of 50-90 cm.
  double max_background_cut_share = 0.4;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// The nearest significant blob at half resolution and its depth band `band_m`
// deep, among pixels not in w.excluded nor on w.planes (w.zh, w.valid,
// w.band, w.labels); the band's ends in f.
std::optional<NearestBlob> FindNearestBlob(const SegmentOptions& o, const Sensor& s,
                                           const DepthInput& in, double band_m, Work& w,
                                           HandFeatures* f);
// The hand's full-resolution mask (w.mask, w.band_roi) inside the blob's
// box, from the blob's components (w.labels); on the raw path, the depth
// there converted into w.z first.
bool ExtractHandMask(const SegmentOptions& o, const Sensor& s, const DepthInput& in,
                     const NearestBlob& blob, Work& w);
// Sets a blob that is no hand aside for the next search (w.excluded).
void ExcludeBlob(const NearestBlob& blob, Work& w);
// Fills in `band` (the band's pixels in `roi`) the runs of a row without
// depth that are shadows the hand casts on itself, or dropouts. The
// projector sits kKinectBaselineM beside the camera along a row, so a nearer
// surface hides the pattern from fx b |1/z_a - 1/z_b| pixels of the one
// behind it. A finger curled in front of the palm shadows a strip of the
// palm; where the strip reaches the palm's side, it and the opening after it
// cut a notch into the silhouette, and the palm's inscribed circle shrinks
// and jumps. A gap between spread fingers is no shadow: both its sides are
// at the fingers' depth.
void FillShadows(const Sensor& s, const cv::Mat1f& z, const cv::Rect& roi, cv::Mat1b* band);
// Where the hand's `outline` ends though its surface goes on (CutShares): the
// background's surface counts within `step_m` of the outline's depth.
CutShares CutShare(const DepthInput& in, const cv::Mat1b& mask,
                   const std::vector<cv::Point>& outline, const NearestBlob& blob, double step_m);
// The mask's surface at its depth (m^2), from every second pixel.
double HandArea(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi);
// The mask's camera-frame bounding box (f.box_min_m, f.box_max_m).
void HandBox(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
             HandFeatures* f);

}  // namespace depthgrasp::hand
