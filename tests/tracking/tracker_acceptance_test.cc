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

TEST(TrackerAcceptance, OpenHand) {
  TempDir dir;
  ExpectAcceptance(TrackAndScore("open-hand", dir), "open-hand");
}

TEST(TrackerAcceptance, Pinch) {
  TempDir dir;
  nlohmann::json summary;
  ExpectAcceptance(TrackAndScore("pinch", dir, &summary), "pinch");
  EXPECT_EQ(summary["frames"], 210);
}

}  // namespace
}  // namespace depthgrasp
