#include "tracking/hand/wrist.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace depthgrasp::hand {

void FindWrist(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
               const HandFeatures& f, int window, HandObservation* obs) {
  const float R = f.palm_radius_px;
  const cv::Point2f thumb_px = obs->points["thumb_tip"].pixel;
  cv::Point2f tips_mean(0, 0);
  int tips_n = 0;
  for (const char* name : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"})
    if (const auto it = obs->points.find(name); it != obs->points.end())
      tips_mean += it->second.pixel, ++tips_n;
  tips_mean *= 1.0f / static_cast<float>(tips_n);
  cv::Point2f away = f.palm_pixel - tips_mean;
  const float al = std::hypot(away.x, away.y);
  cv::Point2f arm_sum(0, 0);
  int arm_n = 0;
  if (al > 1e-3f) {
    away *= 1.0f / al;
    for (int v = roi.y; v < roi.y + roi.height; v += 2)
      for (int u = roi.x; u < roi.x + roi.width; u += 2) {
        if (!mask(v, u)) continue;
        const cv::Point2f q(static_cast<float>(u) - f.palm_pixel.x,
                            static_cast<float>(v) - f.palm_pixel.y);
        if (q.dot(away) > 1.2f * R) arm_sum += q, ++arm_n;
      }
  }
  if (arm_n == 0) return;
  cv::Point2f arm = arm_sum * (1.0f / static_cast<float>(arm_n));
  arm *= 1.0f / std::max(1e-3f, std::hypot(arm.x, arm.y));
  const cv::Point2f w = f.palm_pixel + arm * (1.25f * R);
  const cv::Point2f across(-arm.y, arm.x);
  auto edge = [&](float sign) -> std::optional<cv::Point2f> {
    cv::Point2f last(-1, -1);
    for (float s = 0; s < 4 * R; s += 1.0f) {
      const cv::Point2f q = w + across * (sign * s);
      const int u = static_cast<int>(std::lround(q.x)), v = static_cast<int>(std::lround(q.y));
      if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !mask(v, u)) break;
      last = q;
    }
    if (last.x < 0) return std::nullopt;
    return last;
  };
  const auto e1 = edge(1.0f), e2 = edge(-1.0f);
  if (!e1 || !e2) return;
  // The radial point is on the thumb's side.
  const bool first_radial =
      (*e1 - w).dot(thumb_px - f.palm_pixel) > (*e2 - w).dot(thumb_px - f.palm_pixel);
  for (int i = 0; i < 2; ++i) {
    const cv::Point2f e = i == 0 ? *e1 : *e2;
    const double ze = SampleDepth(z, mask, e, window);
    if (!std::isfinite(ze)) continue;
    const bool radial = (i == 0) == first_radial;
    obs->points[radial ? "wrist_radial" : "wrist_ulnar"] = {e, s.BackProject(e, ze)};
  }
}

}  // namespace depthgrasp::hand
