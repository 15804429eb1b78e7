// Circles fitted to outline points: the fingertip caps' centres and widths.
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace depthgrasp {

struct Circle {
  cv::Point2f centre;
  float radius = 0;
};

// Least-squares circle through the points (Kasa's algebraic fit); nothing for
// fewer than 5 points or points in a line.
std::optional<Circle> FitCircle(const std::vector<cv::Point2f>& points);

// The circle most of the points lie on, though up to half of them may not
// (least median of squares): of the circles through three of the points (at
// most 12 of them, spread along the list) that pass `accept`, the one whose
// median distance from the points is least; then, three times over, the
// algebraic fit of the points within 3 robust sigmas of that one's distances
// (at least `min_residual_px`) from the last fit, while it passes `accept`.
// Nothing if no circle does.
std::optional<Circle> FitCircleRobust(const std::vector<cv::Point2f>& points,
                                      const std::function<bool(const Circle&)>& accept,
                                      float min_residual_px = 1.5f);

}  // namespace depthgrasp
