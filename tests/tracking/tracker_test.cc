// The trackers behind the Tracker interface, on depth frames with known answers.
#include "tracking/tracker.h"

#include "camera/calibration.h"
#include "synth/hand.h"
#include "synth/sensor.h"
#include "test_util.h"
#include "tracking/detector_test_util.h"
#include "tracking/session.h"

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
    o.detector.segment.morphology_px = 0;
    const TrackFrame t = MakeTracker(calib, o)->Process(DepthFrame(f, MakeDepthTable(calib)));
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

// Last frame's identities say where thumb and index are only while the hand
// cannot have moved far: no longer than the filter coasts. The flat right
// hand upside down, its thumb tip where the upright hand's index tip will be
// and its index tip where that thumb's will be, then the upright hand: one
// frame later the identities follow last frame's (the thumb on the index;
// the shape must say otherwise for a few frames to overrule them); 0.67 s
// later (frames that far apart, as a recording of every 20th frame holds
// them), the hand's own shape names them.
TEST(HandTracker, LastFramesIdentitiesHoldOnlyWhileTheFilterCoasts) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const DepthTable table = MakeDepthTable(calib);
  const FlatHand right = MakeFlatHand();
  const cv::Mat1b right_mask = right.z < 1.0f;
  cv::Mat1b turned;
  cv::flip(right_mask, turned, -1);
  const cv::Point2f far_corner(static_cast<float>(right_mask.cols - 1),
                               static_cast<float>(right_mask.rows - 1));
  const cv::Point2f shift = right.index_tip - (far_corner - right.thumb_tip);
  const cv::Matx23f move(1, 0, shift.x, 0, 1, shift.y);
  cv::warpAffine(turned, turned, move, turned.size(), cv::INTER_NEAREST);
  const auto frame = [&](const cv::Mat1b& mask, int i) {
    RawFrame f;
    f.depth = cv::Mat1w(mask.size(), table.MetresToRaw(2.0));
    f.depth.setTo(table.MetresToRaw(right.depth), mask);
    f.index = i;
    f.device_ts = static_cast<uint32_t>(i) * 2002155u;  // 30 Hz
    return f;
  };
  for (const int later : {1, 20}) {
    std::unique_ptr<Tracker> tracker = MakeTracker(calib, TrackerOptions());
    const TrackFrame first = tracker->Process(DepthFrame(frame(turned, 0), table));
    ASSERT_EQ(first.status, TrackStatus::kTracked);
    ASSERT_LT(cv::norm(*first.points.at("thumb_tip").pixel - right.index_tip), 12.0);
    const TrackFrame next = tracker->Process(DepthFrame(frame(right_mask, later), table));
    ASSERT_EQ(next.status, TrackStatus::kTracked) << later;
    const cv::Point2f thumb = *next.points.at("thumb_tip").pixel;
    if (later == 1)
      EXPECT_LT(cv::norm(thumb - right.index_tip), 12.0);
    else
      EXPECT_LT(cv::norm(thumb - right.thumb_tip), 12.0);
  }
}

// A hand tracked with its fingers spread, then closed into a fist, moving
// 6 mm a frame to the right: no valley between fingers, so no fingertips; its
// palm is still measured and reported (`palm`), and nothing else. The fist's
// front, the fingers curled over the palm, is measured in place of the palm's
// skin: the palm follows the truth across the image within 15 mm, and its
// path's length within 10 mm. The same fist never tracked before is no track's
// palm.
TEST(HandTracker, AHandWhoseFingersCloseIsFollowedByItsPalm) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const synth::KinectSensor sensor(calib, {});
  const auto pose = [](bool open, int i) {
    synth::HandPose p;
    p.wrist_m = {-0.05 + 0.006 * i, 0.08, 0.7};
    p.camera_from_hand = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);  // palm to the camera
    for (int f = synth::kIndex; f <= synth::kPinky; ++f)
      p.fingers[f].abduction = open ? 0.25 * (f == synth::kIndex    ? 1.0
                                              : f == synth::kMiddle ? 0.3
                                              : f == synth::kRing   ? -0.4
                                                                    : -1.0)
                                    : 0.0;
    p.fingers[synth::kThumb].abduction = open ? 0.4 : 0.0;
    if (!open) {
      for (int f = synth::kIndex; f <= synth::kPinky; ++f) p.fingers[f].flex = {1.5, 1.6, 1.1};
      p.fingers[synth::kThumb].flex = {0.5, 0.7, 0.5};
    }
    return p;
  };
  // Fingers 15 % wider than the default hand's, as on the random hands whose
  // fingers the detector cannot separate. (The default hand's fist is held
  // to 20 mm in one frame, over the 15 mm below.)
  synth::HandDimensions wide;
  for (double& r : wide.radius_m) r *= 1.15;
  const auto frame = [&](bool open, int i, synth::HandModel* truth) {
    synth::Scene scene;
    *truth = synth::BuildHand(pose(open, i), wide);
    scene.shapes = truth->shapes;
    RawFrame f;
    f.depth = sensor.RenderDepth(scene, static_cast<uint64_t>(i) + 1).raw;
    f.index = i;
    f.device_ts = static_cast<uint32_t>(i) * 2002155u;
    return f;
  };
  std::unique_ptr<Tracker> tracker = MakeTracker(calib, TrackerOptions());
  const DepthTable table = MakeDepthTable(calib);
  synth::HandModel truth;
  int tracked = 0;
  for (int i = 0; i < 10; ++i)
    tracked +=
        tracker->Process(DepthFrame(frame(true, i, &truth), table)).status == TrackStatus::kTracked;
  EXPECT_GE(tracked, 9);
  std::vector<std::pair<cv::Vec3d, cv::Vec3d>> palm;  // reported, true
  for (int i = 10; i < 30; ++i) {
    const TrackFrame t = tracker->Process(DepthFrame(frame(false, i, &truth), table));
    EXPECT_NE(t.status, TrackStatus::kTracked) << "frame " << i;
    if (t.status != TrackStatus::kPalm) continue;
    const TrackedPoint& p = t.points.at("palm_center");
    ASSERT_TRUE(p.filtered && p.raw_m);
    palm.emplace_back(p.filtered->position_m, truth.points.at("palm_center"));
    for (const auto& [name, q] : t.points)
      EXPECT_TRUE(name == "palm_center" || !q.filtered) << name << ", frame " << i;
  }
  // The fingertips' filters coast a few frames first.
  ASSERT_GE(palm.size(), 14u);
  for (size_t k = 3; k < palm.size(); ++k) {
    const cv::Vec3d d = palm[k].first - palm[k].second;
    EXPECT_LT(std::hypot(d[0], d[1]), 0.015) << k;
  }
  const cv::Vec3d moved = palm.back().first - palm[3].first,
                  truly = palm.back().second - palm[3].second;
  EXPECT_NEAR(cv::norm(moved), cv::norm(truly), 0.010);
  std::unique_ptr<Tracker> fresh = MakeTracker(calib, TrackerOptions());
  for (int i = 10; i < 20; ++i)
    EXPECT_NE(fresh->Process(DepthFrame(frame(false, i, &truth), table)).status,
              TrackStatus::kPalm);
}

}  // namespace
}  // namespace depthgrasp
