#include "synth/sequences.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/error.h"

namespace depthgrasp::synth {
namespace {

// Scene labels of the non-hand shapes.
constexpr int kWallPart = 100, kTablePart = 101, kBodyPart = 103, kOccluderPart = 104;

double Smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
// 0 before a, 1 after b, smooth in between.
double Ramp(double t, double a, double b) { return Smooth((t - a) / (b - a)); }

Shape Labeled(Shape s, int part, cv::Vec3b rgb, float albedo) {
  s.part = part;
  s.material.rgb = rgb;
  s.material.albedo = albedo;
  return s;
}

void AddRoom(Scene* scene, double back_wall_z, double floor_y) {
  scene->shapes.push_back(
      Labeled(Shape::Plane({0, 0, back_wall_z}, {0, 0, -1}), kWallPart, {200, 200, 190}, 0.7f));
  scene->shapes.push_back(
      Labeled(Shape::Plane({0, floor_y, 0}, {0, -1, 0}), kWallPart, {120, 110, 100}, 0.5f));
}

HandPose OpenHand(const cv::Vec3d& wrist, const cv::Matx33d& R, double curl, double spread) {
  HandPose p;
  p.wrist_m = wrist;
  p.camera_from_hand = R;
  for (int f = kIndex; f <= kPinky; ++f) {
    p.fingers[f].flex = {0.25 * curl, 0.5 * curl, 0.35 * curl};
    p.fingers[f].abduction = spread * (f == kIndex    ? 1.0
                                       : f == kMiddle ? 0.3
                                       : f == kRing   ? -0.4
                                                      : -1.0);
  }
  p.fingers[kThumb].flex = {0.15 * curl, 0.2 * curl, 0.2 * curl};
  p.fingers[kThumb].abduction = 0.1 + spread;
  return p;
}

// Palm towards the camera, fingers up: hand x = camera +x, y = camera -y, z = camera -z.
cv::Matx33d PalmFacing(double roll, double yaw, double pitch) {
  const cv::Matx33d base(1, 0, 0, 0, -1, 0, 0, 0, -1);
  return RotY(yaw) * RotX(pitch) * RotZ(roll) * base;
}

// --- planes -------------------------------------------------------------------

class PlanesSequence : public Sequence {
 public:
  std::string Name() const override { return "planes"; }
  std::string Description() const override {
    return "a wall, the floor, a box sliding across at 1.2 m and a ball";
  }
  int64_t NaturalFrames() const override { return 30; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    SequenceFrame f;
    AddRoom(&f.scene, 2.5, 0.6);
    const double phase = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    f.scene.shapes.push_back(
        Labeled(Shape::Box({-0.4 + 0.8 * phase, 0.3, 1.2}, cv::Matx33d::eye(), {0.15, 0.3, 0.15}),
                kOccluderPart, {60, 90, 160}, 0.6f));
    f.scene.shapes.push_back(
        Labeled(Shape::Sphere({0.35, -0.1, 0.9}, 0.12), kOccluderPart, {160, 60, 60}, 0.6f));
    return f;
  }
};

// --- pinch ----------------------------------------------------------------------

// The source paper's experiment: the user faces the sensor and pinches a
// virtual 10 cm cube (simulated, not seen by the sensor, as in the paper)
// between thumb and index, lifts it ~12 cm, carries it ~20 cm along +x, puts it
// down, releases and withdraws. The hand works at about 70 cm in front of the
// body. 7 s.
//
// Variants: `pinch-fast` is the same motion in half the time (3.5 s);
// `pinch-toward` bends the index towards the sensor twice while the cube is
// carried (its outline then ends on the knuckles, not the tip).
class PinchSequence : public Sequence {
 public:
  enum class Variant { kPlain, kFast, kIndexToward };
  PinchSequence(Variant variant, const HandDimensions& hand) : Sequence(hand), variant_(variant) {
    // Thumb flexion that closes the pads to a cube edge less two squeezes: users
    // press into the virtual cube so the 60 N/m springs hold it.
    auto gap = [&](double s) {
      const HandModel m = Hand(GraspPose(cv::Vec3d(0, 0, 0), cv::Matx33d::eye(), s, index_bend_));
      return cv::norm(m.points.at("thumb_tip") - m.points.at("index_tip")) -
             m.tip_radius_m[kThumb] - m.tip_radius_m[kIndex];
    };
    // Negative scales extend the thumb beyond its rest pose to open the hand
    // wider; the first flexion (in steps of 0.05) that closes the pads enough,
    // refined between it and the step before.
    // A large hand bends its index further to meet the thumb.
    const double target = kCubeEdgeM - 2 * kPinchSqueezeM;
    double lo = -2.0, hi = lo;
    for (index_bend_ = 1.0; index_bend_ <= 1.5; index_bend_ += 0.25) {
      lo = hi = -2.0;
      while (hi < 2.5 && gap(hi) >= target) lo = hi, hi += 0.05;
      if (gap(hi) < target) break;
    }
    if (!(gap(-2.0) > kCubeEdgeM && gap(hi) < target)) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "hand scale %g: that hand cannot open over the 10 cm cube and close its "
                    "thumb onto it (0.75 and larger can)",
                    hand.scale);
      throw UsageError(buf);
    }
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (gap(mid) > target ? lo : hi) = mid;
    }
    grasp_scale_ = 0.5 * (lo + hi);
    open_scale_ = -1.0;  // with the thumb swung out (below): pads well over a cube edge apart
    // Pinch axis along the camera's -x (index to thumb), fingers up and leaning
    // towards the sensor, palm to the camera: the C of thumb and index faces the sensor.
    const HandModel m0 =
        Hand(GraspPose(cv::Vec3d(0, 0, 0), cv::Matx33d::eye(), grasp_scale_, index_bend_));
    const cv::Vec3d axis = m0.points.at("index_tip") - m0.points.at("thumb_tip");
    R_ = AlignTwoVectors(axis, cv::Vec3d(0, 1, 0), cv::Vec3d(-1, 0, 0), cv::Vec3d(0, -1, 0));
    const HandModel m1 = Hand(GraspPose(cv::Vec3d(0, 0, 0), R_, grasp_scale_, index_bend_));
    const cv::Vec3d mid = 0.5 * (m1.points.at("index_tip") + m1.points.at("thumb_tip"));
    wrist_at_grasp_ = cube_rest_ - mid;
  }
  std::string Name() const override {
    return variant_ == Variant::kFast          ? "pinch-fast"
           : variant_ == Variant::kIndexToward ? "pinch-toward"
                                               : "pinch";
  }
  std::string Description() const override {
    const std::string base =
        "pinch a virtual 10 cm cube between thumb and index at ~70 cm, lift 12 cm, carry 20 cm "
        "along +x, put it down, release";
    if (variant_ == Variant::kFast) return base + ", twice as fast (3.5 s)";
    if (variant_ == Variant::kIndexToward)
      return base + ", the index bending towards the sensor twice while carrying";
    return base;
  }
  int64_t NaturalFrames() const override { return variant_ == Variant::kFast ? 105 : 210; }
  bool HasObject() const override { return true; }

  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 7.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 2.8, 1.1);
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.05, 0.25, 1.30}, cv::Matx33d::eye(), {0.22, 0.45, 0.12}), kBodyPart,
                {70, 80, 120}, 0.5f));
    // Hand translation: approach, lift, carry, lower, withdraw.
    // Down onto the cube from above and in front with the hand open and shifted so
    // the index passes outside the cube's face; in to the grasp while the thumb
    // closes; out the same way after the release, and back up.
    const cv::Vec3d start(0.0, -0.16, -0.06), lift(0, -0.12, 0), carry(0.20, 0, 0),
        away(0.0, -0.12, -0.08);
    const cv::Vec3d aside(-(kPinchSqueezeM + 0.013), 0, 0);
    const cv::Vec3d offset = start * (1.0 - Ramp(t, 0.0, 1.3)) +
                             aside * (1.0 - Ramp(t, 1.3, 1.8) + Ramp(t, 5.3, 5.8)) +
                             lift * (Ramp(t, 1.8, 2.8) - Ramp(t, 4.3, 5.3)) +
                             carry * Ramp(t, 2.8, 4.3) + away * Ramp(t, 5.9, 7.0);
    const double aperture = Ramp(t, 1.0, 1.8) - Ramp(t, 5.3, 5.9);  // 0 open, 1 grasp
    HandPose pose = GraspPose(wrist_at_grasp_ + offset, R_,
                              open_scale_ + (grasp_scale_ - open_scale_) * aperture, index_bend_);
    // Open, the thumb also swings out radially: the pads are then 13 cm apart along the pinch axis.
    pose.fingers[kThumb].abduction = 0.75 * (1.0 - aperture);
    if (variant_ == Variant::kIndexToward) {
      // Two bends of 0.6 s each while carrying: the distal joints curl the tip
      // towards the sensor (the palm faces it).
      const double bend =
          std::max(Ramp(t, 2.9, 3.2) - Ramp(t, 3.5, 3.8), Ramp(t, 4.0, 4.3) - Ramp(t, 4.6, 4.9));
      const double extra[3] = {0.35, 0.75, 0.55};
      for (int j = 0; j < 3; ++j) pose.fingers[kIndex].flex[j] += extra[j] * bend;
    }
    AddHand(&f, pose);
    // The cube moves with the hand while grasped and rests where it was put down.
    cv::Vec3d cube = cube_rest_;
    if (t >= 1.8)
      cube =
          cube_rest_ + lift * (Ramp(t, 1.8, 2.8) - Ramp(t, 4.3, 5.3)) + carry * Ramp(t, 2.8, 4.3);
    f.object_centre_m = cube;
    f.object_rotation = cv::Matx33d::eye();
    return f;
  }

 private:
  static HandPose GraspPose(const cv::Vec3d& wrist, const cv::Matx33d& R, double thumb_scale,
                            double index_bend) {
    HandPose p;
    p.wrist_m = wrist;
    p.camera_from_hand = R;
    p.fingers[kIndex].flex = {0.55 * index_bend, 0.65 * index_bend, 0.35 * index_bend};
    for (int f = kMiddle; f <= kPinky; ++f)
      p.fingers[f].flex = {1.2, 1.4, 0.8};  // curled out of the way
    p.fingers[kThumb].flex = {0.30 * thumb_scale, 0.25 * thumb_scale, 0.20 * thumb_scale};
    return p;
  }
  Variant variant_;
  double index_bend_ = 1.0;  // the index's flexion, times its default's
  // Where the virtual cube rests (its centre), camera frame.
  cv::Vec3d cube_rest_{-0.08, 0.10, 0.70};
  cv::Matx33d R_;
  cv::Vec3d wrist_at_grasp_;
  double grasp_scale_ = 1.0, open_scale_ = 0.0;
};

// --- open hand --------------------------------------------------------------------

class OpenHandSequence : public Sequence {
 public:
  explicit OpenHandSequence(const HandDimensions& hand) : Sequence(hand) {}
  std::string Name() const override { return "open-hand"; }
  std::string Description() const override {
    return "an open right hand, palm to the camera, moving freely at 0.55-1.2 m in front of a body";
  }
  int64_t NaturalFrames() const override { return 300; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 10.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.0, 1.1);
    const cv::Vec3d wrist(0.16 * std::sin(2 * M_PI * t / 7.0),
                          0.10 + 0.08 * std::sin(2 * M_PI * t / 5.0),
                          0.875 - 0.325 * std::cos(2 * M_PI * t / 10.0));
    const cv::Matx33d R =
        PalmFacing(0.35 * std::sin(2 * M_PI * t / 6.0), 0.3 * std::sin(2 * M_PI * t / 8.0),
                   0.2 * std::sin(2 * M_PI * t / 9.0));
    AddHand(&f, OpenHand(wrist, R, 0.35 * (1 - std::cos(2 * M_PI * t / 4.0)),
                         0.12 + 0.06 * std::sin(2 * M_PI * t / 3.0)));
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.0, 0.35, 1.75}, cv::Matx33d::eye(), {0.22, 0.40, 0.12}), kBodyPart,
                {70, 80, 120}, 0.5f));
    return f;
  }
};

// --- poses -------------------------------------------------------------------------

// Hand shapes beyond the open hand, 2 s each, blended over 0.5 s and moving
// slowly at 0.6-0.9 m in front of a body: pointing (the index alone, the
// thumb tucked), "L" (index up, thumb out, the others curled towards the
// camera), fingers spread but bent, and the hand hanging from the top of the
// image (fingers down and to the image left, the forearm entering from above).
class PosesSequence : public Sequence {
 public:
  explicit PosesSequence(const HandDimensions& hand) : Sequence(hand) {}
  std::string Name() const override { return "poses"; }
  std::string Description() const override {
    return "a right hand, palm to the camera, pointing, making an L, spread with bent fingers, "
           "then hanging from the top of the image, at 0.6-0.9 m in front of a body";
  }
  int64_t NaturalFrames() const override { return 240; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 8.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.0, 1.1);
    // Pose k holds over [2k, 2k + 2), blending into the next over its last 0.5 s.
    const int k = std::min(3, static_cast<int>(t / 2.0));
    const double blend = k < 3 ? Ramp(t - 2.0 * k, 1.5, 2.0) : 0.0;
    const HandPose a = PoseOf(k, t), b = PoseOf(std::min(3, k + 1), t);
    HandPose pose = a;
    for (int fi = 0; fi < 5; ++fi) {
      for (int j = 0; j < 3; ++j)
        pose.fingers[fi].flex[j] += blend * (b.fingers[fi].flex[j] - a.fingers[fi].flex[j]);
      pose.fingers[fi].abduction += blend * (b.fingers[fi].abduction - a.fingers[fi].abduction);
    }
    if (blend > 0) {
      pose.wrist_m += blend * (b.wrist_m - a.wrist_m);
      pose.camera_from_hand = b.camera_from_hand;  // turned at once: both views are hands
      if (blend < 0.5) pose.camera_from_hand = a.camera_from_hand;
    }
    AddHand(&f, pose);
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.0, 0.35, 1.70}, cv::Matx33d::eye(), {0.22, 0.40, 0.12}), kBodyPart,
                {70, 80, 120}, 0.5f));
    return f;
  }

 private:
  static HandPose PoseOf(int k, double t) {
    const double sway = std::sin(2 * M_PI * t / 3.0), bob = std::sin(2 * M_PI * t / 4.0);
    if (k == 3) {  // hanging from the top: fingers down and to the image left
      HandPose p = OpenHand({0.03 + 0.02 * sway, -0.10 + 0.02 * bob, 0.75},
                            PalmFacing(M_PI - 0.45 + 0.1 * sway, 0.1 * bob, 0.1), 0.45, 0.18);
      return p;
    }
    const cv::Vec3d wrist(0.04 * sway, 0.11 + 0.02 * bob, 0.75 + 0.12 * std::sin(2 * M_PI * t / 8));
    const cv::Matx33d R = PalmFacing(0.2 * sway, 0.15 * bob, 0.1);
    if (k == 2) return OpenHand(wrist, R, 0.9, 0.22);  // spread, bent
    HandPose p = OpenHand(wrist, R, 0.0, 0.1);
    for (int fi = kMiddle; fi <= kPinky; ++fi) p.fingers[fi].flex = {1.35, 1.5, 0.9};
    if (k == 0) {  // pointing: the thumb across the curled fingers
      p.fingers[kThumb].flex = {0.7, 0.5, 0.4};
      p.fingers[kThumb].abduction = -0.15;
    } else {  // L: the thumb held out
      p.fingers[kThumb].flex = {-0.1, 0.0, 0.05};
      p.fingers[kThumb].abduction = 0.75;
    }
    return p;
  }
};

// --- hard cases ---------------------------------------------------------------------

// Four 2.5 s segments: fingers pointing at the camera, a moving occluder, the
// palm close to the body, the hand just above a table.
class HardCasesSequence : public Sequence {
 public:
  explicit HardCasesSequence(const HandDimensions& hand) : Sequence(hand) {}
  std::string Name() const override { return "hard-cases"; }
  std::string Description() const override {
    return "fingers pointing at the camera; partial occlusion; hand near the body; hand near the "
           "table";
  }
  int64_t NaturalFrames() const override { return 300; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 10.0 * static_cast<double>(i) / (n - 1) : 0.0;
    const int segment = std::min(3, static_cast<int>(t / 2.5));
    const double u = (t - 2.5 * segment) / 2.5;  // 0..1 within the segment
    SequenceFrame f;
    AddRoom(&f.scene, 3.0, 1.1);
    switch (segment) {
      case 0: {  // fingers at the camera: hand y = -camera z, palm down
        const cv::Matx33d base(1, 0, 0, 0, 0, 1, 0, -1, 0);
        const cv::Matx33d R =
            RotY(0.35 * std::sin(2 * M_PI * u)) * RotX(0.25 * std::sin(4 * M_PI * u)) * base;
        AddHand(&f, OpenHand({0.02, 0.02, 0.88}, R, 0.3 + 0.3 * std::sin(2 * M_PI * u), 0.15));
        break;
      }
      case 1: {  // an occluder crosses in front of the hand
        AddHand(&f, OpenHand({0.0, 0.10, 0.90}, PalmFacing(0.1, 0.0, 0.0), 0.2, 0.15));
        f.scene.shapes.push_back(Labeled(
            Shape::Box({-0.30 + 0.60 * u, 0.02, 0.62}, cv::Matx33d::eye(), {0.035, 0.12, 0.02}),
            kOccluderPart, {200, 200, 60}, 0.6f));
        break;
      }
      case 2: {  // palm 8-12 cm in front of the body
        const double z = 0.80 + 0.05 * std::sin(2 * M_PI * u);
        AddHand(&f, OpenHand({0.05 * std::sin(2 * M_PI * u), 0.12, z}, PalmFacing(0.15, 0, 0), 0.25,
                             0.12));
        f.scene.shapes.push_back(Labeled(
            Shape::Box({0.0, 0.30, z + 0.10 + 0.12}, cv::Matx33d::eye(), {0.25, 0.45, 0.12}),
            kBodyPart, {70, 80, 120}, 0.5f));
        break;
      }
      default: {  // palm down 1.5-4 cm above a table top
        // Fingers forward (+z), palm down (+y): hand x = camera -x, y = +z, z = +y; pitched up so
        // the back of the hand is not seen edge-on.
        const cv::Matx33d R = RotY(0.3 * std::sin(2 * M_PI * u)) * RotX(0.55) *
                              cv::Matx33d(-1, 0, 0, 0, 0, 1, 0, 1, 0);
        const double table_top = 0.22;
        const double lift = 0.015 + 0.012 * (1 + std::sin(2 * M_PI * u));
        AddHand(&f, OpenHand({-0.02, table_top - 0.017 - lift, 0.72}, R, 0.15, 0.12));
        f.scene.shapes.push_back(Labeled(
            Shape::Box({0.0, table_top + 0.02, 1.10}, cv::Matx33d::eye(), {0.6, 0.02, 0.50}),
            kTablePart, {150, 110, 70}, 0.5f));
        break;
      }
    }
    return f;
  }
};

// --- distance sweep -------------------------------------------------------------------

class DistanceSweepSequence : public Sequence {
 public:
  explicit DistanceSweepSequence(const HandDimensions& hand) : Sequence(hand) {}
  std::string Name() const override { return "distance-sweep"; }
  std::string Description() const override {
    return "an open hand, palm to the camera, from 0.45 m to 2.0 m and back";
  }
  int64_t NaturalFrames() const override { return 300; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.5, 1.2);
    const double z = 0.45 + 1.55 * 0.5 * (1 - std::cos(2 * M_PI * t));
    AddHand(&f, OpenHand({0.0, 0.09, z}, PalmFacing(0.05, 0.0, 0.0), 0.15, 0.15));
    return f;
  }
};

// --- wave -----------------------------------------------------------------------------

// Fast motion for the filter: an open hand, fingers spread, palm to the camera,
// held still for 1 s, then sweeping 24 cm across and back (1.5 s each way)
// while it rocks about the wrist and comes from 0.8 m to 0.6 m, then still
// again for 1 s. 5 s.
class WaveSequence : public Sequence {
 public:
  explicit WaveSequence(const HandDimensions& hand) : Sequence(hand) {}
  std::string Name() const override { return "wave"; }
  std::string Description() const override {
    return "an open hand at rest, then sweeping 24 cm across and back in 3 s while it rocks and "
           "comes from 0.8 m to 0.6 m, then at rest";
  }
  int64_t NaturalFrames() const override { return 150; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 5.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.0, 1.1);
    const double w = std::clamp(t - 1.0, 0.0, 3.0);  // seconds into the wave
    const double x = -0.12 * std::cos(2 * M_PI * w / 3.0);
    const double z = 0.8 - 0.2 * Ramp(t, 1.0, 4.0);
    const double roll = 0.3 * std::sin(2 * M_PI * w / 1.5);
    AddHand(&f, OpenHand({x, 0.10, z}, PalmFacing(roll, 0.0, 0.0), 0.1, 0.2));
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.0, 0.35, 1.45}, cv::Matx33d::eye(), {0.22, 0.40, 0.12}), kBodyPart,
                {70, 80, 120}, 0.5f));
    return f;
  }
};

// A hand waving hello: at rest for 1 s, then waving side to side about the
// wrist for 3 s while the forearm sways with it, then at rest again for 1 s.
// The seed picks the waving rate (1.0-1.6 Hz), the sway (6-12 cm), the swing
// about the wrist (0.3-0.55 rad each way) and the distance (0.6-0.9 m), so
// the fingertips pass at 0.8-2 m/s and turn at up to about 20 m/s^2. 5 s.
class FastWaveSequence : public Sequence {
 public:
  FastWaveSequence(uint64_t seed, const HandDimensions& hand) : Sequence(hand) {
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 29);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    rate_hz_ = 1.0 + 0.6 * unit(rng);
    sway_m_ = 0.06 + 0.06 * unit(rng);
    swing_rad_ = 0.3 + 0.25 * unit(rng);
    depth_m_ = 0.6 + 0.3 * unit(rng);
  }
  std::string Name() const override { return "wave-fast"; }
  std::string Description() const override {
    return "an open hand at rest, then waving hello about the wrist at 1.0-1.6 Hz for 3 s, then "
           "at rest";
  }
  int64_t NaturalFrames() const override { return 150; }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 5.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.0, 1.1);
    // The waving fades in and out over a quarter of a second at each end, as
    // a hand starts from rest and comes back to it.
    const double envelope = Ramp(t, 1.0, 1.25) * (1.0 - Ramp(t, 3.75, 4.0));
    const double phase = 2 * M_PI * rate_hz_ * std::max(0.0, t - 1.0);
    const double x = sway_m_ * envelope * std::sin(phase);
    const double roll = swing_rad_ * envelope * std::sin(phase);
    AddHand(&f, OpenHand({x, 0.10, depth_m_}, PalmFacing(roll, 0.0, 0.0), 0.1, 0.2));
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.0, 0.35, depth_m_ + 0.65}, cv::Matx33d::eye(), {0.22, 0.40, 0.12}),
                kBodyPart, {70, 80, 120}, 0.5f));
    return f;
  }

 private:
  double rate_hz_ = 1.3, sway_m_ = 0.09, swing_rad_ = 0.4, depth_m_ = 0.75;
};

// --- pen -----------------------------------------------------------------------------

// The second source paper's invisible pen: the index finger points at the
// sensor and its tip writes a circle, then a figure eight, in a plane facing
// the sensor. Between and around the two, the hand is drawn back 15 cm (pen
// up). A table reaches nearer to the sensor than the writing plane below it,
// so that without a background model the nearest point is its edge. The first
// second shows the static scene alone (for `--background`). The seed picks the
// writing distance (0.6-1.2 m), the shapes' size and the writing speed. 10 s.
class PenSequence : public Sequence {
 public:
  PenSequence(uint64_t seed, const HandDimensions& hand) : Sequence(hand) {
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 17);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    depth_m_ = 0.6 + 0.6 * unit(rng);
    radius_m_ = 0.06 + 0.03 * unit(rng);
    speed_ = 0.9 + 0.4 * unit(rng);
    // Fingers at the camera (hand y = -camera z), palm down, tilted 10 degrees
    // up so that the curled fingers stay behind the index.
    R_ = RotX(-0.17) * cv::Matx33d(1, 0, 0, 0, 0, 1, 0, -1, 0);
    const HandModel m = Hand(Pose({0, 0, 0}));
    tip_from_wrist_ = Front(m) - cv::Vec3d(0, 0, 0);
  }
  std::string Name() const override { return "pen"; }
  std::string Description() const override {
    char buf[200];
    std::snprintf(
        buf, sizeof buf,
        "an index fingertip writes a circle (radius %.0f mm) and a figure eight at %.2f m "
        "in front of the sensor, above a table",
        radius_m_ * 1e3, depth_m_);
    return buf;
  }
  int64_t NaturalFrames() const override { return 300; }
  bool HasPen() const override { return true; }
  nlohmann::json Facts() const override {
    return {{"pen_depth_m", depth_m_},
            {"pen_radius_m", radius_m_},
            {"pen_strokes", 2},
            {"pen_band_m", {depth_m_ - 0.06, depth_m_ + 0.05}}};
  }

  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? 10.0 * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.2, 1.1);
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.0, 0.22, depth_m_ + 0.40}, cv::Matx33d::eye(), {0.45, 0.02, 0.45}),
                kTablePart, {150, 110, 70}, 0.5f));
    if (t < 1.0) return f;  // the static scene alone
    int stroke = -1;
    const cv::Vec3d tip = Script(t, &stroke);
    AddHand(&f, Pose(tip - tip_from_wrist_));
    f.pen = PenTruth{Front(*f.hand), stroke};
    return f;
  }

 private:
  HandPose Pose(const cv::Vec3d& wrist) const {
    HandPose p;
    p.wrist_m = wrist;
    p.camera_from_hand = R_;
    for (int k = kMiddle; k <= kPinky; ++k) p.fingers[k].flex = {1.5, 1.6, 0.9};
    p.fingers[kThumb].flex = {0.6, 0.6, 0.5};
    p.fingers[kThumb].abduction = -0.2;
    return p;
  }
  static cv::Vec3d Front(const HandModel& m) {
    return m.points.at("index_tip") - cv::Vec3d(0, 0, m.tip_radius_m[kIndex]);
  }
  // The tip's path: travel and writing phases in seconds, stretched by the speed.
  cv::Vec3d Script(double t, int* stroke) const {
    const double r = radius_m_, z = depth_m_, back = 0.15;
    const double w1 = 2.2 / speed_, w2 = 2.6 / speed_;
    const cv::Vec3d centre1(-0.05, -0.03, z), centre2(0.05, -0.03, z);
    auto circle = [&](double s) {
      return centre1 + cv::Vec3d(r * std::sin(2 * M_PI * s), -r * std::cos(2 * M_PI * s), 0);
    };
    auto eight = [&](double s) {
      return centre2 + cv::Vec3d(r * std::sin(2 * M_PI * s), 0.5 * r * std::sin(4 * M_PI * s), 0);
    };
    const cv::Vec3d up(0, 0, back), enter(0.15, 0.25, back);
    // Phase boundaries.
    const double a = 1.0, b = a + 0.8, c = b + 0.4, d = c + w1, e = d + 0.4, g = e + 0.6,
                 h = g + 0.4, k = h + w2, l = k + 0.4;
    if (t < b) return circle(0) + up + enter * (1 - Ramp(t, a, b));
    if (t < c) return circle(0) + up * (1 - Ramp(t, b, c));
    if (t < d) return *stroke = 0, circle((t - c) / w1);
    if (t < e) return circle(0) + up * Ramp(t, d, e);
    if (t < g) return circle(0) + up + (eight(0) - circle(0)) * Ramp(t, e, g);
    if (t < h) return eight(0) + up * (1 - Ramp(t, g, h));
    if (t < k) return *stroke = 1, eight((t - h) / w2);
    return eight(0) + up * Ramp(t, k, l);
  }

  double depth_m_ = 0.8, radius_m_ = 0.08, speed_ = 1.0;
  cv::Matx33d R_;
  cv::Vec3d tip_from_wrist_;
};

// --- gestures ---------------------------------------------------------------------

// The second source paper's robot commands as hand gestures of the palm, each
// from rest to rest: push toward the sensor and back (forward), pull away and
// back (backward), a circle clockwise or counter-clockwise as the user sees it
// (rotate_cw, rotate_ccw), an open hand held still (stop). Between them the hand
// moves to a new place (0.55-1.45 m) and rests briefly; mixed in are motions
// that are no gesture: a free wander and a reach that closes the fingers.
// The seed picks the order, sizes, speeds, places and the hand's size.
class GesturesSequence : public Sequence {
 public:
  // `sized`: the hand's size is its own, not the seed's. `commands`: the five
  // commands once each, in the seed's order, from one place, each from rest
  // and back to rest for 0.3-0.6 s, with nothing else between them.
  GesturesSequence(uint64_t seed, const HandDimensions& hand, bool sized, bool commands)
      : Sequence(hand), commands_(commands) {
    std::mt19937_64 rng(seed * 0xD1B54A32D192ED03ULL + 5);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    auto uni = [&](double a, double b) { return a + (b - a) * unit(rng); };
    const double scale = uni(0.85, 1.15);  // drawn either way: the rest of the script stays
    if (!sized) hand_.scale = scale;
    std::vector<std::string> kinds;
    for (const char* c : {"forward", "backward", "rotate_cw", "rotate_ccw", "stop"})
      for (int k = 0; k < (commands ? 1 : 2); ++k) kinds.push_back(c);
    for (int k = 0; k < (commands ? 0 : 3); ++k) kinds.push_back("none");
    std::shuffle(kinds.begin(), kinds.end(), rng);
    // A place from which every gesture stays in view: the palm, a circle's
    // radius and the fingers above it inside the image at that distance.
    auto place = [&] {
      const double z = uni(0.55, 1.45);
      const double half_w = std::max(0.0, std::min(0.12, 0.55 * z - 0.21));
      const double half_h = std::max(0.0, std::min(0.10, 0.41 * z - 0.25));
      return cv::Vec3d(uni(-half_w, half_w), 0.03 + uni(-half_h, half_h), z);
    };
    double t = 0.0;
    cv::Vec3d at = commands ? place() : cv::Vec3d(uni(-0.1, 0.1), uni(-0.05, 0.1), uni(0.6, 1.3));
    segments_.push_back({"rest", t, t + (commands ? uni(0.3, 0.6) : 0.5), at, at});
    t = segments_.back().t1;
    int wanders = 0;
    for (const std::string& k : kinds) {
      if (!commands) {  // travel to the next place, then rest
        const cv::Vec3d next = place();
        segments_.push_back({"travel", t, t + 0.7, at, next});
        t += 0.7;
        at = next;
        segments_.push_back({"rest", t, t + uni(0.3, 0.5), at, at});
        t = segments_.back().t1;
      }
      Segment g{k, t, t, at, at};
      g.minimum_jerk = commands;
      if (k == "forward" || k == "backward") {
        g.size = uni(0.10, 0.17);
        g.t1 = t + uni(0.8, 1.5);
      } else if (k == "rotate_cw" || k == "rotate_ccw") {
        g.size = uni(0.08, 0.13);
        g.phase = uni(0.0, 2 * M_PI);
        g.t1 = t + uni(1.2, 2.2);
      } else if (k == "stop") {
        g.t1 = t + uni(1.4, 1.8);
      } else {
        g.variant = wanders++ % 2;
        g.size = uni(0.06, 0.12);
        g.phase = uni(0.0, 2 * M_PI);
        g.t1 = t + uni(3.0, 5.0);
      }
      segments_.push_back(g);
      t = g.t1;
      at = Position(g, g.t1);  // where the hand ended
      // Commands: the rest this gesture ends with and the one the next starts from.
      segments_.push_back(
          {"rest", t, t + (commands ? uni(0.3, 0.6) + uni(0.3, 0.6) : uni(0.3, 0.5)), at, at});
      t = segments_.back().t1;
    }
    duration_s_ = t;
  }
  std::string Name() const override { return commands_ ? "gesture-commands" : "gestures"; }
  std::string Description() const override {
    if (commands_)
      return "the five robot commands once each, from one place at 0.55-1.45 m, each from rest "
             "and back to rest for 0.3-0.6 s, on minimum-jerk strokes";
    return "open-hand gestures of the palm for robot commands (push, pull, circles both ways, "
           "open hand held still) at 0.55-1.45 m, with travel, rests and motion that is no gesture";
  }
  int64_t NaturalFrames() const override {
    return static_cast<int64_t>(std::ceil(duration_s_ * 30.0)) + 1;
  }
  nlohmann::json Facts() const override {
    return {{"duration_s", duration_s_}, {"hand_scale", hand_.scale}};
  }
  std::vector<GestureLabel> GestureLabels(int64_t n) const override {
    std::vector<GestureLabel> out;
    const double per_frame = n > 1 ? duration_s_ / (n - 1) : 1.0;
    for (const Segment& s : segments_) {
      if (s.kind == "rest" || s.kind == "travel") continue;
      out.push_back({static_cast<int64_t>(std::ceil(s.t0 / per_frame)),
                     static_cast<int64_t>(std::floor(s.t1 / per_frame)), s.kind});
    }
    return out;
  }

  SequenceFrame Frame(int64_t i, int64_t n) const override {
    const double t = n > 1 ? duration_s_ * static_cast<double>(i) / (n - 1) : 0.0;
    SequenceFrame f;
    AddRoom(&f.scene, 3.2, 1.1);
    f.scene.shapes.push_back(
        Labeled(Shape::Box({0.05, 0.35, 1.95}, cv::Matx33d::eye(), {0.22, 0.45, 0.12}), kBodyPart,
                {70, 80, 120}, 0.5f));
    const Segment& s = At(t);
    const cv::Vec3d palm = Position(s, t);
    double curl = 0.1;
    if (s.kind == "none" && s.variant == 1) curl = 0.9 * std::sin(M_PI * Phase(s, t));  // reach
    const HandPose pose = OpenHand({0, 0, 0}, PalmFacing(0.08, 0.0, 0.05), curl, 0.15);
    HandPose placed = pose;
    placed.wrist_m = palm - Hand(pose).points.at("palm_center");
    AddHand(&f, placed);
    return f;
  }

 private:
  struct Segment {
    std::string kind;  // rest, travel, a command, or none
    double t0, t1;
    cv::Vec3d from, to;  // palm centre at the start (and, travelling, the end)
    double size = 0, phase = 0;
    int variant = 0;
    // Each stroke on a minimum-jerk profile, which leaves rest more slowly
    // than a cosine: a push goes out, turns at rest and comes back.
    bool minimum_jerk = false;
  };
  static double MinimumJerk(double u) {
    u = std::clamp(u, 0.0, 1.0);
    return u * u * u * (10 - 15 * u + 6 * u * u);
  }
  static double Phase(const Segment& s, double t) {
    return s.t1 > s.t0 ? std::clamp((t - s.t0) / (s.t1 - s.t0), 0.0, 1.0) : 1.0;
  }
  const Segment& At(double t) const {
    for (const Segment& s : segments_)
      if (t < s.t1) return s;
    return segments_.back();
  }
  // The palm centre during segment s at time t.
  static cv::Vec3d Position(const Segment& s, double t) {
    const double u = Phase(s, t);
    // 0 -> 1 -> 0 and 0 -> 2 pi, at rest at both ends.
    const double bump = s.minimum_jerk ? MinimumJerk(2 * u) - MinimumJerk(2 * u - 1)
                                       : 0.5 * (1 - std::cos(2 * M_PI * u));
    const double sweep = 2 * M_PI * (s.minimum_jerk ? MinimumJerk(u) : Smooth(u));
    if (s.kind == "travel") return s.from + (s.to - s.from) * Smooth(u);
    if (s.kind == "forward") return s.from + cv::Vec3d(0, 0, -s.size * bump);
    if (s.kind == "backward") return s.from + cv::Vec3d(0, 0, s.size * bump);
    if (s.kind == "rotate_cw" || s.kind == "rotate_ccw") {
      // Clockwise as the user sees it: top -> image left -> bottom -> image right.
      const double sign = s.kind == "rotate_cw" ? -1.0 : 1.0;
      auto on = [&](double a) {
        return cv::Vec3d(sign * s.size * std::sin(a), -s.size * std::cos(a), 0);
      };
      return s.from + on(s.phase + sweep) - on(s.phase);
    }
    if (s.kind == "stop") {  // held still: a tremor of a millimetre
      return s.from + cv::Vec3d(0.001 * std::sin(37 * t), 0.001 * std::cos(23 * t), 0);
    }
    if (s.kind == "none" && s.variant == 0) {  // a free wander, drifting away
      const double d = s.size;
      return s.from +
             cv::Vec3d(d * std::sin(2 * M_PI * 1.3 * u * 2 + s.phase) - d * std::sin(s.phase),
                       0.7 * d * (1 - std::cos(2 * M_PI * 0.9 * u * 2)),
                       0.8 * d * std::sin(2 * M_PI * 0.6 * u * 2)) +
             cv::Vec3d(0.05, 0.0, 0.04) * Smooth(u);
    }
    if (s.kind == "none") {  // a reach: out to the side and up, closing the fingers, partly back
      return s.from + cv::Vec3d(0.18 * bump + 0.06 * Smooth(u), -0.08 * bump, -0.05 * Smooth(u));
    }
    return s.from;  // rest
  }

  bool commands_ = false;
  std::vector<Segment> segments_;
  double duration_s_ = 0;
};

// A scene reflected in the camera's y-z plane (x -> -x): the right hand
// becomes a left one, at the mirrored place, making the mirrored motion (a
// clockwise circle becomes a counter-clockwise one).
class MirroredSequence : public Sequence {
 public:
  explicit MirroredSequence(std::unique_ptr<Sequence> inner)
      : Sequence(inner->hand()), inner_(std::move(inner)) {}
  std::string Name() const override { return inner_->Name(); }
  std::string Description() const override {
    std::string d = inner_->Description();
    for (const auto& [from, to] :
         {std::pair<std::string, std::string>{"right hand", "left hand"}, {"along +x", "along -x"}})
      if (const size_t at = d.find(from); at != std::string::npos) d.replace(at, from.size(), to);
    return d + " (the scene mirrored: a left hand)";
  }
  int64_t NaturalFrames() const override { return inner_->NaturalFrames(); }
  bool HasObject() const override { return inner_->HasObject(); }
  bool HasPen() const override { return inner_->HasPen(); }
  nlohmann::json Facts() const override { return inner_->Facts(); }
  std::vector<GestureLabel> GestureLabels(int64_t n) const override {
    std::vector<GestureLabel> labels = inner_->GestureLabels(n);
    for (GestureLabel& l : labels)
      l.command = l.command == "rotate_cw"    ? "rotate_ccw"
                  : l.command == "rotate_ccw" ? "rotate_cw"
                                              : l.command;
    return labels;
  }
  SequenceFrame Frame(int64_t i, int64_t n) const override {
    SequenceFrame f = inner_->Frame(i, n);
    const cv::Matx33d S = cv::Matx33d::diag({-1.0, 1.0, 1.0});
    for (Shape& s : f.scene.shapes) {
      s.a = S * s.a;
      s.b = S * s.b;  // a capsule's end, or a plane's normal
      s.R = S * s.R;
    }
    if (f.hand) {
      for (auto& [name, p] : f.hand->points) p = S * p;
      for (auto& finger : f.hand->joints)
        for (cv::Vec3d& p : finger) p = S * p;
    }
    if (f.object_centre_m) f.object_centre_m = S * *f.object_centre_m;
    if (f.object_rotation) f.object_rotation = S * *f.object_rotation * S;
    if (f.pen) f.pen->point_m = S * f.pen->point_m;
    return f;
  }

 private:
  std::unique_ptr<Sequence> inner_;
};

std::unique_ptr<Sequence> MakeRightHanded(const std::string& name, uint64_t seed,
                                          const HandChoice& choice) {
  HandDimensions hand = RandomHand(choice.random_seed);
  if (choice.scale > 0) hand.scale = choice.scale;
  hand.turned = choice.turned;
  if (name == "pen") return std::make_unique<PenSequence>(seed, hand);
  if (name == "gestures" || name == "gesture-commands")
    return std::make_unique<GesturesSequence>(
        seed, hand, choice.scale > 0 || choice.random_seed > 0, name == "gesture-commands");
  if (name == "planes") return std::make_unique<PlanesSequence>();
  if (name == "pinch") return std::make_unique<PinchSequence>(PinchSequence::Variant::kPlain, hand);
  if (name == "pinch-fast")
    return std::make_unique<PinchSequence>(PinchSequence::Variant::kFast, hand);
  if (name == "pinch-toward")
    return std::make_unique<PinchSequence>(PinchSequence::Variant::kIndexToward, hand);
  if (name == "open-hand") return std::make_unique<OpenHandSequence>(hand);
  if (name == "hard-cases") return std::make_unique<HardCasesSequence>(hand);
  if (name == "poses") return std::make_unique<PosesSequence>(hand);
  if (name == "distance-sweep") return std::make_unique<DistanceSweepSequence>(hand);
  if (name == "wave") return std::make_unique<WaveSequence>(hand);
  if (name == "wave-fast") return std::make_unique<FastWaveSequence>(seed, hand);
  throw UsageError(
      "scene '" + name +
      "': expected planes, pinch, pinch-fast, pinch-toward, open-hand, poses, hard-cases, "
      "distance-sweep, wave, wave-fast, pen, gestures, gesture-commands or chessboard");
}

}  // namespace

void Sequence::AddHand(SequenceFrame* f, const HandPose& pose) const {
  HandModel hand = Hand(pose);
  for (const Shape& s : hand.shapes) f->scene.shapes.push_back(s);
  f->hand = std::move(hand);
}

std::vector<std::string> SequenceNames() {
  return {"planes", "pinch",      "pinch-fast",      "pinch-toward", "open-hand",
          "poses",  "hard-cases", "distance-sweep",  "wave",         "wave-fast",
          "pen",    "gestures",   "gesture-commands"};
}

std::unique_ptr<Sequence> MakeSequence(const std::string& name, uint64_t seed,
                                       const HandChoice& choice) {
  std::unique_ptr<Sequence> s = MakeRightHanded(name, seed, choice);
  if (choice.left) return std::make_unique<MirroredSequence>(std::move(s));
  return s;
}

}  // namespace depthgrasp::synth
