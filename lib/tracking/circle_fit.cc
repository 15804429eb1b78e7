#include "tracking/circle_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/stats.h"

namespace depthgrasp {

std::optional<Circle> FitCircle(const std::vector<cv::Point2f>& pts) {
  if (pts.size() < 5) return std::nullopt;
  cv::Point2f mean(0, 0);
  for (const auto& p : pts) mean += p;
  mean *= 1.0f / static_cast<float>(pts.size());
  // (x^2 + y^2) + D x + E y + F = 0 in coordinates about the mean.
  cv::Matx33d A = cv::Matx33d::zeros();
  cv::Vec3d b(0, 0, 0);
  for (const auto& p : pts) {
    const double x = p.x - mean.x, y = p.y - mean.y, r2 = x * x + y * y;
    const cv::Vec3d row(x, y, 1.0);
    A += row * row.t();
    b -= r2 * row;
  }
  cv::Vec3d s;
  if (!cv::solve(A, b, s, cv::DECOMP_CHOLESKY)) return std::nullopt;
  const double cx = -s[0] / 2, cy = -s[1] / 2, r2 = cx * cx + cy * cy - s[2];
  if (!(r2 > 0)) return std::nullopt;
  return Circle{cv::Point2f(static_cast<float>(cx + mean.x), static_cast<float>(cy + mean.y)),
                static_cast<float>(std::sqrt(r2))};
}

namespace {

// Each point's distance from the circle, into `residuals`.
void Residuals(const std::vector<cv::Point2f>& points, const Circle& c,
               std::vector<float>* residuals) {
  residuals->clear();
  for (const cv::Point2f& p : points) {
    const float dx = p.x - c.centre.x, dy = p.y - c.centre.y;
    residuals->push_back(std::abs(std::sqrt(dx * dx + dy * dy) - c.radius));
  }
}

// Each point's distance from the circle, and their median (the upper one of
// an even count). `sorted` is scratch space: this runs for each of a
// fingertip's 220 candidate circles every frame, so it allocates nothing once
// the buffers have grown, where Percentile (core/stats.h) copies and sorts.
float MedianResidual(const std::vector<cv::Point2f>& points, const Circle& c,
                     std::vector<float>* residuals, std::vector<float>* sorted) {
  Residuals(points, c, residuals);
  if (residuals->empty()) return 0;
  *sorted = *residuals;
  return OrderStatistic(*sorted, 0.5);
}

// The circle through three points; nothing if they are (nearly) in a line.
std::optional<Circle> Circumcircle(cv::Point2f a, cv::Point2f b, cv::Point2f c) {
  const double bx = b.x - a.x, by = b.y - a.y, cx = c.x - a.x, cy = c.y - a.y;
  const double d = 2 * (bx * cy - by * cx);
  const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
  if (std::abs(d) < 1e-6 * (b2 + c2)) return std::nullopt;
  const double ux = (cy * b2 - by * c2) / d, uy = (bx * c2 - cx * b2) / d;
  return Circle{cv::Point2f(static_cast<float>(a.x + ux), static_cast<float>(a.y + uy)),
                static_cast<float>(std::hypot(ux, uy))};
}

}  // namespace

std::optional<Circle> FitCircleRobust(const std::vector<cv::Point2f>& points,
                                      const std::function<bool(const Circle&)>& accept,
                                      float min_residual_px) {
  constexpr size_t kMaxSamples = 12;
  const size_t n = points.size();
  if (n < 5) return std::nullopt;
  std::vector<size_t> sample;
  for (size_t i = 0; i < std::min(n, kMaxSamples); ++i)
    sample.push_back(n <= kMaxSamples ? i : i * (n - 1) / (kMaxSamples - 1));
  std::vector<float> residuals, scratch;
  std::optional<Circle> best;
  float best_median = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < sample.size(); ++i)
    for (size_t j = i + 1; j < sample.size(); ++j)
      for (size_t k = j + 1; k < sample.size(); ++k) {
        const std::optional<Circle> c =
            Circumcircle(points[sample[i]], points[sample[j]], points[sample[k]]);
        if (!c || !accept(*c)) continue;
        const float median = MedianResidual(points, *c, &residuals, &scratch);
        if (median < best_median) best_median = median, best = c;
      }
  if (!best) return std::nullopt;
  // 1.4826 median: a Gaussian's sigma from its median absolute deviation.
  const float limit = std::max(min_residual_px, 3.0f * 1.4826f * best_median);
  Circle out = *best;
  std::vector<cv::Point2f> inliers;
  for (int round = 0; round < 3; ++round) {
    Residuals(points, out, &residuals);
    inliers.clear();
    for (size_t i = 0; i < n; ++i)
      if (residuals[i] <= limit) inliers.push_back(points[i]);
    const std::optional<Circle> refit = FitCircle(inliers);
    if (!refit || !accept(*refit)) break;
    out = *refit;
  }
  return out;
}

}  // namespace depthgrasp
