#include "tracking/hand_detector.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "test_util.h"
#include "tracking/detector_test_util.h"

namespace depthgrasp {
namespace {

TEST(HandDetector, FindsThumbIndexAndPalmOfAFlatHand) {
  const FlatHand h = MakeFlatHand();
  HandDetectorOptions o;
  const HandDetector det(DetectorTestCamera(), o);
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.hand_found);
  ASSERT_TRUE(obs.points.count("thumb_tip"));
  ASSERT_TRUE(obs.points.count("index_tip"));
  // Tip pixels: the end sphere's centre, one finger radius inside the silhouette.
  const double r_px = o.fingertips.finger_radius_m * 580 / h.depth;
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - h.index_tip), r_px + 4);
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip), r_px + 4);
  EXPECT_LT(cv::norm(obs.features.palm_pixel - h.palm), 4);
  // Depths: the skin is at 0.7 m; tips are reported one radius behind it, the palm centre half a
  // palm behind.
  EXPECT_NEAR(obs.points.at("index_tip").position_m[2], h.depth + o.fingertips.finger_radius_m,
              0.001);
  EXPECT_NEAR(obs.points.at("palm_center").position_m[2], h.depth + o.palm.half_thickness_m, 0.001);
  // Other fingers found in order away from the index.
  ASSERT_TRUE(obs.points.count("middle_tip"));
  EXPECT_NEAR(obs.points.at("middle_tip").pixel.x, 312, 6);
  // Wrist points on both sides of the hand, the radial one on the thumb's side.
  ASSERT_TRUE(obs.points.count("wrist_radial") && obs.points.count("wrist_ulnar"));
  EXPECT_GT(obs.points.at("wrist_radial").pixel.x, obs.points.at("wrist_ulnar").pixel.x);
  // Band and boxes.
  EXPECT_NEAR(obs.features.band_near_m, h.depth, 0.002);  // the 2 mm depth histogram
  EXPECT_GT(obs.features.circle_radius, 100);
  EXPECT_NEAR(obs.features.box_min_m[2], h.depth, 1e-6);
}

// A small hand's fingertips, 9 px (1.1 cm) across at 0.7 m, as a sensor
// without edge widening shows them: the caps are finger-wide (a Kinect's would
// read a pixel wider on either side). Fingers 5 px across (6 mm) are none.
TEST(HandDetector, ASmallHandsFingersAreFingerWideThroughASensorThatDoesNotWiden) {
  const HandDetector det(DetectorTestCamera(), {});
  const FlatHand small = MakeFlatHand(0, 4, 4);
  const HandObservation obs = det.Detect(small.z);
  ASSERT_TRUE(obs.points.count("thumb_tip")) << obs.rejected;
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - small.index_tip), 6.0);
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - small.thumb_tip), 6.0);
  const HandObservation thin = det.Detect(MakeFlatHand(0, 2, 2).z);
  EXPECT_FALSE(thin.points.count("thumb_tip"));
  EXPECT_EQ(thin.rejected, "no finger-wide thumb and index");
}

TEST(HandDetector, IgnoresSpeckleAndReportsNoHand) {
  HandDetectorOptions o;
  const HandDetector det(DetectorTestCamera(), o);
  cv::Mat1f z(480, 640, 2.0f);  // only a wall beyond the far limit
  z.setTo(NAN, z > 1.9f);
  EXPECT_FALSE(det.Detect(z).hand_found);
  EXPECT_EQ(det.Detect(z).rejected, "nothing in the depth range");
  // A few noisy near pixels in front of a hand are not the hand.
  FlatHand h = MakeFlatHand();
  for (int i = 0; i < 12; ++i) h.z(40 + 3 * i, 60) = 0.5f;
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.hand_found);
  EXPECT_NEAR(obs.features.band_near_m, h.depth, 0.002);  // the 2 mm depth histogram
  EXPECT_TRUE(obs.points.count("thumb_tip"));
  EXPECT_EQ(obs.rejected, "");
}

TEST(HandDetector, ATableEdgeIsNotAHand) {
  // The nearest thing is a 60 cm wide slab: far wider than any palm.
  cv::Mat1f z(480, 640, 2.0f);
  z(cv::Rect(100, 300, 450, 180)).setTo(0.8f);
  const HandDetector det(DetectorTestCamera(), {});
  const HandObservation obs = det.Detect(z);
  EXPECT_FALSE(obs.hand_found);
  EXPECT_TRUE(obs.points.empty());
  EXPECT_EQ(obs.rejected, "larger than a hand and forearm");
}

// A bar nearer than the hand (an occluder, a pen held in front) is set aside:
// the hand behind it is found, thumb and index where they are.
TEST(HandDetector, FindsTheHandBehindAnOccluder) {
  FlatHand h = MakeFlatHand();
  h.z(cv::Rect(140, 150, 30, 120)).setTo(0.50f);  // 1.5 x 6 cm at 0.5 m, beside the hand
  const HandDetector det(DetectorTestCamera(), {});
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.hand_found) << obs.rejected;
  ASSERT_TRUE(obs.points.count("index_tip"));
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - h.index_tip), 10.0);
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip), 10.0);
  EXPECT_NEAR(obs.features.band_near_m, h.depth, 0.002);
}

// The flat hand held up over a table whose front comes nearer than the hand
// (the camera looks down at it): in the depth band the table's front joins
// the hand, the forearm ends where it meets the table's top. The table's
// plane is set aside, the hand is found, and the forearm's end on the table is
// no fingertip.
TEST(HandDetector, FindsTheHandHeldOverATable) {
  FlatHand h = MakeFlatHand();
  const PinholeCamera cam = DetectorTestCamera();
  const double table_y = 0.25;  // the table's top, below the camera (y down)
  for (int v = 0; v < h.z.rows; ++v) {
    const double ray_y = (v - cam.cy) / cam.fy;
    if (ray_y <= 0) continue;
    const float table_z = static_cast<float>(table_y / ray_y);
    if (table_z > 1.6f) continue;
    for (int u = 0; u < h.z.cols; ++u) h.z(v, u) = std::min(h.z(v, u), table_z);
  }
  ASSERT_LT(h.z(479, 320), 0.62f);  // the table's front nearer than the hand
  HandDetectorOptions o;
  const HandObservation obs = HandDetector(cam, o).Detect(h.z);
  ASSERT_TRUE(obs.points.count("thumb_tip") && obs.points.count("index_tip")) << obs.rejected;
  const double r_px = o.fingertips.finger_radius_m * 580 / h.depth;
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - h.index_tip), r_px + 4);
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip), r_px + 4);
  EXPECT_LT(cv::norm(obs.features.palm_pixel - h.palm), 6);
  EXPECT_NEAR(obs.points.at("index_tip").position_m[2], h.depth + o.fingertips.finger_radius_m,
              0.002);
  // Without setting the table aside no hand is found; without the check that
  // a fingertip's end steps back in depth, the forearm's end is taken for one.
  HandDetectorOptions no_plane = o;
  no_plane.support_plane.min_area_m2 = 1e3;  // no plane is that large
  EXPECT_FALSE(HandDetector(cam, no_plane).Detect(h.z).points.count("thumb_tip"));
  HandDetectorOptions no_step = o;
  no_step.fingertips.max_cut_step_m = 1e-6;
  const HandObservation cut = HandDetector(cam, no_step).Detect(h.z);
  ASSERT_TRUE(cut.points.count("index_tip"));
  EXPECT_GT(cv::norm(cut.points.at("index_tip").pixel - h.index_tip), 100);
}

// A table's corner, the nearest thing, with its two edges meeting at a right
// angle and a wedge between them: its points are no fingers, and with its
// plane set aside nothing else is a hand.
TEST(HandDetector, ATableCornerIsNotAHand) {
  cv::Mat1f z(480, 640, 2.0f);
  std::vector<cv::Point> corner = {{0, 250}, {170, 330}, {90, 479}, {0, 479}};
  cv::Mat1b mask(480, 640, uchar(0));
  cv::fillConvexPoly(mask, corner, 255);
  z.setTo(0.65f, mask);
  const HandDetector det(DetectorTestCamera(), {});
  const HandObservation obs = det.Detect(z);
  EXPECT_FALSE(obs.points.count("thumb_tip")) << obs.rejected;
  EXPECT_FALSE(obs.rejected.empty());
}

// A slab receding from the camera (2 mm per pixel along u, from 0.60 m) is
// palm-sized where the 15 cm band keeps it, and the band cuts it along a
// third of its outline: a surface, not a hand, whose forearm leaving the band
// is a fifth of its outline at most (a fist's 30 cm beside a 7 cm forearm).
TEST(HandDetector, ASlabTheBandCutsAlongAThirdOfItsOutlineIsASurface) {
  cv::Mat1f z(480, 640, 2.0f);
  for (int v = 200; v < 350; ++v)
    for (int u = 100; u < 400; ++u) z(v, u) = 0.60f + 0.002f * static_cast<float>(u - 100);
  const HandObservation obs = HandDetector(DetectorTestCamera(), {}).Detect(z);
  EXPECT_FALSE(obs.hand_found);
  EXPECT_EQ(obs.rejected, "a surface cut by the depth band");
}

// With a learned background only the foreground can be a hand, and the depth
// around it tells a hand's edge from where the foreground ends. The flat hand
// in front of a wall is the same hand with its silhouette as the foreground.
// A body at the hand's depth of which only a hand-shaped part is new (a
// person who moved partly) is no hand: the foreground ends where the surface
// goes on. With the body's other pixels cleared, as an image of the
// foreground alone shows it, that part is taken for a hand.
TEST(HandDetector, WhereTheForegroundEndsOnASurfaceItIsNoHand) {
  const FlatHand h = MakeFlatHand();
  const cv::Mat1b hand = h.z < 1.0f;
  const HandDetector det(DetectorTestCamera(), {});
  const HandObservation alone = det.Detect(h.z);
  const HandObservation fg = det.Detect(h.z, hand);
  ASSERT_TRUE(fg.points.count("thumb_tip") && fg.points.count("index_tip")) << fg.rejected;
  for (const char* p : {"thumb_tip", "index_tip", "palm_center"})
    EXPECT_LT(cv::norm(fg.points.at(p).position_m - alone.points.at(p).position_m), 1e-9) << p;
  cv::Mat1f body(480, 640, 2.0f);
  body(cv::Rect(180, 120, 300, 360)).setTo(static_cast<float>(h.depth));
  const HandObservation cut = det.Detect(body, hand);
  EXPECT_FALSE(cut.points.count("thumb_tip"));
  EXPECT_EQ(cut.rejected, "a surface the background cuts");
  cv::Mat1f cleared = body.clone();
  cleared.setTo(NAN, hand == 0);
  EXPECT_TRUE(det.Detect(cleared).points.count("thumb_tip"));
}

// A palm the image's border cuts cannot be measured (a head or a shoulder at
// the image's edge has finger-like bumps too): no hand, the reason given. The
// same hand, upside down (fingers pointing down), found with its palm inside
// the image, and not with its palm's centre 15 px from the top.
TEST(HandDetector, APalmCutByTheImageBorderIsNotAHand) {
  const FlatHand h = MakeFlatHand();
  cv::Mat1f flipped;
  cv::flip(h.z, flipped, 0);  // the palm at v = 479 - 300 = 179, the forearm leaving at the top
  const HandDetector det(DetectorTestCamera(), {});
  const auto shifted = [&](double dv) {
    cv::Mat1f out;
    const cv::Matx23d m(1, 0, 0, 0, 1, dv);
    cv::warpAffine(flipped, out, m, flipped.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 2.0);
    return out;
  };
  const HandObservation inside = det.Detect(shifted(0));
  ASSERT_TRUE(inside.points.count("index_tip")) << inside.rejected;
  EXPECT_NEAR(inside.features.palm_pixel.y, 179, 4);
  const HandObservation cut = det.Detect(shifted(15 - 179));
  EXPECT_FALSE(cut.points.count("index_tip"));
  EXPECT_EQ(cut.rejected, "palm cut by the image border");
}

TEST(HandDetector, HintKeepsIdentities) {
  const FlatHand h = MakeFlatHand();
  const HandDetector det(DetectorTestCamera(), {});
  // A hint that says the thumb was at the index tip and vice versa is followed.
  const HandObservation obs = det.Detect(h.z, IdentityHint{h.index_tip, h.thumb_tip});
  ASSERT_TRUE(obs.points.count("thumb_tip"));
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.index_tip), 15);
}

// A wrong identity kept from the last frame is overruled once the hand's
// shape has said the other way round for three frames in a row.
TEST(HandDetector, TheShapeOverrulesAWrongHintInTime) {
  const FlatHand h = MakeFlatHand();
  const HandDetector det(DetectorTestCamera(), {});
  std::optional<IdentityHint> hint = IdentityHint{h.index_tip, h.thumb_tip};
  std::vector<double> thumb_off;
  for (int frame = 0; frame < 4; ++frame) {
    const HandObservation obs = det.Detect(h.z, hint);
    ASSERT_TRUE(obs.points.count("thumb_tip")) << frame;
    thumb_off.push_back(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip));
    hint = obs.identity;
  }
  EXPECT_GT(thumb_off[0], 50);  // the hint is followed at first
  EXPECT_GT(thumb_off[1], 50);
  EXPECT_LT(thumb_off[2], 15);  // the third contradiction turns it round
  EXPECT_LT(thumb_off[3], 15);  // and the right identities are kept
}

// Last frame's index end is where the thumb is named now, its thumb end 60 px
// away: one end slipped along its finger for a frame, beyond the pair's reach.
// The end that stayed keeps its identity where the shape does not clearly
// say otherwise (here never: the margin it needs is beyond any reading's), and gives way at
// once where it does, however long the identity was borne out.
TEST(HandDetector, OneEndThatStayedKeepsTheIdentities) {
  const FlatHand h = MakeFlatHand();
  IdentityHint slipped{h.index_tip, h.thumb_tip + cv::Point2f(0, -60)};
  ASSERT_TRUE(slipped.borne_out);
  HandDetectorOptions unclear;
  unclear.identity.clear_score = 100;
  const HandObservation kept = HandDetector(DetectorTestCamera(), unclear).Detect(h.z, slipped);
  ASSERT_TRUE(kept.points.count("thumb_tip")) << kept.rejected;
  EXPECT_LT(cv::norm(kept.points.at("thumb_tip").pixel - h.index_tip), 15);
  EXPECT_LT(cv::norm(kept.points.at("index_tip").pixel - h.thumb_tip), 15);
  const HandObservation clear = HandDetector(DetectorTestCamera(), {}).Detect(h.z, slipped);
  ASSERT_TRUE(clear.points.count("thumb_tip")) << clear.rejected;
  EXPECT_LT(cv::norm(clear.points.at("thumb_tip").pixel - h.thumb_tip), 15);
  // Both ends moved: no identity is kept, and the shape names them.
  const IdentityHint moved{h.index_tip + cv::Point2f(0, 40), h.thumb_tip + cv::Point2f(0, -60)};
  const HandObservation fresh = HandDetector(DetectorTestCamera(), unclear).Detect(h.z, moved);
  ASSERT_TRUE(fresh.points.count("thumb_tip")) << fresh.rejected;
  EXPECT_LT(cv::norm(fresh.points.at("thumb_tip").pixel - h.thumb_tip), 15);
}

// A palm longer than wide: its largest inscribed circle can slide along it
// (30 px here), and the single largest distance lies anywhere on that ridge
// (4.1 px from the palm's centre here, 0.9 px for the ridge's middle).
TEST(HandDetector, ThePalmCentreIsTheMiddleOfItsLongPalm) {
  const FlatHand h = MakeFlatHand(30);
  const HandDetector det(DetectorTestCamera(), {});
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.points.count("palm_center")) << obs.rejected;
  EXPECT_LT(cv::norm(obs.points.at("palm_center").pixel - h.palm), 2.0);
  EXPECT_NEAR(obs.points.at("palm_center").position_m[2],
              h.depth + HandDetectorOptions{}.palm.half_thickness_m, 0.001);
}

// Identities first taken where the shape was unclear, and never clearly said
// since, give way to the first frame that clearly says otherwise; those the
// shape has borne out are kept through it (above).
TEST(HandDetector, AnIdentityNeverBorneOutGivesWayAtOnce) {
  const FlatHand h = MakeFlatHand();
  const HandDetector det(DetectorTestCamera(), {});
  IdentityHint unclear{h.index_tip, h.thumb_tip};
  unclear.borne_out = false;
  const HandObservation obs = det.Detect(h.z, unclear);
  ASSERT_TRUE(obs.points.count("thumb_tip")) << obs.rejected;
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip), 15);
  ASSERT_TRUE(obs.identity);
  EXPECT_TRUE(obs.identity->borne_out);  // this frame said it clearly
  EXPECT_EQ(obs.identity->contradicted, 0);
  const HandObservation kept = det.Detect(h.z, IdentityHint{h.index_tip, h.thumb_tip});
  ASSERT_TRUE(kept.points.count("thumb_tip"));
  EXPECT_GT(cv::norm(kept.points.at("thumb_tip").pixel - h.thumb_tip), 50);
}

// A fingertip in front of its finger joins it by a neck of 4 pixels (the
// sensor's shadow takes the rest of the seam): the opening would cut it off,
// and the tip would be read at the finger's cut end; it is read at the tip.
TEST(HandDetector, AFingertipJoinsItsFingerAcrossTheShadow) {
  FlatHand h = MakeFlatHand();
  // The index's end sphere 2 cm nearer, its seam with the finger without depth
  // but for a neck at its middle.
  cv::Mat1b tip(480, 640, uchar(0));
  const cv::Point centre(335, 187);
  cv::circle(tip, centre, 10, 255, -1);
  h.z.setTo(0.68f, tip);
  for (int u = 320; u <= 350; ++u)
    for (int v = 196; v <= 199; ++v)
      if (std::abs(u - centre.x) > 1) h.z(v, u) = 0.0f;  // no depth
  HandDetectorOptions o;
  const HandDetector det(DetectorTestCamera(), o);
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.points.count("index_tip"));
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - cv::Point2f(centre)), 5);
  EXPECT_NEAR(obs.points.at("index_tip").position_m[2], 0.68 + o.fingertips.finger_radius_m, 0.003);
}

// The index curled towards the camera, the hand at 0.72 m: its silhouette
// ends on the back of its bent middle joint (0.70 m), the joint 3.5 cm nearer
// the camera, and its tip folds back down over the finger's base, 4.5 cm in
// front of it, with a round end at (335, 226). The tip is found there, not at
// the silhouette's end.
TEST(HandDetector, FindsTheTipOfAFingerCurledTowardsTheCamera) {
  FlatHand h = MakeFlatHand();
  h.z.setTo(0.72f, h.z < 1.0f);
  const cv::Point tip(335, 226);
  for (int v = 180; v <= 250; ++v)
    for (int u = 327; u <= 343; ++u) {
      if (h.z(v, u) > 1.0f) continue;  // off the finger's rounded end
      if (v < 196)
        h.z(v, u) = 0.70f;  // the joint's back
      else if (v < 205)
        h.z(v, u) = static_cast<float>(0.70 - 0.035 * (v - 196) / 9.0);  // over the joint
      else if (v <= tip.y || std::hypot(u - tip.x, v - tip.y) <= 8)
        h.z(v, u) = static_cast<float>(0.665 + 0.01 * (v - 205) / 30.0);  // the tip's segments
    }
  HandDetectorOptions o;
  const HandObservation obs = HandDetector(DetectorTestCamera(), o).Detect(h.z);
  ASSERT_TRUE(obs.points.count("index_tip")) << obs.rejected;
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - cv::Point2f(tip)), 3.0);
  EXPECT_NEAR(obs.points.at("index_tip").position_m[2], 0.673 + o.fingertips.finger_radius_m,
              0.003);
  EXPECT_LT(cv::norm(obs.points.at("thumb_tip").pixel - h.thumb_tip), 12.0);
  // Without the step at the tip's edge, the curled segment's front (3.5 cm
  // nearer than the silhouette's end) is taken for the tip seen end-on: nearer
  // the tip than the silhouette's end is, at the front's depth.
  HandDetectorOptions no_edge = o;
  no_edge.fingertips.curl_edge_step_m = 1.0;
  const HandObservation flat = HandDetector(DetectorTestCamera(), no_edge).Detect(h.z);
  ASSERT_TRUE(flat.points.count("index_tip"));
  const cv::Point2f front = flat.points.at("index_tip").pixel;
  EXPECT_LT(cv::norm(front - cv::Point2f(tip)), cv::norm(h.index_tip - cv::Point2f(tip)) - 10);
  EXPECT_NEAR(flat.points.at("index_tip").position_m[2], 0.665 + o.fingertips.finger_radius_m,
              0.003);
}

// The back of a hand, its fingers bent away from the camera: the index's end
// lies 2.5 cm behind its middle joint (a finger's width is 1.8 cm), and a strip
// of the wall 2 px wide, between index and middle finger held together, is
// filled into the mask. The strip is a step back through the hand, not to
// the hand behind a curled tip: the index is reported at its end.
TEST(HandDetector, AFingerBentAwayBesideAGapIsNoCurledFinger) {
  FlatHand h = MakeFlatHand();
  for (int v = 170; v <= 290; ++v)
    for (int u = 327; u <= 343; ++u)
      if (h.z(v, u) < 1.0f)
        h.z(v, u) = static_cast<float>(0.70 + 0.025 * std::clamp((230 - v) / 43.0, 0.0, 1.0));
  for (int v = 200; v <= 285; ++v) h.z(v, 325) = h.z(v, 326) = 2.0f;
  for (int v = 200; v <= 285; ++v)
    for (int u = 318; u <= 324; ++u) h.z(v, u) = 0.70f;  // the middle finger beside it
  HandDetectorOptions o;
  const HandObservation obs = HandDetector(DetectorTestCamera(), o).Detect(h.z);
  ASSERT_TRUE(obs.points.count("index_tip")) << obs.rejected;
  EXPECT_LT(cv::norm(obs.points.at("index_tip").pixel - h.index_tip), 10.0)
      << obs.points.at("index_tip").pixel;
}

// A finger curled in front of the palm, 5 cm nearer, shadows the strip of
// the palm on its left (the projector is 7.5 cm to the camera's right): a
// strip as wide as the disparity between the two, fx b (1/z_finger -
// 1/z_palm) = 5 px here, with no depth. It runs from the finger's base out of
// the palm's lower edge, and the mask's inscribed circle is cut short beside
// it. The palm centre reported is the palm disc's. The same strip beside a
// finger at the palm's depth is no shadow that finger casts: there the strip's
// side is the hand's edge, and the centre is the mask's.
TEST(HandDetector, AFingersShadowOnThePalmIsPalm) {
  FlatHand h = MakeFlatHand();
  const double finger_z = 0.65;
  const int shadow_px = static_cast<int>(std::lround(580 * 0.075 * (1 / finger_z - 1 / h.depth)));
  ASSERT_EQ(shadow_px, 5);
  const cv::Rect finger(296, 292, 16, 46), shadow(296 - shadow_px, 292, shadow_px, 46);
  h.z(finger).setTo(static_cast<float>(finger_z));
  h.z(shadow).setTo(std::numeric_limits<float>::quiet_NaN());
  const HandDetector det(DetectorTestCamera(), HandDetectorOptions{});
  const HandObservation obs = det.Detect(h.z);
  ASSERT_TRUE(obs.points.count("palm_center"));
  const cv::Point2f centre = obs.points.at("palm_center").pixel;
  EXPECT_LT(cv::norm(centre - h.palm), 4);  // 2 px here; 7 px on the mask alone
  EXPECT_NEAR(obs.points.at("palm_center").position_m[2],
              h.depth + HandDetectorOptions{}.palm.half_thickness_m, 0.002);
  // The strip beside a finger at the palm's depth is no shadow it casts.
  h.z(finger).setTo(static_cast<float>(h.depth));
  const HandObservation gap = det.Detect(h.z);
  ASSERT_TRUE(gap.points.count("palm_center"));
  EXPECT_GT(cv::norm(gap.points.at("palm_center").pixel - h.palm), 5);
}
}  // namespace
}  // namespace depthgrasp
