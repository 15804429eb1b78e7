// The trackers behind the Tracker interface, on depth frames with known answers.
#include "tracking/tracker.h"

#include "camera/calibration.h"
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

}  // namespace
}  // namespace depthgrasp
