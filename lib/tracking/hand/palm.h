// The palm: the hand's contour, hull and defects, the largest inscribed
// circle and its depth, and the palm centre reported.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "tracking/hand/stage.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

struct PalmOptions {
  // The blob's largest inscribed circle must fit a palm: a table, a body or a
  // wall is wider.
  double min_radius_m = 0.02;
  double max_radius_m = 0.07;
  double half_thickness_m = 0.015;  // skin to the palm's mid-plane (the centre reported)

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Contour, hull, convexity defects and enclosing shapes; false for no usable
// contour. `outline`: the largest contour, every pixel.
bool ContourFeatures(const cv::Mat1b& mask, const cv::Rect& roi, HandFeatures* f,
                     std::vector<cv::Point>* outline);
// The centre and radius of the largest inscribed circle of `palm` (ROI-sized:
// the mask in `roi`, or its band with the shadows filled) centred in `mask`.
// `ridge`: the exact distance, and the centre in the middle of the ridge of
// centres whose circles are within half a pixel as large (PalmCentre).
void FindPalm(const cv::Mat1b& mask, const cv::Mat1b& palm, const cv::Rect& roi, HandFeatures* f,
              bool ridge = false);
// The palm's surface depth at its inscribed circle's centre (f.palm_pixel,
// f.palm_radius_px): the plane fitted to the mask's depths in the circle,
// what lies in front of it (fingers) left out; NaN if there are none.
double PalmDepth(const cv::Mat1f& z_m, const cv::Mat1b& mask, const HandFeatures& f);
// The palm's depth and scale; none without depth there, and `hand_shaped`
// false when its size is not a palm's (`narrow`: smaller).
std::optional<Palm> MeasurePalm(const PalmOptions& o, const Sensor& s, const cv::Mat1f& z,
                                const cv::Mat1b& mask, const HandFeatures& f, bool* hand_shaped,
                                bool* narrow);
// The palm centre reported: the inscribed circle of the hand's band with its
// shadows filled (FillShadows), where the mask's circle (f, palm: what the
// hand's shape is judged by) was cut short by them; either centred on the
// middle of its ridge (FindPalm). Reads w.band_roi; its working images are
// w.palm_band and w.near_mask.
PointObservation PalmCentre(const PalmOptions& o, const Sensor& s, const cv::Mat1f& z,
                            const cv::Mat1b& mask, const cv::Rect& roi, const HandFeatures& f,
                            const Palm& palm, Work& w);

}  // namespace depthgrasp::hand
