// The hand tracker on the synthetic sequences, scored against their ground truth.
#include <fstream>

#include "pipeline/track.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

Evaluation TrackAndScore(const std::string& scene, const TempDir& dir,
                         nlohmann::json* summary = nullptr) {
  synth::SynthOptions s;
  s.scene = scene;
  s.output = dir / scene;
  synth::RunSynth(s);
  TrackOptions t;
  t.input = s.output;
  t.calibration = (s.output / "calibration.yaml").string();
  t.output = dir / ("track-" + scene);
  const TrackSummary ts = RunTrack(t);
  if (summary) *summary = ts.ToJson();
  EvaluateOptions e;
  e.track = t.output;
  e.groundtruth = s.output / "groundtruth.csv";
  e.output = dir / ("eval-" + scene);
  return RunEvaluate(e);
}

void ExpectAcceptance(const Evaluation& ev, const std::string& scene, double p95_mm = 25.0) {
  EXPECT_LE(ev.tips_3d_mm.median, 10.0) << scene;
  EXPECT_LE(ev.tips_3d_mm.p95, p95_mm) << scene;
  EXPECT_GE(ev.frames_both_tips_detected, 0.98 * ev.frames_both_tips_visible) << scene;
  EXPECT_LE(ev.identity_swaps, 0.01 * ev.frames_both_tips_detected) << scene;
  EXPECT_GT(ev.frames_both_tips_visible, 100) << scene;
  for (const char* tip : {"thumb_tip", "index_tip"}) {
    const PointEvaluation& p = ev.points.at(tip);
    // Jitter over the whole sequence holds the motion's own second differences:
    // the filter is held to halving it where the hand is at rest (ExpectFilterHelps).
    EXPECT_LT(p.jitter_filtered_mm, p.jitter_raw_mm) << scene << " " << tip;
    EXPECT_LE(std::abs(p.lag_frames), 1) << scene << " " << tip;
  }
}

// The filter makes no tip's p95 worse than its measurements', keeps the
// median within `median_slack_mm` of theirs, and halves the jitter where the
// hand is at rest.
void ExpectFilterHelps(const Evaluation& ev, const std::string& scene,
                       double median_slack_mm = 0.0) {
  for (const char* tip : {"thumb_tip", "index_tip"}) {
    const PointEvaluation& p = ev.points.at(tip);
    EXPECT_LE(p.error_3d_mm.median, p.raw_error_3d_mm.median + median_slack_mm)
        << scene << " " << tip;
    EXPECT_LE(p.error_3d_mm.p95, p.raw_error_3d_mm.p95) << scene << " " << tip;
    if (p.rest_frames < 20) continue;
    EXPECT_LE(p.jitter_rest_filtered_mm, 0.5 * p.jitter_rest_raw_mm) << scene << " " << tip;
  }
}

TEST(TrackerAcceptance, OpenHand) {
  TempDir dir;
  const Evaluation ev = TrackAndScore("open-hand", dir);
  ExpectAcceptance(ev, "open-hand");
  ExpectFilterHelps(ev, "open-hand");
  // Precision where the view is easy: the measured thumb within 3 mm (median);
  // the index, 4 mm here, is held to 5 mm.
  EXPECT_LE(ev.points.at("thumb_tip").raw_error_3d_mm.median, 3.0);
  EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.median, 5.0);
}

// Fast motion between rests: the filter must not lag.
TEST(TrackerAcceptance, Wave) {
  TempDir dir;
  const Evaluation ev = TrackAndScore("wave", dir);
  ExpectAcceptance(ev, "wave");
  // Where the measured tips are within 2-2.5 mm (median), the filter's median
  // is up to 0.3 mm above theirs in the sweep: the bound it holds, not yet "never worse".
  ExpectFilterHelps(ev, "wave", 0.5);
  EXPECT_GE(ev.points.at("index_tip").rest_frames, 40);  // both rests are scored
}

TEST(TrackerAcceptance, Pinch) {
  TempDir dir;
  nlohmann::json summary;
  ExpectAcceptance(TrackAndScore("pinch", dir, &summary), "pinch");
  EXPECT_EQ(summary["frames"], 210);
}

// Both tips are found in at least 90 % of the frames that show them, in every
// 25 cm band out to 1.5 m (the detector's far limit is 1.6 m).
TEST(TrackerAcceptance, DistanceSweep) {
  TempDir dir;
  const Evaluation ev = TrackAndScore("distance-sweep", dir);
  int bins = 0;
  for (const DetectionBin& b : ev.detection_by_distance) {
    if (b.to_m > 1.5 + 1e-9) continue;
    ++bins;
    EXPECT_GE(b.detected, 0.9 * static_cast<double>(b.visible))
        << b.from_m << "-" << b.to_m << " m";
  }
  EXPECT_EQ(bins, 4);  // 0.5-0.75, ..., 1.25-1.5 m: nearer, the Kinect measures nothing
  ExpectFilterHelps(ev, "distance-sweep");
}

}  // namespace
}  // namespace depthgrasp
