// The wrist: the two points where the forearm leaves the hand's outline.
#pragma once

#include <opencv2/core.hpp>

#include "tracking/hand/stage.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

// Across the arm, 1.25 palm radii from the palm centre towards the forearm
// (the mask's mass beyond the palm, opposite the fingertips in obs):
// obs->points' wrist_radial (the thumb's side) and wrist_ulnar. No options:
// the palm's radius is its scale.
void FindWrist(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
               const HandFeatures& f, int window, HandObservation* obs);

}  // namespace depthgrasp::hand
