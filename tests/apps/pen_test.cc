// The pen's pieces on constructed inputs with known answers: arc-length
// resampling, stroke breaks, zone counts and scoring.
#include <gtest/gtest.h>

#include <cmath>

#include "apps/pen.h"
#include "camera/back_projector.h"
#include "core/error.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

PinholeCamera Camera() {
  PinholeCamera c;
  c.fx = c.fy = 580;
  c.cx = 320;
  c.cy = 240;
  return c;
}

TrackFrame Frame(int64_t i, std::optional<cv::Vec3d> p,
                 TrackStatus status = TrackStatus::kTracked) {
  TrackFrame f;
  f.frame = i;
  f.device_ts = static_cast<uint32_t>(i * kDeviceTicksPerFrame);
  f.t_s = i / 30.0;
  f.status = p ? status : TrackStatus::kNoHand;
  TrackedPoint tp;
  if (p) tp.filtered = PointState{f.t_s, *p, {}};
  f.points["closest"] = tp;
  return f;
}

TEST(Pen, ResamplesAtEvenArcLength) {
  // A straight line sampled unevenly, then a quarter circle.
  const std::vector<cv::Vec3d> line = {{0, 0, 1}, {0.003, 0, 1}, {0.0031, 0, 1}, {0.011, 0, 1}};
  const auto r = ResampleByArcLength(line, 0.002);
  ASSERT_EQ(r.size(), 7u);  // 0, 2, 4, 6, 8, 10 mm and the end at 11 mm
  for (size_t k = 0; k + 1 < r.size(); ++k) EXPECT_NEAR(r[k][0], 0.002 * k, 1e-12);
  EXPECT_NEAR(r.back()[0], 0.011, 1e-12);
  std::vector<cv::Vec3d> arc;
  for (int k = 0; k <= 90; ++k) {
    const double a = M_PI / 2 * std::pow(k / 90.0, 1.5);  // uneven angles
    arc.push_back({0.1 * std::cos(a), 0.1 * std::sin(a), 1});
  }
  const auto q = ResampleByArcLength(arc, 0.005);
  for (size_t k = 1; k + 1 < q.size(); ++k) {
    EXPECT_NEAR(cv::norm(q[k] - cv::Vec3d(0, 0, 1)), 0.1, 2e-5);  // on the circle
    EXPECT_NEAR(cv::norm(q[k] - q[k - 1]), 0.005, 2e-5);          // chord of a 5 mm arc
  }
}

TEST(Pen, ParsesZonesAndRejectsBadOnes) {
  const Zone z = ParseZone("0.1,-0.2,1.0,-0.1,0.2,0.8", 3);
  EXPECT_EQ(z.name, "zone3");
  EXPECT_EQ(z.min_m, cv::Vec3d(-0.1, -0.2, 0.8));
  EXPECT_EQ(z.max_m, cv::Vec3d(0.1, 0.2, 1.0));
  EXPECT_THROW(ParseZone("0,0,1,1,1", 0), UsageError);
  EXPECT_THROW(ParseZone("0,0,1,1,1,x", 0), UsageError);
  EXPECT_THROW(ParseZone("0,0,-1,1,1,-0.5", 0), UsageError);
  try {
    ParseZone("0,0,1,1,1,2m", 0);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("'2m' is not a number"), std::string::npos) << e.what();
  }
}

TEST(Pen, StrokesBreakOutsideTheBandAndAfterLongGaps) {
  PenOptions o;
  o.near_m = 0.6, o.far_m = 0.9, o.gap_ms = 150;
  PenSession pen(o, Camera());
  auto at = [](int i) { return cv::Vec3d(0.001 * i, 0, 0.8); };
  int i = 0;
  for (; i < 10; ++i) pen.Add(Frame(i, at(i)), {});                 // stroke 0
  for (; i < 13; ++i) pen.Add(Frame(i, cv::Vec3d(0, 0, 1.0)), {});  // out of the band
  for (; i < 20; ++i) pen.Add(Frame(i, at(i)), {});                 // stroke 1 ...
  for (; i < 23; ++i) pen.Add(Frame(i, std::nullopt), {});          // 133 ms without a point
  for (; i < 30; ++i) pen.Add(Frame(i, at(i)), {});                 // ... goes on
  for (; i < 36; ++i) pen.Add(Frame(i, at(i), TrackStatus::kCoasting), {});  // predicted: 200 ms
  for (; i < 40; ++i) pen.Add(Frame(i, at(i)), {});                          // stroke 2
  for (; i < 42; ++i) pen.Add(Frame(i, cv::Vec3d(0, 0, 0.5)), {});
  pen.Add(Frame(i++, at(0)), {});  // one point: dropped as noise
  const auto& s = pen.Finish();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].points.size(), 10u);
  EXPECT_EQ(s[1].points.size(), 14u);
  EXPECT_EQ(s[1].points.front().frame, 13);
  EXPECT_EQ(s[1].points.back().frame, 29);
  EXPECT_EQ(s[2].points.front().frame, 36);
  EXPECT_NEAR(s[0].length_m, 0.009, 1e-12);
  EXPECT_NEAR(s[0].points[3].pixel.x, 320 + 580 * 0.003 / 0.8, 1e-9);
}

TEST(Pen, RegionLimitsThePen) {
  PenOptions o;
  o.region = cv::Rect(310, 200, 15, 80);
  PenSession pen(o, Camera());
  for (int i = 0; i < 20; ++i) pen.Add(Frame(i, cv::Vec3d(0.002 * i - 0.02, 0, 0.8)), {});
  const auto& s = pen.Finish();
  ASSERT_EQ(s.size(), 1u);
  for (const PenPoint& p : s[0].points) EXPECT_TRUE(o.region.contains(cv::Point(p.pixel)));
  EXPECT_LT(s[0].points.size(), 20u);
}

TEST(Pen, ZonesCountTheirPointsAndReportEntries) {
  PenOptions o;
  o.zones = {ParseZone("-0.05,-0.05,0.7,0.05,0.05,0.9", 0),
             ParseZone("-0.05,-0.05,1,0.05,0.05,1.2", 1)};
  o.zone_min_points = 100;
  const PinholeCamera cam = Camera();
  PenSession pen(o, cam);
  const cv::Mat2f rays = BackProjector(cam).rays();
  for (int i = 0; i < 6; ++i) {
    cv::Mat1f z(480, 640, 0.0f);
    if (i >= 2 && i < 4) z(cv::Rect(300, 220, 60, 50)).setTo(0.8f);  // a block, partly in zone0
    pen.Add(Frame(i, std::nullopt), z);
    int expected = 0;  // independent count: the same pixels back-projected by the rays
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u)
        if (z(v, u) > 0) {
          const double x = rays(v, u)[0] * z(v, u), y = rays(v, u)[1] * z(v, u);
          expected += std::abs(x) <= 0.05 && std::abs(y) <= 0.05;
        }
    const ZoneSample& s0 = pen.zone_samples()[static_cast<size_t>(2 * i)];
    const ZoneSample& s1 = pen.zone_samples()[static_cast<size_t>(2 * i + 1)];
    EXPECT_EQ(s0.points, expected) << i;
    EXPECT_EQ(s1.points, 0) << i;
    if (i >= 2 && i < 4) {
      EXPECT_GT(expected, 1500);
    }
  }
  const auto& zs = pen.zone_samples();
  EXPECT_EQ(zs[4].event, "entered");
  EXPECT_EQ(zs[8].event, "left");
  EXPECT_EQ(pen.ZoneSummary()["zone0"]["frames_inside"], 2);
  EXPECT_EQ(pen.ZoneSummary()["zone0"]["entered"], 1);
  EXPECT_EQ(pen.ZoneSummary()["zone1"]["entered"], 0);
}

TEST(Pen, ScoresPathErrorStrokesAndLatency) {
  test::TempDir dir;
  // Truth: a circle of radius 5 cm at 0.8 m over frames 0..89; lag of 2 frames and
  // a 1 mm offset along z in the drawn points; a second, spurious stroke.
  auto circle = [](int i) {
    const double a = 2 * M_PI * i / 90.0;
    return cv::Vec3d(0.05 * std::cos(a), 0.05 * std::sin(a), 0.8);
  };
  {
    std::ofstream f(dir / "truth.csv");
    f << "frame,device_ts,stroke,x_m,y_m,z_m,u,v\n";
    for (int i = 0; i < 92; ++i) {
      const cv::Vec3d p = circle(i);
      f << i << ",0,0," << p[0] << "," << p[1] << "," << p[2] << ",0,0\n";
    }
    f << "92,0,,,,,,\n";
  }
  PenOptions o;
  PenSession pen(o, Camera());
  for (int i = 2; i < 92; ++i) pen.Add(Frame(i, circle(i - 2) + cv::Vec3d(0, 0, 0.001)), {});
  for (int i = 92; i < 95; ++i) pen.Add(Frame(i, std::nullopt), {});
  for (int i = 100; i < 110; ++i) pen.Add(Frame(i, cv::Vec3d(0, 0.004 * i - 0.42, 0.8)), {});
  const PenScore s = ScorePen(pen.Finish(), CsvTable::Read(dir / "truth.csv"), o, Camera());
  EXPECT_EQ(s.truth_strokes, 1);
  EXPECT_EQ(s.strokes, 2);
  EXPECT_EQ(s.spurious_strokes, 1);
  EXPECT_EQ(s.latency_frames, 2);
  EXPECT_EQ(s.truth_points, 92);
  // The circle's points are 1 mm off the truth; the spurious stroke crosses the
  // centre, 14-50 mm from it, and is a tenth of the drawn path.
  EXPECT_GT(s.path_p95_mm, 30);
  PenSession only_circle(o, Camera());
  for (int i = 2; i < 92; ++i)
    only_circle.Add(Frame(i, circle(i - 2) + cv::Vec3d(0, 0, 0.001)), {});
  const PenScore c = ScorePen(only_circle.Finish(), CsvTable::Read(dir / "truth.csv"), o, Camera());
  EXPECT_NEAR(c.path_mean_mm, 1.0, 0.05);
  EXPECT_NEAR(c.path_p95_mm, 1.0, 0.05);
}

}  // namespace
}  // namespace depthgrasp
