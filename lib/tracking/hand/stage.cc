#include "tracking/hand/stage.h"

#include <algorithm>
#include <cmath>

#include "core/stats.h"

namespace depthgrasp::hand {

cv::Vec3d Sensor::BackProject(cv::Point2f pixel, double z) const {
  // The precomputed undistorted rays, interpolated: iterating the distortion
  // model per point would cost more than the rest of the frame.
  const cv::Mat2f& rays = projector_.rays();
  const float x = std::clamp(pixel.x, 0.0f, static_cast<float>(rays.cols - 1));
  const float y = std::clamp(pixel.y, 0.0f, static_cast<float>(rays.rows - 1));
  const int u0 = std::min(static_cast<int>(x), rays.cols - 2),
            v0 = std::min(static_cast<int>(y), rays.rows - 2);
  const float a = x - u0, b = y - v0;
  const cv::Vec2f r = (1 - a) * (1 - b) * rays(v0, u0) + a * (1 - b) * rays(v0, u0 + 1) +
                      (1 - a) * b * rays(v0 + 1, u0) + a * b * rays(v0 + 1, u0 + 1);
  return {r[0] * z, r[1] * z, z};
}

double SampleDepth(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f p, int half,
                   double quantile) {
  for (int grow = 0; grow < 3; ++grow, half *= 2) {
    std::vector<float> values;
    const int u0 = std::max(0, static_cast<int>(p.x) - half),
              u1 = std::min(z.cols - 1, static_cast<int>(p.x) + half);
    const int v0 = std::max(0, static_cast<int>(p.y) - half),
              v1 = std::min(z.rows - 1, static_cast<int>(p.y) + half);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u)
        if (mask(v, u) && std::isfinite(z(v, u))) values.push_back(z(v, u));
    if (values.size() >= 3) return OrderStatistic(values, quantile);
  }
  return NAN;
}

}  // namespace depthgrasp::hand
