#include "tracking/evaluation.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "core/error.h"
#include "core/stats.h"
#include "test_util.h"
#include "tracking/session.h"

namespace depthgrasp {
namespace {

using test::TempDir;

// Writes a ground truth with thumb and index moving along x, and a track that is
// the truth plus a fixed offset (optionally with thumb and index exchanged).
void WriteTables(const TempDir& dir, double offset_m, bool swap, int frames, int track_frames) {
  std::ofstream gt(dir / "gt.csv");
  gt << "frame,device_ts,host_s,thumb_tip_x,thumb_tip_y,thumb_tip_z,thumb_tip_visible,index_tip_x,"
        "index_tip_y,index_tip_z,"
        "index_tip_visible\n";
  std::vector<TrackFrame> track;
  for (int i = 0; i < frames; ++i) {
    const cv::Vec3d t(0.01 * i, 0, 0.7), x(0.01 * i, -0.05, 0.7);
    gt << i << ",0," << i / 30.0 << "," << t[0] << "," << t[1] << "," << t[2] << ",1," << x[0]
       << "," << x[1] << "," << x[2] << ",1\n";
    TrackFrame f;
    f.frame = i;
    f.t_s = i / 30.0;
    f.status = TrackStatus::kTracked;
    const cv::Vec3d o(offset_m, 0, 0);
    f.points["thumb_tip"].filtered = PointState{f.t_s, (swap ? x : t) + o, {}};
    f.points["thumb_tip"].raw_m = (swap ? x : t) + o;
    f.points["index_tip"].filtered = PointState{f.t_s, (swap ? t : x) + o, {}};
    f.points["index_tip"].raw_m = (swap ? t : x) + o;
    if (i < track_frames) track.push_back(f);
  }
  std::ofstream tr(dir / "track.csv");
  const std::vector<std::string> names = {"thumb_tip", "index_tip"};
  tr << TrackCsvHeader(names);
  for (const auto& f : track) tr << TrackCsvRow(f, names);
}

PinholeCamera Cam() {
  PinholeCamera c;
  c.fx = c.fy = 580;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

TEST(Evaluation, KnownOffsetGivesThatError) {
  TempDir dir;
  WriteTables(dir, 0.003, false, 40, 40);
  const Evaluation ev = EvaluateTrack(CsvTable::Read(dir / "track.csv"),
                                      CsvTable::Read(dir / "gt.csv"), Cam(), nullptr);
  EXPECT_NEAR(ev.tips_3d_mm.median, 3.0, 1e-6);
  EXPECT_NEAR(ev.tips_3d_mm.p95, 3.0, 1e-6);
  EXPECT_EQ(ev.frames_both_tips_visible, 40);
  EXPECT_EQ(ev.frames_both_tips_detected, 40);
  EXPECT_EQ(ev.identity_swaps, 0);
  // 3 mm at 0.7 m is 580 * 0.003 / 0.7 = 2.49 px.
  EXPECT_NEAR(ev.points.at("thumb_tip").error_2d_px.median, 2.486, 0.01);
  EXPECT_NEAR(ev.points.at("thumb_tip").jitter_raw_mm, 0.0, 1e-6);  // straight line, constant speed
  EXPECT_EQ(ev.points.at("thumb_tip").lag_frames, 0);
}

// Frames the filter coasts through (no measurement) count in the filtered
// error, not in the raw one; measured_frames_error_3d_mm compares the two on
// the same frames.
TEST(Evaluation, CoastedFramesAreScoredApart) {
  TempDir dir;
  WriteTables(dir, 0.003, false, 40, 40);
  const CsvTable gt = CsvTable::Read(dir / "gt.csv");
  std::vector<TrackFrame> track;
  const std::vector<std::string> names = {"thumb_tip", "index_tip"};
  for (int i = 0; i < 40; ++i) {
    TrackFrame f;
    f.frame = i;
    f.t_s = i / 30.0;
    const bool coasting = i >= 30;  // the last quarter: 20 mm off, no measurement
    f.status = coasting ? TrackStatus::kCoasting : TrackStatus::kTracked;
    for (const auto& name : names) {
      const cv::Vec3d truth = *gt.Point3(static_cast<size_t>(i), name);
      f.points[name].filtered =
          PointState{f.t_s, truth + cv::Vec3d(coasting ? 0.02 : 0.002, 0, 0), {}};
      if (!coasting) f.points[name].raw_m = truth + cv::Vec3d(0.003, 0, 0);
    }
    track.push_back(f);
  }
  {
    std::ofstream tr(dir / "track.csv");
    tr << TrackCsvHeader(names);
    for (const auto& f : track) tr << TrackCsvRow(f, names);
  }
  const Evaluation ev = EvaluateTrack(CsvTable::Read(dir / "track.csv"), gt, Cam(), nullptr);
  const PointEvaluation& p = ev.points.at("thumb_tip");
  EXPECT_NEAR(p.error_3d_mm.p95, 20.0, 1e-6);
  EXPECT_NEAR(p.raw_error_3d_mm.p95, 3.0, 1e-6);
  EXPECT_EQ(p.measured_frames_error_3d_mm.count, 30);
  EXPECT_NEAR(p.measured_frames_error_3d_mm.p95, 2.0, 1e-6);
  EXPECT_EQ(ev.frames_both_tips_detected, 30);
  // On those frames the filter is 1 mm nearer the truth in every one.
  for (const QuantileDifference& d : {p.filter_effect_median_mm, p.filter_effect_p95_mm}) {
    EXPECT_NEAR(d.value, -1.0, 1e-6);
    EXPECT_NEAR(d.low, -1.0, 1e-6);
    EXPECT_NEAR(d.high, -1.0, 1e-6);
  }
}

// A stationary AR(1) series of `n` values with unit variance and lag-one
// correlation rho.
std::vector<double> Ar1(size_t n, double rho, std::mt19937* rng) {
  std::normal_distribution<double> g;
  std::vector<double> x(n);
  x[0] = g(*rng);
  for (size_t i = 1; i < n; ++i) x[i] = rho * x[i - 1] + std::sqrt(1 - rho * rho) * g(*rng);
  return x;
}

// Errors that drift with time (AR(1), correlation 0.8 from frame to frame:
// a 1.5 mm bias with 0.5 mm of scatter), two independent series of 200
// frames with one distribution, so the true difference of their medians is
// zero. The interval from runs of 15 frames covers it in 86 % of the trials
// (343 of 400; 95 % is the nominal rate, which a moving-block bootstrap
// approaches from below as the series grow: 89 % in 1000 trials, 85-88 % with
// runs of 25-40 frames). Resampling single frames, as if they were
// independent, makes it about three times too narrow ((1 + 0.8) / (1 - 0.8) =
// 9 times the variance): it covers zero in 57 % of them.
TEST(FilterEffect, TheIntervalCoversTheTrueDifferenceOfDriftingErrors) {
  std::mt19937 rng(7);
  constexpr int kTrials = 400;
  int covered_by_runs = 0, covered_by_frames = 0;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<double> a = Ar1(200, 0.8, &rng), b = Ar1(200, 0.8, &rng);
    for (auto* v : {&a, &b})
      for (double& x : *v) x = std::abs(1.5 + 0.5 * x);
    const QuantileDifference runs = PairedQuantileDifferences(a, b, {0.5}, 15, 500, t)[0];
    const QuantileDifference frames = PairedQuantileDifferences(a, b, {0.5}, 1, 500, t)[0];
    EXPECT_LE(runs.low, runs.value);
    EXPECT_GE(runs.high, runs.value);
    covered_by_runs += runs.low <= 0 && runs.high >= 0;
    covered_by_frames += frames.low <= 0 && frames.high >= 0;
  }
  EXPECT_GE(covered_by_runs, 0.80 * kTrials);
  EXPECT_LE(covered_by_frames, 0.70 * kTrials);
}

// A filter 0.5 mm worse in every frame is found worse; its measured
// difference is the shift, and the verdict is in the brief report.
TEST(FilterEffect, AShiftedErrorIsFoundWorseAndReported) {
  std::mt19937 rng(3);
  std::vector<double> raw = Ar1(150, 0.8, &rng), filtered(150);
  for (size_t i = 0; i < raw.size(); ++i) {
    raw[i] = std::abs(1.5 + 0.5 * raw[i]);
    filtered[i] = raw[i] + 0.5;
  }
  const std::vector<QuantileDifference> d =
      PairedQuantileDifferences(filtered, raw, {0.5, 0.95}, 15);
  for (const QuantileDifference& x : d) {
    EXPECT_NEAR(x.value, 0.5, 1e-9);
    EXPECT_GT(x.low, 0.0);
  }
  // Non-finite pairs are left out; nothing left gives NaN.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(PairedQuantileDifferences({nan}, {1.0}, {0.5}, 15)[0].value));
  EXPECT_NEAR(PairedQuantileDifferences({nan, 2.0}, {1.0, 1.5}, {0.5}, 15)[0].value, 0.5, 1e-12);

  Evaluation ev;
  ev.frames_both_tips_visible = ev.frames_both_tips_detected = 150;
  ev.points["index_tip"].filter_effect_p95_mm = d[1];
  EXPECT_NE(ev.BriefReport().find("filter worse than its measurements (95 %): index_tip p95 +0.50"),
            std::string::npos)
      << ev.BriefReport();
}

// Rest jitter counts only the frames where the truth stands still; detection
// by distance puts every frame in its 25 cm band.
TEST(Evaluation, RestJitterAndDetectionByDistance) {
  TempDir dir;
  WriteTables(dir, 0.003, false, 40, 40);  // moving at 0.3 m/s: never at rest
  const Evaluation ev = EvaluateTrack(CsvTable::Read(dir / "track.csv"),
                                      CsvTable::Read(dir / "gt.csv"), Cam(), nullptr);
  EXPECT_EQ(ev.points.at("thumb_tip").rest_frames, 0);
  ASSERT_EQ(ev.detection_by_distance.size(), 1u);  // both tips at 0.7 m
  EXPECT_DOUBLE_EQ(ev.detection_by_distance[0].from_m, 0.5);
  EXPECT_DOUBLE_EQ(ev.detection_by_distance[0].to_m, 0.75);
  EXPECT_EQ(ev.detection_by_distance[0].visible, 40);
  EXPECT_EQ(ev.detection_by_distance[0].detected, 40);
}

// The figure: a panel per scored point, its traces (filtered, and measured
// where there is a measurement) at the errors' heights.
TEST(Evaluation, ErrorFigureHasAPanelPerPoint) {
  std::vector<ErrorRow> rows;
  for (int f = 0; f < 50; ++f) {
    rows.push_back({f, "thumb_tip", 0.7, 10.0, 1.0, 20.0});
    rows.push_back({f, "index_tip", 0.7, 40.0, 4.0});
  }
  const cv::Mat3b img = DrawErrorTraces(rows, 50);
  EXPECT_EQ(img.rows, 2 * 130 + 25);
  // In each panel, the column in the middle has trace-coloured pixels only near
  // the error's height (the y axis spans 0-50 mm over the panel's frame).
  auto trace_rows = [&](int panel) {
    std::vector<int> ys;
    for (int y = panel * 130; y < (panel + 1) * 130; ++y) {
      const cv::Vec3b c = img(y, 450);
      if (c[0] > 150 && c[2] < 120) ys.push_back(y);
    }
    return ys;
  };
  const auto thumb = trace_rows(0), index = trace_rows(1);
  ASSERT_FALSE(thumb.empty());
  ASSERT_FALSE(index.empty());
  // 10 mm is 4/5 of the way down a frame from y 30 to y 108; 40 mm is 1/5.
  EXPECT_NEAR(thumb.front(), 30 + 0.8 * 78, 3);
  EXPECT_NEAR(index.front() - 130, 30 + 0.2 * 78, 3);
  // The measured trace, grey: the thumb's at 20 mm (3/5 of the way down), none for the index.
  auto grey_rows = [&](int panel) {
    std::vector<int> ys;
    for (int y = panel * 130 + 25; y < (panel + 1) * 130; ++y) {
      const cv::Vec3b c = img(y, 450);
      if (std::abs(c[0] - 170) < 20 && std::abs(c[1] - 170) < 20 && std::abs(c[2] - 170) < 20)
        ys.push_back(y);
    }
    return ys;
  };
  const auto thumb_raw = grey_rows(0);
  ASSERT_FALSE(thumb_raw.empty());
  EXPECT_NEAR(thumb_raw.front(), 30 + 0.6 * 78, 3);
  EXPECT_TRUE(grey_rows(1).empty());
}

// Nothing scored (labels of frames without a hand): the figure says so
// instead of showing an empty page.
TEST(Evaluation, ErrorFigureWithoutRowsSaysSo) {
  const cv::Mat3b img = DrawErrorTraces({}, 36);
  int dark = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) dark += img(y, x)[0] < 128;
  EXPECT_GT(dark, 200);  // the sentence's strokes
}

TEST(Evaluation, CountsIdentitySwaps) {
  TempDir dir;
  WriteTables(dir, 0.0, true, 30, 30);
  const Evaluation ev = EvaluateTrack(CsvTable::Read(dir / "track.csv"),
                                      CsvTable::Read(dir / "gt.csv"), Cam(), nullptr);
  EXPECT_EQ(ev.identity_swaps, 30);
  EXPECT_NEAR(ev.tips_3d_mm.median, 50.0, 1e-6);
}

// The index reported on the middle finger is no swap but a wrong finger; a
// swap is one too; an index 10 mm off its own finger is neither.
TEST(Evaluation, CountsTipsOnAWrongFinger) {
  TempDir dir;
  std::ofstream gt(dir / "gt.csv");
  gt << "frame,device_ts,host_s,thumb_tip_x,thumb_tip_y,thumb_tip_z,thumb_tip_visible,"
        "index_tip_x,index_tip_y,index_tip_z,index_tip_visible,middle_tip_x,middle_tip_y,"
        "middle_tip_z,middle_tip_visible\n";
  std::ofstream tr(dir / "track.csv");
  const std::vector<std::string> names = {"thumb_tip", "index_tip"};
  tr << TrackCsvHeader(names);
  const cv::Vec3d thumb(0.05, 0, 0.7), index(0, -0.08, 0.7), middle(-0.02, -0.09, 0.7);
  for (int i = 0; i < 30; ++i) {
    gt << i << ",0," << i / 30.0;
    for (const cv::Vec3d& p : {thumb, index, middle})
      gt << "," << p[0] << "," << p[1] << "," << p[2] << ",1";
    gt << "\n";
    TrackFrame f;
    f.frame = i;
    f.t_s = i / 30.0;
    f.status = TrackStatus::kTracked;
    // Frames 0-9 on the middle finger, 10-14 swapped, the rest 10 mm off.
    const cv::Vec3d t = i >= 10 && i < 15 ? index : thumb;
    const cv::Vec3d x = i < 10 ? middle : i < 15 ? thumb : index + cv::Vec3d(0.01, 0, 0);
    f.points["thumb_tip"].raw_m = t;
    f.points["thumb_tip"].filtered = PointState{f.t_s, t, {}};
    f.points["index_tip"].raw_m = x;
    f.points["index_tip"].filtered = PointState{f.t_s, x, {}};
    tr << TrackCsvRow(f, names);
  }
  gt.close();
  tr.close();
  const Evaluation ev = EvaluateTrack(CsvTable::Read(dir / "track.csv"),
                                      CsvTable::Read(dir / "gt.csv"), Cam(), nullptr);
  EXPECT_EQ(ev.identity_swaps, 5);
  EXPECT_EQ(ev.wrong_finger, 15);
  EXPECT_EQ(ev.ToJson()["wrong_finger"], 15);
}

TEST(Evaluation, RefusesMismatchedFrames) {
  TempDir dir;
  WriteTables(dir, 0.0, false, 30, 29);
  test::ExpectThrowWith<DataError>(
      [&] {
        EvaluateTrack(CsvTable::Read(dir / "track.csv"), CsvTable::Read(dir / "gt.csv"), Cam(),
                      nullptr);
      },
      {"track.csv", "29 frames", "30"});
}

}  // namespace
}  // namespace depthgrasp

namespace depthgrasp {
namespace {

// A ground truth at an absurd distance (a fuzzed groundtruth.csv found 5.6e67 m)
// still has a bin instead of an integer overflow.
TEST(Evaluation, DistanceBinsTakeAnyDistance) {
  const DistanceBins bins(0.1);
  EXPECT_EQ(bins.Index(0.25), 2);
  EXPECT_DOUBLE_EQ(bins.Centre(bins.Index(0.25)), 0.25);
  EXPECT_EQ(bins.Index(-0.05), -1);
  EXPECT_EQ(bins.Index(5.55e67), 1000000000);
  EXPECT_EQ(bins.Index(-5.55e67), -1000000000);
  EXPECT_EQ(bins.Index(std::numeric_limits<double>::quiet_NaN()), 0);
}

}  // namespace
}  // namespace depthgrasp
