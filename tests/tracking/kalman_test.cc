#include "tracking/kalman.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/stats.h"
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

// A fingertip's path like the wave scene's: 1 s at rest, a sweep of 24 cm
// across and back (1.5 s each way) while it comes 20 cm nearer, 1 s at rest.
cv::Vec3d WavePath(double t) {
  const double w = std::clamp(t - 1.0, 0.0, 3.0);
  return {-0.12 * std::cos(2 * M_PI * w / 3.0), 0.02 * std::sin(2 * M_PI * w / 1.5),
          0.8 - 0.2 * w / 3.0};
}

struct PathScore {
  double raw_median, raw_p95, filtered_median, filtered_p95;
  double rest_jitter_raw, rest_jitter_filtered;  // median |p[t+1] - 2 p[t] + p[t-1]| at rest
};

// A fingertip waving hello: 1 s at rest, 3 s of a 1.5 Hz wave (15 cm to and
// fro, on an arc 3 cm deep), 1 s at rest; it passes at 1.4 m/s and turns at
// 13 m/s^2. The waving fades in and out over a quarter of a second.
cv::Vec3d HelloPath(double t) {
  const double fade =
      std::clamp((t - 1.0) / 0.25, 0.0, 1.0) * std::clamp((4.0 - t) / 0.25, 0.0, 1.0);
  const double a = fade * std::sin(2 * M_PI * 1.5 * std::max(0.0, t - 1.0));
  return {0.15 * a, -0.03 * a * a, 0.75};
}

// The default filter on `path` with white noise of `sigma` per axis, at 30 Hz.
template <typename Path>
PathScore ScoreOnPath(Path path, double sigma, uint32_t seed) {
  PointKalman kf{KalmanOptions{}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> raw, filtered, jr, jf;
  std::vector<cv::Vec3d> zs, ps;
  for (int i = 0; i < 150; ++i) {
    const double t = i / 30.0;
    const cv::Vec3d truth = path(t);
    const cv::Vec3d z = truth + cv::Vec3d(noise(rng), noise(rng), noise(rng));
    const cv::Vec3d p = *kf.Update(t, z);
    zs.push_back(z), ps.push_back(p);
    if (i < 15) continue;  // the filter settles (its noise estimate needs a few frames)
    raw.push_back(cv::norm(z - truth));
    filtered.push_back(cv::norm(p - truth));
  }
  for (int i = 6; i + 1 < 150; ++i) {
    const double t = i / 30.0;
    if (t > 0.95 && t < 4.05) continue;  // moving
    jr.push_back(cv::norm(zs[i + 1] - 2.0 * zs[i] + zs[i - 1]));
    jf.push_back(cv::norm(ps[i + 1] - 2.0 * ps[i] + ps[i - 1]));
  }
  return {Percentile(raw, 0.5),       Percentile(raw, 0.95), Percentile(filtered, 0.5),
          Percentile(filtered, 0.95), Percentile(jr, 0.5),   Percentile(jf, 0.5)};
}

// On `path` at each noise of `sigmas` (seeds 1-3), the filtered point is no
// further from the truth than the measurements, in median and p95, and its
// jitter at rest is at most half theirs.
template <typename Path>
void ExpectNoWorseAndSmoothAtRest(Path path, const std::vector<double>& sigmas) {
  for (const double sigma : sigmas) {
    for (uint32_t seed = 1; seed <= 3; ++seed) {
      const PathScore s = ScoreOnPath(path, sigma, seed);
      EXPECT_LE(s.filtered_median, s.raw_median) << "sigma " << sigma << " seed " << seed;
      EXPECT_LE(s.filtered_p95, s.raw_p95) << "sigma " << sigma << " seed " << seed;
      EXPECT_LE(s.rest_jitter_filtered, 0.5 * s.rest_jitter_raw)
          << "sigma " << sigma << " seed " << seed;
    }
  }
}

// The filter must not add lag error in fast motion at any noise a tracked
// point shows (1.5-5 mm per axis; the filter estimates it), and must still
// halve the jitter at rest.
TEST(Kalman, FastMotionIsNoWorseThanTheMeasurementsAtTheirNoise) {
  ExpectNoWorseAndSmoothAtRest(WavePath, {0.0015, 0.0025, 0.0035, 0.005});
}

// Waving hello with a precise sensor: the filter follows the turns without
// lag and, once the hand is still, smooths again within the second.
TEST(Kalman, AFastWaveIsNoWorseThanItsMeasurementsAndTheRestAfterIsSmoothed) {
  ExpectNoWorseAndSmoothAtRest(HelloPath, {0.0006, 0.001, 0.0015});
}

// The noise is read from the measurements' scatter, not from the motion: on
// the fast wave, with 1 mm of noise per axis, the estimate stays near 1 mm
// (second differences, which hold the wave's acceleration times dt^2, read
// about 4 mm).
TEST(Kalman, TheNoiseEstimateIgnoresFastMotion) {
  PointKalman kf{KalmanOptions{}};
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::vector<double> during;
  for (int i = 0; i < 150; ++i) {
    const double t = i / 30.0;
    kf.Update(t, HelloPath(t) + cv::Vec3d(noise(rng), noise(rng), noise(rng)));
    if (t > 2.0 && t < 4.0) during.push_back(kf.measurement_sigma_m());
  }
  EXPECT_GT(*std::min_element(during.begin(), during.end()), 0.0007);
  EXPECT_LT(*std::max_element(during.begin(), during.end()), 0.0014);
}

// The measurement noise in use follows the data: four times the scatter gives
// about four times the estimate.
TEST(Kalman, MeasurementNoiseIsEstimatedFromTheData) {
  auto estimate = [](double sigma) {
    PointKalman kf{KalmanOptions{}};
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, sigma);
    for (int i = 0; i < 60; ++i)
      kf.Update(i / 30.0,
                cv::Vec3d(0.1 * i / 30.0, 0, 0.7) + cv::Vec3d(noise(rng), noise(rng), noise(rng)));
    return kf.measurement_sigma_m();
  };
  const double lo = estimate(0.001), hi = estimate(0.004);
  EXPECT_NEAR(hi / lo, 4.0, 1.0);
  KalmanOptions fixed;
  fixed.adaptive_noise = false;
  PointKalman kf(fixed);
  for (int i = 0; i < 60; ++i) kf.Update(i / 30.0, cv::Vec3d(0.001 * (i % 2), 0, 0.7));
  EXPECT_EQ(kf.measurement_sigma_m(), fixed.measurement_sigma_m);
}

// Until the noise has its first five fourth differences (frame 8), the filter
// cannot tell how much to smooth: it reports the measurements as they are.
// A fixed noise is known from the start.
TEST(Kalman, ReportsTheMeasurementsUntilTheirNoiseIsKnown) {
  auto reported_as_measured = [](const KalmanOptions& o) {
    PointKalman kf(o);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.0006);
    std::vector<bool> same;
    for (int i = 0; i < 12; ++i) {
      const double t = i / 30.0;  // a fingertip setting off at 3 m/s^2
      const cv::Vec3d z =
          cv::Vec3d(1.5 * t * t, 0, 0.7) + cv::Vec3d(noise(rng), noise(rng), noise(rng));
      const auto p = kf.Update(t, z);
      same.push_back(p && cv::norm(*p - z) == 0.0);
    }
    return same;
  };
  const std::vector<bool> adaptive = reported_as_measured(KalmanOptions{});
  for (int i = 0; i < 12; ++i) EXPECT_EQ(adaptive[i], i < 8) << "frame " << i;
  KalmanOptions fixed;
  fixed.adaptive_noise = false;
  const std::vector<bool> known = reported_as_measured(fixed);
  for (int i = 1; i < 12; ++i) EXPECT_FALSE(known[i]) << "frame " << i;
}

// One measurement a hand could not reach in a frame (a tip found on the wrong
// finger) is held back; the same jump seen twice is taken.
TEST(Kalman, AnImplausibleJumpWaitsForASecondMeasurement) {
  PointKalman kf{KalmanOptions{}};
  const cv::Vec3d at(0, 0, 0.7), away(0.05, 0, 0.7);  // 5 cm: 90 m/s^2 within a frame
  for (int i = 0; i < 30; ++i) kf.Update(i / 30.0, at);
  const auto held = kf.Update(30 / 30.0, away);
  EXPECT_LT(cv::norm(*held - at), 0.002);
  EXPECT_EQ(kf.held_back(), 1);
  const auto back = kf.Update(31 / 30.0, at);  // the outlier was alone
  EXPECT_LT(cv::norm(*back - at), 0.002);
  kf.Update(32 / 30.0, away);
  const auto taken = kf.Update(33 / 30.0, away);  // twice: the hand is there
  EXPECT_LT(cv::norm(*taken - away), 1e-9);
}

// A wrong measurement near enough to be taken (a palm centre 2 cm off for a
// frame, its inscribed circle cut by a shadow) while the hand moves fast
// turns the prediction's velocity; the right measurement after it is then
// further from the prediction than a hand can accelerate. It is within reach
// of the state before the wrong one, and nearer that state's prediction
// than the wrong one was to its own: the wrong one is undone and the right
// one taken. (Held back instead, the filter coasted 25 mm off.) The filter
// here is the steady and a manoeuvre model (jerk 20 m^2/s^5), whose velocity
// the wrong one turns that far; with the default models the right one is
// within reach and both are taken (6 mm off in that frame).
TEST(Kalman, AWrongMeasurementTakenIsUndoneByTheNextOne) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.0015);
  // 5 cm either way at 1.5 Hz: up to 0.47 m/s and 4.4 m/s^2.
  const auto truth = [](int i) {
    return cv::Vec3d(0.05 * std::sin(2 * M_PI * 1.5 * i / 30.0), 0, 0.7);
  };
  const auto at = [&](int i) { return truth(i) + cv::Vec3d(noise(rng), noise(rng), noise(rng)); };
  KalmanOptions o;
  o.gentle_jerk_noise = 0;
  o.manoeuvre_jerk_noise = 20;
  PointKalman kf(o);
  for (int i = 0; i < 39; ++i) kf.Update(i / 30.0, at(i));
  ASSERT_TRUE(kf.Update(39 / 30.0, truth(39) + cv::Vec3d(0, 0.016, 0)));
  const auto after = kf.Update(40 / 30.0, at(40));
  ASSERT_TRUE(after);
  EXPECT_EQ(kf.undone(), 1);
  EXPECT_EQ(kf.held_back(), 0);
  EXPECT_FALSE(kf.coasting());
  EXPECT_LT(cv::norm(*after - truth(40)), 0.003);
  // A step the next measurement confirms is no outlier: nothing is undone.
  for (int i = 41; i < 60; ++i) kf.Update(i / 30.0, at(i));
  for (int i = 60; i < 63; ++i) kf.Update(i / 30.0, at(i) + cv::Vec3d(0, 0.012, 0));
  EXPECT_EQ(kf.undone(), 1);
  EXPECT_LT(cv::norm(*kf.Update(63 / 30.0, at(63) + cv::Vec3d(0, 0.012, 0)) -
                     (truth(63) + cv::Vec3d(0, 0.012, 0))),
            0.004);
}

// The same 5 cm jump of every point of the hand at once is no wrong fingertip:
// the hand was seen elsewhere (a new hand, frames missing from the recording),
// and each point is taken where it was measured in that frame. One point of
// the three jumping alone is still held back.
TEST(Kalman, TheWholeHandJumpingIsTakenAtOnce) {
  const std::vector<std::string> names = {"thumb_tip", "index_tip", "palm_center"};
  const std::map<std::string, cv::Vec3d> at = {{"thumb_tip", {-0.03, 0, 0.7}},
                                               {"index_tip", {0.03, -0.05, 0.7}},
                                               {"palm_center", {0, 0.04, 0.75}}};
  const cv::Vec3d jump(0.05, 0.02, 0);
  std::map<std::string, cv::Vec3d> jumped;
  for (const auto& [name, p] : at) jumped[name] = p + jump;
  {
    KalmanSmoother smoother{KalmanOptions{}};
    for (int i = 0; i < 30; ++i) smoother.Update(i / 30.0, at, names);
    const auto out = smoother.Update(30 / 30.0, jumped, names);
    for (const auto& name : names)
      EXPECT_LT(cv::norm(out.at(name).position_m - jumped.at(name)), 1e-9) << name;
  }
  {
    KalmanSmoother smoother{KalmanOptions{}};
    for (int i = 0; i < 30; ++i) smoother.Update(i / 30.0, at, names);
    std::map<std::string, cv::Vec3d> one = at;
    one["index_tip"] = jumped.at("index_tip");
    const auto out = smoother.Update(30 / 30.0, one, names);
    EXPECT_LT(cv::norm(out.at("index_tip").position_m - at.at("index_tip")), 0.002);
    EXPECT_LT(cv::norm(out.at("thumb_tip").position_m - at.at("thumb_tip")), 0.002);
  }
}

// The gate allows for the prediction's own uncertainty: right after a restart
// from a single measurement the velocity is unknown (1 m/s per axis), so a
// point 5 cm on one frame later is taken, not held back (a gate of a hand's
// acceleration and the measurement noise alone is 2.5 cm); once the filter has
// seen the point at rest for a second, the same 5 cm are held back.
TEST(Kalman, AnUncertainPredictionWidensTheGate) {
  const cv::Vec3d at(0, 0, 0.7), on(0.05, 0, 0.7);
  PointKalman fresh{KalmanOptions{}};
  fresh.Update(0.0, at);
  fresh.Update(1 / 30.0, on);
  EXPECT_EQ(fresh.held_back(), 0);
  PointKalman settled{KalmanOptions{}};
  for (int i = 0; i < 30; ++i) settled.Update(i / 30.0, at);
  settled.Update(30 / 30.0, on);
  EXPECT_EQ(settled.held_back(), 1);
}

TEST(Kalman, CoastsThroughShortGapsAndResetsAfterLongOnes) {
  // One steady model: its prediction stays certain, so max_coast_s decides.
  KalmanOptions o;
  o.SteadyModelOnly();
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

// A steady path is predicted through a gap, on the path, while the
// prediction is certain; then the filter lets go. Here the prediction's
// sigma passes max_coast_sigma_m (15 mm) after five frames, before
// max_coast_s (0.2 s, six): the manoeuvre model, which a hand's fastest
// turns need, keeps a share of the mixture of at least the chance of
// switching to it, and its prediction spreads fast.
TEST(Kalman, CoastsWhileThePredictionIsCertain) {
  PointKalman kf{KalmanOptions{}};
  const cv::Vec3d v(0.2, 0, 0);
  for (int i = 0; i < 60; ++i) kf.Update(i / 30.0, cv::Vec3d(0, 0, 1) + v * (i / 30.0));
  int coasted = 0;
  for (int i = 60; i < 70; ++i) {
    const auto p = kf.Update(i / 30.0, std::nullopt);
    if (!p) break;
    EXPECT_NEAR((*p)[0], 0.2 * i / 30.0, 0.003);
    ++coasted;
  }
  EXPECT_EQ(coasted, 5);
  EXPECT_FALSE(kf.initialised());
}

// A coasted point is never further from the last measured state than the
// hand's top speed allows plus coast_slack_m: here the path moves at twice the
// top speed, so the prediction leaves the allowed sphere after 0.15 s
// (0.2 t > 0.1 t + 0.015) and the point is lost, not reported.
TEST(Kalman, CoastingStaysWithinAHandsSpeed) {
  KalmanOptions o;
  o.max_speed_m_s = 0.1;
  PointKalman kf{o};
  const cv::Vec3d v(0.2, 0, 0), start(0, 0, 1);
  for (int i = 0; i < 60; ++i) kf.Update(i / 30.0, start + v * (i / 30.0));
  const cv::Vec3d last = start + v * (59 / 30.0);
  int coasted = 0;
  for (int i = 60; i < 70; ++i) {
    const auto p = kf.Update(i / 30.0, std::nullopt);
    if (!p) break;
    const double since = (i - 59) / 30.0;
    EXPECT_LE(cv::norm(*p - last), o.max_speed_m_s * since + o.coast_slack_m) << i;
    ++coasted;
  }
  EXPECT_EQ(coasted, 4);  // 4/30 s: 0.0267 m <= 0.0283 m; 5/30 s: 0.0333 m > 0.0317 m
  EXPECT_FALSE(kf.initialised());
}

// Right after a restart the velocity is unknown: a missing frame is reported
// as nothing rather than a guess that could be centimetres off.
TEST(Kalman, NoCoastingFromAnUncertainState) {
  PointKalman kf{KalmanOptions{}};
  for (int i = 0; i < 30; ++i) kf.Update(i / 30.0, cv::Vec3d(0.1 * i / 30.0, 0, 0.7));
  kf.Update(30 / 30.0, cv::Vec3d(0.5, 0, 0.7));  // beyond the gate: a restart
  EXPECT_FALSE(kf.Update(31 / 30.0, std::nullopt).has_value());
  EXPECT_FALSE(kf.initialised());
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
