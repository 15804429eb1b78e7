// The trackers behind the Tracker interface, on depth frames with known answers.
#include "tracking/tracker.h"

#include "camera/calibration.h"
#include "synth_track.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

// A flat wall at 1.2 m with a 10x10 px patch at 0.7 m: the closest tracker
// averages its `closest_pixels` nearest pixels, so up to 100 it reports the
// patch's depth; beyond, the mean takes in the wall.
TEST(ClosestTracker, AveragesItsNearestPixels) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const DepthTable table(*calib.depth_model);
  RawFrame f;
  f.depth = cv::Mat1w(kDepthHeight, kDepthWidth, table.MetresToRaw(1.2));
  f.depth(cv::Rect(300, 200, 10, 10)).setTo(table.MetresToRaw(0.7));
  auto z_with = [&](int pixels) {
    TrackerOptions o;
    o.kind = "closest";
    o.closest_pixels = pixels;
    o.detector.morphology_px = 0;
    const TrackFrame t = MakeTracker(calib, o)->Process(f);
    EXPECT_EQ(t.status, TrackStatus::kTracked);
    return (*t.points.at("closest").raw_m)[2];
  };
  const double z_patch = table[table.MetresToRaw(0.7)], z_wall = table[table.MetresToRaw(1.2)];
  EXPECT_NEAR(z_with(60), z_patch, 1e-6);
  EXPECT_NEAR(z_with(100), z_patch, 1e-6);
  // 200 pixels: the patch's 100 and 100 of the wall.
  EXPECT_NEAR(z_with(200), 0.5 * (z_patch + z_wall), 1e-6);
  TrackerOptions bad;
  bad.closest_pixels = 0;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_EQ(why, "tracker.closest_pixels = 0: must be >= 1");
}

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
