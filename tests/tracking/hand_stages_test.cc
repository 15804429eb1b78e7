// The hand detector's stages (tracking/hand/) one at a time, on their own
// inputs: each is a function of what it is given, with its own options.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tracking/detector_test_util.h"
#include "tracking/hand/identity.h"
#include "tracking/hand/palm.h"
#include "tracking/hand/segment.h"
#include "tracking/hand/support_plane.h"
#include "tracking/hand_detector.h"

namespace depthgrasp::hand {
namespace {

constexpr double kWindowM = 0.012;

TEST(HandStages, EachStageChecksItsOwnOptions) {
  std::string why;
  SegmentOptions segment;
  segment.far_m = 0.3;
  EXPECT_FALSE(segment.Check(&why));
  EXPECT_EQ(why, "tracking.segment.far_m = 0.3: must be > near_m");
  SupportPlaneOptions plane;
  plane.fit_tol_m = 0;
  EXPECT_FALSE(plane.Check(&why));
  EXPECT_EQ(why, "tracking.support_plane.fit_tol_m = 0: must be > 0");
  PalmOptions palm;
  palm.max_radius_m = 0.01;
  EXPECT_FALSE(palm.Check(&why));
  EXPECT_EQ(why, "tracking.palm.max_radius_m = 0.01: must be > min_radius_m");
  FingertipOptions tips;
  tips.min_notch_depth_m = 0.03;
  EXPECT_FALSE(tips.Check(&why));
  EXPECT_EQ(why,
            "tracking.fingertips.min_notch_depth_m = 0.03: must be > 0 and <= "
            "min_defect_depth_m");
  IdentityOptions identity;
  identity.clear_score = -1;
  EXPECT_FALSE(identity.Check(&why));
  EXPECT_EQ(why, "tracking.identity.clear_score = -1: must be > 0");
  // The detector's check is its stages' and its own, the first broken rule named.
  HandDetectorOptions d;
  EXPECT_TRUE(d.Check(&why));
  d.palm = palm;
  EXPECT_FALSE(d.Check(&why));
  EXPECT_EQ(why, "tracking.palm.max_radius_m = 0.01: must be > min_radius_m");
  d = HandDetectorOptions();
  d.max_blobs = 0;
  EXPECT_FALSE(d.Check(&why));
  EXPECT_EQ(why, "tracking.max_blobs = 0: must be >= 1");
  // Each stage's options under its own name in the detector's JSON.
  d = HandDetectorOptions();
  d.segment.band_m = 0.2;
  d.fingertips.curl_reach_m = 0.04;
  d.identity.margin_m = 0.03;
  const nlohmann::json j = d.ToJson();
  EXPECT_EQ(j.at("segment").at("band_m"), 0.2);
  EXPECT_EQ(j.at("fingertips").at("curl").at("reach_m"), 0.04);
  EXPECT_EQ(j.at("identity").at("margin_m"), 0.03);
  EXPECT_EQ(j.at("support_plane").at("tol_m"), d.support_plane.tol_m);
  EXPECT_EQ(j.at("palm").at("half_thickness_m"), d.palm.half_thickness_m);
}

// A wall at 2 m with a 60 px box at 0.9 m and a 50 px one at 0.6 m.
cv::Mat1f TwoBoxes() {
  cv::Mat1f z(480, 640, 2.0f);
  z(cv::Rect(400, 200, 60, 60)).setTo(0.9f);
  z(cv::Rect(150, 150, 50, 50)).setTo(0.6f);
  return z;
}

TEST(HandStages, SegmentFindsTheNearestBlobThenTheNextOnceItIsSetAside) {
  const Sensor s(DetectorTestCamera(), kWindowM);
  const SegmentOptions o;
  const cv::Mat1f z = TwoBoxes();
  const DepthInput in{z, nullptr, nullptr};
  Work w;
  HandFeatures f;
  const auto near = FindNearestBlob(o, s, in, o.band_m, w, &f);
  ASSERT_TRUE(near);
  // The band's front within its 2 mm histogram bin of the box.
  EXPECT_NEAR(f.band_near_m, 0.6, 0.002);
  EXPECT_NEAR(near->back_m, f.band_near_m + o.band_m, 1e-9);
  EXPECT_EQ(near->near_m, o.near_m);
  EXPECT_TRUE(near->roi.contains({150, 150}) && near->roi.contains({199, 199}));
  EXPECT_FALSE(near->roi.contains({400, 200}));
  ASSERT_TRUE(ExtractHandMask(o, s, in, *near, w));
  // The mask is the box, its opening rounding off its corners' pixels.
  const int in_box = cv::countNonZero(w.mask(cv::Rect(150, 150, 50, 50)));
  EXPECT_EQ(cv::countNonZero(w.mask), in_box);
  EXPECT_NEAR(in_box, 50 * 50, 12);
  ExcludeBlob(*near, w);
  const auto next = FindNearestBlob(o, s, in, o.band_m, w, &f);
  ASSERT_TRUE(next);
  EXPECT_NEAR(f.band_near_m, 0.9, 0.002);
  EXPECT_TRUE(next->roi.contains({430, 230}));
  ASSERT_TRUE(ExtractHandMask(o, s, in, *next, w));
  EXPECT_NEAR(cv::countNonZero(w.mask(cv::Rect(400, 200, 60, 60))), 60 * 60, 12);
  // The first box's mask is cleared.
  EXPECT_EQ(cv::countNonZero(w.mask(cv::Rect(150, 150, 50, 50))), 0);
  // Nothing is left once both are set aside (the wall is beyond far_m).
  ExcludeBlob(*next, w);
  EXPECT_FALSE(FindNearestBlob(o, s, in, o.band_m, w, &f));
}

TEST(HandStages, ASupportPlaneIsSetAsideAndWhatIsInFrontOfItKept) {
  const Sensor s(DetectorTestCamera(), kWindowM);
  // A table top across the whole image, 0.8 m deep at its centre and
  // tilting away from the camera towards the image's top: z = 0.8 + t y, so
  // at a pixel whose ray is (x', y', 1), z = 0.8 / (1 - t y').
  const double t = -0.5;
  const auto table_z = [&](cv::Point2f px) { return 0.8 / (1 - t * (px.y - 239.5) / 580); };
  cv::Mat1f z(480, 640);
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u)
      z(v, u) =
          static_cast<float>(table_z(cv::Point2f(static_cast<float>(u), static_cast<float>(v))));
  const SegmentOptions so;
  const DepthInput in{z, nullptr, nullptr};
  Work w;
  HandFeatures f;
  const auto blob = FindNearestBlob(so, s, in, so.band_m, w, &f);
  ASSERT_TRUE(blob);
  SupportPlaneOptions none;
  none.min_area_m2 = 1e3;  // no plane is that large
  EXPECT_FALSE(ExcludeSupportPlane(none, s, *blob, w));
  EXPECT_TRUE(w.planes.planes.empty());
  const SupportPlaneOptions o;
  ASSERT_TRUE(ExcludeSupportPlane(o, s, *blob, w));
  ASSERT_EQ(w.planes.planes.size(), 1u);
  // Points on it, behind it, and within tol_m in front are set aside; a hand
  // 5 cm above it is not.
  for (const cv::Point2f px :
       {cv::Point2f(320, 240), cv::Point2f(100, 50), cv::Point2f(600, 400)}) {
    const cv::Vec3d on = s.BackProject(px, table_z(px));
    const cv::Vec3d ray = on / cv::norm(on);
    EXPECT_TRUE(w.planes.Holds(cv::Vec3f(on))) << px;
    EXPECT_TRUE(w.planes.Holds(cv::Vec3f(on + 0.1 * ray))) << px;
    EXPECT_TRUE(w.planes.Holds(cv::Vec3f(on - 0.005 * ray))) << px;
    EXPECT_FALSE(w.planes.Holds(cv::Vec3f(on - 0.05 * ray))) << px;
  }
  // The next search sees nothing of the table, though the plane was fitted
  // to the band's part of it only.
  EXPECT_FALSE(FindNearestBlob(so, s, in, so.band_m, w, &f));
}

// A disc `r_px` pixels in radius at depth `depth`, its features and mask.
struct Disc {
  cv::Mat1f z;
  cv::Mat1b mask;
  HandFeatures f;
  std::vector<cv::Point> outline;
};

Disc MakeDisc(int r_px, float depth) {
  Disc d;
  d.mask = cv::Mat1b(480, 640, uchar(0));
  cv::circle(d.mask, {320, 240}, r_px, 255, -1);
  d.z = cv::Mat1f(480, 640, std::numeric_limits<float>::quiet_NaN());
  d.z.setTo(depth, d.mask);
  const cv::Rect roi(0, 0, 640, 480);
  EXPECT_TRUE(ContourFeatures(d.mask, roi, &d.f, &d.outline));
  FindPalm(d.mask, d.mask, roi, &d.f);
  return d;
}

TEST(HandStages, ThePalmIsMeasuredAtItsDepthAndJudgedByItsSize) {
  const Sensor s(DetectorTestCamera(), kWindowM);
  const PalmOptions o;
  // 40 px at 0.7 m: a 4.8 cm palm radius.
  const Disc palm = MakeDisc(40, 0.7f);
  EXPECT_NEAR(palm.f.palm_radius_px, 40, 1.5);
  EXPECT_NEAR(cv::norm(palm.f.palm_pixel - cv::Point2f(320, 240)), 0, 1.5);
  bool shaped = true, narrow = false;
  const auto p = MeasurePalm(o, s, palm.z, palm.mask, palm.f, &shaped, &narrow);
  ASSERT_TRUE(p);
  EXPECT_TRUE(shaped);
  EXPECT_NEAR(p->px_per_m, 580 / 0.7, 1e-3);
  EXPECT_EQ(p->window, s.DepthWindow(580 / 0.7));
  EXPECT_EQ(p->window, 4);  // 6 mm at 0.7 m
  EXPECT_NEAR(p->skin_m[2], 0.7, 1e-6);
  // The palm centre reported: half a palm's thickness behind its skin.
  Work w;
  palm.mask.copyTo(w.band_roi);
  const PointObservation c =
      PalmCentre(o, s, palm.z, palm.mask, cv::Rect(0, 0, 640, 480), palm.f, *p, w);
  EXPECT_NEAR(c.position_m[2], 0.7 + o.half_thickness_m, 1e-3);
  // A 12 cm radius is a table's, 1.4 cm a finger's: neither is a palm.
  const Disc wide = MakeDisc(100, 0.7f);
  EXPECT_FALSE(MeasurePalm(o, s, wide.z, wide.mask, wide.f, &shaped, &narrow));
  EXPECT_FALSE(shaped);
  EXPECT_FALSE(narrow);
  shaped = true;
  const Disc thin = MakeDisc(12, 0.7f);
  EXPECT_FALSE(MeasurePalm(o, s, thin.z, thin.mask, thin.f, &shaped, &narrow));
  EXPECT_FALSE(shaped);
  EXPECT_TRUE(narrow);
}

TEST(HandStages, SampleDepthUsesTheMedianInsideTheMask) {
  cv::Mat1f z(10, 10, 1.0f);
  cv::Mat1b mask(10, 10, uchar(255));
  z(5, 5) = 9.0f;  // an outlier
  mask(4, 4) = 0;
  z(4, 4) = 0.1f;  // outside the mask: ignored
  EXPECT_FLOAT_EQ(static_cast<float>(SampleDepth(z, mask, {5, 5}, 2)), 1.0f);
}

// A fingertip's window straddling the tip (0.70 m, 10 of 25 pixels) and the palm
// behind it (0.75 m): the median lands on the palm, the 20 % quantile on the tip.
TEST(HandStages, SampleDepthLowQuantileFindsTheFrontSurface) {
  cv::Mat1f z(10, 10, 0.75f);
  cv::Mat1b mask(10, 10, uchar(255));
  for (int v = 3; v <= 4; ++v)
    for (int u = 3; u <= 7; ++u) z(v, u) = 0.70f;
  EXPECT_FLOAT_EQ(static_cast<float>(SampleDepth(z, mask, {5, 5}, 2)), 0.75f);
  EXPECT_FLOAT_EQ(static_cast<float>(SampleDepth(z, mask, {5, 5}, 2, 0.2)), 0.70f);
}

// A palm (0.75 m, tilted 1 mm per pixel along u) with a curled finger, 20 px
// wide and 4 cm nearer, crossing its centre, as in a pinch: the small window at
// the centre sees only the finger; the palm's disc gives the palm's own depth
// at its centre.
TEST(HandStages, PalmDepthIsThePalmsNotTheFingerCrossingIt) {
  cv::Mat1f z(200, 200, NAN);
  cv::Mat1b mask(200, 200, uchar(0));
  const cv::Point c(100, 100);
  for (int v = 0; v < 200; ++v)
    for (int u = 0; u < 200; ++u) {
      if (std::hypot(u - c.x, v - c.y) > 45) continue;
      mask(v, u) = 255;
      z(v, u) = std::abs(v - c.y) <= 10 ? 0.71f : 0.75f + 0.001f * static_cast<float>(u - c.x);
    }
  HandFeatures f;
  f.palm_pixel = c;
  f.palm_radius_px = 40;
  EXPECT_NEAR(SampleDepth(z, mask, c, 3), 0.71, 1e-6);
  EXPECT_NEAR(PalmDepth(z, mask, f), 0.75, 0.003);
}

TEST(HandStages, HandSideIsTheTurnFromIndexToThumb) {
  // Image y points down: a thumb to the right of an index pointing up is
  // clockwise of it on the screen (a right hand, palm to the camera).
  const cv::Point2f palm(100, 100), index(100, 40), right(160, 100), left(40, 100);
  EXPECT_EQ(HandSide(right, index, palm), 1);
  EXPECT_EQ(HandSide(left, index, palm), -1);
  // Mirrored left to right, the same hand turns the other way.
  const auto mirror = [](cv::Point2f p) { return cv::Point2f(200 - p.x, p.y); };
  EXPECT_EQ(HandSide(mirror(right), mirror(index), mirror(palm)), -1);
  EXPECT_EQ(HandSide(cv::Point2f(100, 10), index, palm), 0);
}

}  // namespace
}  // namespace depthgrasp::hand
