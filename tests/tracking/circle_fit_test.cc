// Circles fitted to outline points against circles with known centres.
#include "tracking/circle_fit.h"

#include <cmath>

#include <gtest/gtest.h>

namespace depthgrasp {
namespace {

double Dist(cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); }

// `n` points on the circle about `c` of radius r, from angle a0 to a1 (radians).
std::vector<cv::Point2f> Arc(cv::Point2f c, float r, double a0, double a1, int n) {
  std::vector<cv::Point2f> pts;
  for (int i = 0; i < n; ++i) {
    const double a = a0 + (a1 - a0) * i / (n - 1);
    pts.emplace_back(c.x + r * static_cast<float>(std::cos(a)),
                     c.y + r * static_cast<float>(std::sin(a)));
  }
  return pts;
}

TEST(CircleFit, FindsTheCircleThroughAnArc) {
  const cv::Point2f c(30.3f, 41.7f);
  const auto fit = FitCircle(Arc(c, 7.0f, -M_PI, 0, 15));  // the upper half (image y down)
  ASSERT_TRUE(fit);
  EXPECT_LT(Dist(fit->centre, c), 1e-3);
  EXPECT_NEAR(fit->radius, 7.0, 1e-3);
  EXPECT_FALSE(FitCircle({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}}));  // a line
  EXPECT_FALSE(FitCircle(Arc(c, 7.0f, 0, 1, 4)));                     // too few
}

// A fingertip's cap walked from an end off its axis, at its upper right: one
// way the walk runs past the cap's left end into the notch beside the next
// finger. The notch's points pull the fit of them all two pixels off; without
// them the centre is the cap's.
TEST(CircleFit, TheRobustFitIsTheCircleMostPointsLieOn) {
  const cv::Point2f c(30.0f, 40.0f);
  std::vector<cv::Point2f> pts = Arc(c, 7.0f, -M_PI, -M_PI / 4, 14);
  // Alternating +-0.3 px, as a pixel outline scatters about the circle.
  for (size_t i = 0; i < pts.size(); ++i) pts[i].y += i % 2 ? 0.3f : -0.3f;
  for (int k = 1; k <= 5; ++k)  // from the cap's left end out and down, into the notch
    pts.emplace_back(23.0f - 0.9f * k, 40.0f + 0.9f * k - 0.1f * k * k);
  const auto all = FitCircle(pts);
  ASSERT_TRUE(all);
  EXPECT_GT(Dist(all->centre, c), 1.5);
  const auto any = [](const Circle&) { return true; };
  const auto most = FitCircleRobust(pts, any);
  ASSERT_TRUE(most);
  EXPECT_LT(Dist(most->centre, c), 0.5);  // the notch's first point, 0.9 px off, is kept
  EXPECT_NEAR(most->radius, 7.0, 0.5);
  // Points all on the circle, but for the outline's scatter: the fit of them all.
  const std::vector<cv::Point2f> cap(pts.begin(), pts.begin() + 14);
  EXPECT_LT(Dist(FitCircleRobust(cap, any)->centre, FitCircle(cap)->centre), 1e-3);
  // Circles the caller refuses are never taken: here every one bigger than 7.5 px.
  const auto small = [](const Circle& k) { return k.radius <= 7.5f; };
  const auto refused = FitCircleRobust(pts, small);
  ASSERT_TRUE(refused);
  EXPECT_LE(refused->radius, 7.5f);
  EXPECT_FALSE(FitCircleRobust(pts, [](const Circle&) { return false; }));
}

}  // namespace
}  // namespace depthgrasp
