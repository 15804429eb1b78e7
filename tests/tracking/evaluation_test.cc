#include "tracking/evaluation.h"

#include <fstream>
#include <limits>

#include "core/error.h"
#include "core/stats.h"
#include "pipeline/track.h"
#include "test_util.h"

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
    f.points["thumb_tip"].filtered_m = (swap ? x : t) + o;
    f.points["thumb_tip"].raw_m = (swap ? x : t) + o;
    f.points["index_tip"].filtered_m = (swap ? t : x) + o;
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
      f.points[name].filtered_m = truth + cv::Vec3d(coasting ? 0.02 : 0.002, 0, 0);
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

// The figure: a panel per scored point, its trace at the error's height.
TEST(Evaluation, ErrorFigureHasAPanelPerPoint) {
  std::vector<ErrorRow> rows;
  for (int f = 0; f < 50; ++f) {
    rows.push_back({f, "thumb_tip", 0.7, 10.0, 1.0});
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
