// The track command on a synthetic recording: what its summary says.
#include <string>

#include "core/csv.h"
#include "pipeline/track.h"
#include "synth_track.h"
#include "test_util.h"
#include "tracking/tracker.h"

namespace depthgrasp {
namespace {

// The synthetic pinch shows its hand from the first frame: with the
// background learned from the first 5, each of them is said to hold a hand,
// and the run warns that the background holds it. Frames the background
// learns from are never tracked.
TEST(HandTracker, AHandInViewWhileTheBackgroundLearnsIsSaid) {
  test::TempDir dir;
  synth::SynthOptions s;
  s.scene = "pinch";
  s.seed = 1;
  s.frames = 20;
  TrackerOptions background;
  background.background.frames = 5;
  TrackSummary r;
  TrackOptions t = test::SynthAndTrack(s, dir.path(), background, &r);
  EXPECT_EQ(r.rejected_counts.at(kHandWhileLearning), 5);
  EXPECT_EQ(r.rejected_counts.count(kLearning), 0u);
  ASSERT_EQ(r.Warnings().size(), 1u);
  EXPECT_NE(r.Warnings()[0].find("5 of the 5 frames"), std::string::npos) << r.Warnings()[0];
  const CsvTable track = CsvTable::Read(t.output / "track.csv");
  const int status = track.Column("status");
  for (size_t row = 0; row < 5; ++row) EXPECT_EQ(track.Text(row, status), "no_hand");
  // Without a background the same frames are tracked.
  t.tracker = TrackerOptions();
  t.output = dir / "track0";
  const TrackSummary plain = RunTrack(t);
  EXPECT_GE(plain.status_counts.at("tracked"), 18);
  EXPECT_TRUE(plain.Warnings().empty());
}

}  // namespace
}  // namespace depthgrasp
