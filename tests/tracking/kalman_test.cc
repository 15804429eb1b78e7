#include "tracking/kalman.h"

#include <random>

#include "test_util.h"

namespace depthgrasp {
namespace {

TEST(Kalman, SmoothsAConstantVelocityPathWithoutLag) {
  KalmanOptions o;
  o.measurement_sigma_m = 0.004;  // the noise actually added
  o.accel_noise = 0.002;          // the path does not accelerate
  PointKalman kf(o);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.004);
  double raw_err = 0, filt_err = 0, lag_sum = 0;
  int n = 0;
  const cv::Vec3d v(0.3, -0.1, 0.05);  // m/s
  for (int i = 0; i < 300; ++i) {
    const double t = i / 30.0;
    const cv::Vec3d truth = cv::Vec3d(0, 0, 0.7) + v * t;
    const cv::Vec3d z = truth + cv::Vec3d(noise(rng), noise(rng), noise(rng));
    const auto p = kf.Update(t, z);
    ASSERT_TRUE(p.has_value());
    if (i < 30) continue;  // converged
    raw_err += cv::norm(z - truth);
    filt_err += cv::norm(*p - truth);
    lag_sum += (*p - truth).dot(v) / cv::norm(v);  // along-track offset: negative = behind
    ++n;
  }
  EXPECT_LT(filt_err / n, 0.6 * raw_err / n);
  EXPECT_LT(std::abs(lag_sum / n),
            0.002);  // under 2 mm behind at 0.33 m/s: well below a frame (11 mm)
}

TEST(Kalman, CoastsThroughShortGapsAndResetsAfterLongOnes) {
  KalmanOptions o;
  o.max_coast_s = 0.2;
  PointKalman kf(o);
  const cv::Vec3d v(0.2, 0, 0);
  for (int i = 0; i < 60; ++i) kf.Update(i / 30.0, cv::Vec3d(0, 0, 1) + v * (i / 30.0));
  // Three missing frames: predictions continue along the path.
  for (int i = 60; i < 63; ++i) {
    const auto p = kf.Update(i / 30.0, std::nullopt);
    ASSERT_TRUE(p.has_value());
    EXPECT_TRUE(kf.coasting());
    EXPECT_NEAR((*p)[0], 0.2 * i / 30.0, 0.003);
  }
  // Past max_coast_s the filter gives up and reports nothing.
  std::optional<cv::Vec3d> p;
  for (int i = 63; i < 70; ++i) p = kf.Update(i / 30.0, std::nullopt);
  EXPECT_FALSE(p.has_value());
  EXPECT_FALSE(kf.initialised());
  // A new measurement starts again exactly there.
  const auto q = kf.Update(70 / 30.0, cv::Vec3d(1, 2, 3));
  ASSERT_TRUE(q.has_value());
  EXPECT_EQ(*q, cv::Vec3d(1, 2, 3));
}

TEST(Kalman, AJumpBeyondTheGateRestarts) {
  PointKalman kf(KalmanOptions{});
  for (int i = 0; i < 10; ++i) kf.Update(i / 30.0, cv::Vec3d(0, 0, 1));
  const auto p = kf.Update(10 / 30.0, cv::Vec3d(0.5, 0, 1));
  EXPECT_EQ(*p, cv::Vec3d(0.5, 0, 1));
}

TEST(Kalman, OptionsCheckNamesTheField) {
  KalmanOptions o;
  o.measurement_sigma_m = -1;
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("kalman.measurement_sigma_m = -1"), std::string::npos) << why;
}

}  // namespace
}  // namespace depthgrasp
