#include "synth/hand.h"

#include <cmath>
#include <random>

namespace depthgrasp::synth {
namespace {

const cv::Vec3b kSkin(224, 172, 150);

// Frame of a finger's flexion: columns are the lateral (flexion) axis, the rest
// direction and the direction flexion bends towards.
cv::Matx33d FingerFrame(int finger, double thumb_angle) {
  if (finger == kThumb) {
    // The thumb rests pointing radially and distally, slightly volar, and
    // flexes across the palm.
    const double c = std::cos(thumb_angle), s = std::sin(thumb_angle);
    const auto turn = [&](double x, double y, double z) {
      return cv::Vec3d(c * x + s * y, -s * x + c * y, z);
    };
    const cv::Vec3d y = cv::normalize(turn(0.72, 0.62, 0.30));
    cv::Vec3d z = turn(-0.55, 0.15, 0.82);
    z = cv::normalize(z - z.dot(y) * y);
    const cv::Vec3d x = y.cross(z);
    return {x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]};
  }
  // Fingers: slight natural splay around the middle finger.
  const double splay[5] = {0, 0.10, 0.0, -0.08, -0.18};
  const double c = std::cos(splay[finger]), s = std::sin(splay[finger]);
  const cv::Vec3d y(-s, c, 0), z(0, 0, 1);
  const cv::Vec3d x = y.cross(z);
  return {x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]};
}

}  // namespace

const std::vector<std::string>& HandPointNames() {
  static const std::vector<std::string> names = {"thumb_tip",    "index_tip",  "middle_tip",
                                                 "ring_tip",     "pinky_tip",  "palm_center",
                                                 "wrist_radial", "wrist_ulnar"};
  return names;
}

cv::Vec3d FingerDirection(int finger, const FingerPose& pose, int segment, double thumb_angle_rad) {
  double flex = 0;
  for (int k = 0; k <= segment; ++k) flex += pose.flex[k];
  const cv::Matx33d F = FingerFrame(finger, thumb_angle_rad);
  // Abduction turns the finger about the bending axis' normal (the palm normal for fingers).
  const double ca = std::cos(pose.abduction), sa = std::sin(pose.abduction);
  const cv::Vec3d local(sa * std::cos(flex), ca * std::cos(flex), std::sin(flex));
  return F * local;
}

HandModel BuildHand(const HandPose& pose, const HandDimensions& d) {
  HandModel m;
  const double s = d.scale;
  // A turned hand: rotated half a turn about its y.
  const cv::Matx33d R = d.turned ? pose.camera_from_hand * cv::Matx33d::diag({-1.0, 1.0, -1.0})
                                 : pose.camera_from_hand;
  auto to_cam = [&](const cv::Vec3d& p_hand) { return pose.wrist_m + R * (p_hand * s); };
  auto add = [&](Shape shape, int part) {
    shape.part = part;
    shape.material.rgb = kSkin;
    shape.material.albedo = 0.55f;
    m.shapes.push_back(shape);
  };

  // Palm: a flattened ellipsoid plus one capsule per metacarpal for its square outline.
  const cv::Vec3d palm_centre_hand(0.0, 0.050, 0.0);
  add(Shape::Ellipsoid(to_cam(palm_centre_hand), R, d.palm_semi_axes_m * s), kPalmPart);
  for (int f = kIndex; f <= kPinky; ++f) {
    const cv::Vec3d knuckle = d.base_m[f];
    const cv::Vec3d root(knuckle[0] * 0.55, 0.012, 0.0);
    add(Shape::Capsule(to_cam(root), to_cam(knuckle - cv::Vec3d(0, 0.004, 0)), 0.0115 * s),
        kPalmPart);
  }
  // Thenar eminence joining the thumb to the palm.
  add(Shape::Capsule(to_cam(cv::Vec3d(0.010, 0.012, 0.004)),
                     to_cam(d.base_m[kThumb] + cv::Vec3d(0.004, 0.012, 0)), 0.016 * s),
      kPalmPart);
  // Wrist and forearm: an ellipsoidal wrist and a capsule forearm along -y.
  add(Shape::Ellipsoid(to_cam(cv::Vec3d(0, 0, 0)), R,
                       cv::Vec3d(d.wrist_half_width_m, 0.02, d.wrist_half_depth_m) * s),
      kForearmPart);
  add(Shape::Capsule(to_cam(cv::Vec3d(0, -0.02, 0)), to_cam(cv::Vec3d(0, -d.forearm_length_m, 0)),
                     0.026 * s),
      kForearmPart);

  for (int f = kThumb; f <= kPinky; ++f) {
    cv::Vec3d p = d.base_m[f];
    m.joints[f][0] = to_cam(p);
    for (int seg = 0; seg < 3; ++seg) {
      const cv::Vec3d dir = FingerDirection(f, pose.fingers[f], seg, d.thumb_angle_rad);
      const cv::Vec3d q = p + dir * d.segment_m[f][seg];
      // Segments taper slightly towards the tip.
      const double r = d.radius_m[f] * (1.0 - 0.06 * (2 - seg)) * s;
      const double r_seg = seg == 2 ? d.radius_m[f] * s : r + 0.0006 * s;
      add(Shape::Capsule(to_cam(p), to_cam(q), r_seg), FingerPart(f, seg));
      p = q;
      m.joints[f][seg + 1] = to_cam(p);
    }
    m.tip_radius_m[f] = d.radius_m[f] * s;
  }
  const char* tip_names[5] = {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"};
  for (int f = 0; f < 5; ++f) m.points[tip_names[f]] = m.joints[f][3];
  // Midway between the knuckles and the wrist, in the middle of the palm's thickness.
  m.points["palm_center"] = to_cam(cv::Vec3d(0.0, 0.5 * d.base_m[kMiddle][1], 0.0));
  m.points["wrist_radial"] = to_cam(cv::Vec3d(d.wrist_half_width_m, 0, 0));
  m.points["wrist_ulnar"] = to_cam(cv::Vec3d(-d.wrist_half_width_m, 0, 0));
  return m;
}

HandDimensions RandomHand(uint64_t seed) {
  HandDimensions d;
  if (seed == 0) return d;
  std::mt19937_64 rng(seed * 0xA24BAED4963EE407ULL + 29);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  d.scale = 1.0 + 0.2 * unit(rng);
  const double width = 1.0 + 0.10 * unit(rng);
  for (int f = kThumb; f <= kPinky; ++f) {
    const double length = 1.0 + 0.15 * unit(rng);
    for (double& seg : d.segment_m[f]) seg *= length * (1.0 + 0.03 * unit(rng));
    d.radius_m[f] *= 1.0 + 0.15 * unit(rng);
    if (f != kThumb) {
      d.base_m[f][0] *= width;
      d.base_m[f][1] *= 1.0 + 0.04 * unit(rng);
    }
  }
  d.base_m[kThumb] += cv::Vec3d(0.006 * unit(rng), 0.008 * unit(rng), 0.003 * unit(rng));
  d.base_m[kThumb][0] *= width;
  d.thumb_angle_rad = 0.2 * unit(rng);
  d.palm_semi_axes_m[0] *= width;
  d.wrist_half_width_m *= width;
  return d;
}

cv::Matx33d AlignTwoVectors(const cv::Vec3d& a, const cv::Vec3d& b, const cv::Vec3d& at,
                            const cv::Vec3d& bt) {
  auto basis = [](const cv::Vec3d& x, const cv::Vec3d& y) {
    const cv::Vec3d e1 = cv::normalize(x);
    const cv::Vec3d e2 = cv::normalize(y - y.dot(e1) * e1);
    const cv::Vec3d e3 = e1.cross(e2);
    return cv::Matx33d(e1[0], e2[0], e3[0], e1[1], e2[1], e3[1], e1[2], e2[2], e3[2]);
  };
  return basis(at, bt) * basis(a, b).t();
}

}  // namespace depthgrasp::synth
