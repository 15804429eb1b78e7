// Fingertip candidates and their 3D points: the ends of the valleys between
// fingers, their round caps on the outline, fingers curled towards the camera
// and fingertips seen end-on.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "tracking/hand/stage.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

// A finger as the detector sees it, and the thresholds of its search.
struct FingertipOptions {
  double min_defect_depth_m = 0.018;  // valleys between fingers at least this deep
  double min_notch_depth_m = 0.0045;  // a shallower valley's bottom that ends a finger's end
  double tip_merge_m = 0.015;         // candidate tips closer than this are one
  double max_finger_reach_m = 0.17;   // fingertips lie within this of the palm centre (3D)
  double min_tip_reach_m = 0.035;     // ... and at least this far from it (thumb and index)
  double max_finger_width_m = 0.08;   // a candidate is a protrusion at most four fingers wide
  double finger_radius_m = 0.009;     // skin to the finger's axis (tips are reported there)
  double thumb_radius_m = 0.010;      // the same for the thumb (an adult's is ~2 cm wide)
  double min_finger_width_m = 0.010;  // thumb or index at its end (the cap's width) ...
  double max_tip_width_m = 0.03;      // ... up to this (synth's widest random thumb: 2.9 cm)
  double max_cut_step_m = 0.025;    // a fingertip's end steps back more than this to what is beyond
  double curl_reach_m = 0.05;       // a curled finger's tip within this of its silhouette's end
  double curl_edge_step_m = 0.025;  // ... where its surface steps back this much to the hand

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Fingertip candidates: the ends of the valleys between fingers, found along
// the hand's `outline` (every pixel; kept by reference in the result).
Fingertips FingertipCandidates(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
                               const cv::Mat1b& mask, const std::vector<cv::Point>& outline,
                               const HandFeatures& f, const Palm& palm);
// A tip's 3D point (one finger radius behind the skin) and the pixel it is
// sampled at. `width_m`, if given: the finger's width at its end, NaN when
// its outline has no round cap there or no finger behind the cap (a wedge
// widening at once, as a table's corner does).
std::optional<PointObservation> LocateTip(const FingertipOptions& o, const Sensor& s,
                                          const cv::Mat1f& z, const cv::Mat1b& mask,
                                          const HandFeatures& f, const Fingertips& tips,
                                          const TipCandidate& tip, int window, double* width_m);
// The tip whose end sphere's centre is seen at pixel `c`.
std::optional<PointObservation> TipAt(const FingertipOptions& o, const Sensor& s,
                                      const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f c,
                                      int window);
// A finger curled towards the camera: its silhouette ends on a bent joint
// (`end`; depth sampled in `window`) and its tip lies inside the silhouette,
// in front of the hand. The tip's centre from the edge where it steps back
// to the hand, or nothing when the finger is not curled. Scratch in w.curl_*.
std::optional<cv::Point2f> CurledTip(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
                                     const cv::Mat1b& mask, cv::Point2f end, cv::Point2f palm,
                                     int window, Work& w);
// Fingertips seen end-on, a finger pointing at the camera, whose outline
// shows no valley (or whose palm, edge-on, no palm-sized region): the fronts
// of finger-sized caps in the mask. Each is the nearest point within a
// finger's radius, and from it the surface steps back by half a radius, or
// ends, within two radii in every direction. Nearest first, one per cap.
// `search`: only caps there (empty: the blob's box), the depth read
// `margin_px` around it. The caps land in w.end_on.
void EndOnTips(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
               const cv::Mat1b& mask, const NearestBlob& blob, Work& w,
               const cv::Rect& search = cv::Rect(), int margin_px = 0);

}  // namespace depthgrasp::hand
