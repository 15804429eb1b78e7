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
    EXPECT_LE(p.jitter_filtered_mm, 0.5 * p.jitter_raw_mm) << scene << " " << tip;
    EXPECT_LE(std::abs(p.lag_frames), 1) << scene << " " << tip;
  }
}

// The filter makes no tip worse than its measurements, median or p95, and
// halves the jitter where the hand is at rest.
void ExpectFilterHelps(const Evaluation& ev, const std::string& scene) {
  for (const char* tip : {"thumb_tip", "index_tip"}) {
    const PointEvaluation& p = ev.points.at(tip);
    EXPECT_LE(p.error_3d_mm.median, p.raw_error_3d_mm.median) << scene << " " << tip;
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
}

// Fast motion between rests: the filter must not lag.
TEST(TrackerAcceptance, Wave) {
  TempDir dir;
  const Evaluation ev = TrackAndScore("wave", dir);
  ExpectAcceptance(ev, "wave");
  ExpectFilterHelps(ev, "wave");
  EXPECT_GE(ev.points.at("index_tip").rest_frames, 40);  // both rests are scored
}

TEST(TrackerAcceptance, Pinch) {
  TempDir dir;
  nlohmann::json summary;
  ExpectAcceptance(TrackAndScore("pinch", dir, &summary), "pinch");
  EXPECT_EQ(summary["frames"], 210);
}

}  // namespace
}  // namespace depthgrasp
