// The tracking window of the source paper's Figure 4: the depth image with the
// bounding box, enclosing circle, oriented box, hull, defects, thumb and index
// tips and the hand centre.
#pragma once

#include <opencv2/core.hpp>

#include "tracking/observation.h"

namespace depthgrasp {

// `z_m` metric depth; returns a BGR image for cv::imwrite / cv::VideoWriter.
cv::Mat3b DrawTrackingOverlay(const cv::Mat1f& z_m, const HandObservation& observation,
                              const TrackFrame& frame);

}  // namespace depthgrasp
