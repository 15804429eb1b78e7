// An articulated adult hand built from capsules and ellipsoids: palm, five
// fingers of three segments each, wrist and forearm, posed by joint angles. A
// family of hands: the default right hand, seeded random proportions
// (RandomHand), held palm first or back first. (A left hand is a scene's
// mirror image: HandChoice in synth/sequences.h.)
// Hand frame: origin at the
// wrist centre, x radial (towards the thumb), y distal (towards the middle
// finger), z volar (out of the palm); metres and radians.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "synth/geometry.h"

namespace depthgrasp::synth {

enum Finger { kThumb = 0, kIndex, kMiddle, kRing, kPinky };

// Part labels carried by the hand's shapes: 10 * finger + segment (segment 2 is
// distal), kPalmPart, kForearmPart.
inline constexpr int kPalmPart = 50;
inline constexpr int kForearmPart = 60;
inline int FingerPart(int finger, int segment) { return 10 * finger + segment; }

struct FingerPose {
  std::array<double, 3> flex{0, 0,
                             0};  // MCP, PIP, DIP (thumb: CMC, MCP, IP), positive towards the palm
  double abduction = 0;           // spread in the palm plane, positive towards the thumb
};

struct HandPose {
  cv::Vec3d wrist_m{0, 0, 0.7};                       // wrist centre, camera frame
  cv::Matx33d camera_from_hand = cv::Matx33d::eye();  // columns: hand x, y, z in the camera frame
  std::array<FingerPose, 5> fingers;
};

struct HandDimensions {
  double scale = 1.0;  // uniform scale of every length below
  std::array<std::array<double, 3>, 5> segment_m{{{0.046, 0.032, 0.026},
                                                  {0.040, 0.024, 0.019},
                                                  {0.045, 0.028, 0.020},
                                                  {0.042, 0.027, 0.020},
                                                  {0.033, 0.019, 0.018}}};
  std::array<double, 5> radius_m{0.0105, 0.0088, 0.0090, 0.0085, 0.0075};
  // Finger bases (MCP knuckles, thumb CMC) in the hand frame.
  std::array<cv::Vec3d, 5> base_m{cv::Vec3d(0.022, 0.028, 0.010), cv::Vec3d(0.029, 0.093, 0.0),
                                  cv::Vec3d(0.009, 0.097, 0.0), cv::Vec3d(-0.011, 0.092, 0.0),
                                  cv::Vec3d(-0.030, 0.083, 0.0)};
  cv::Vec3d palm_semi_axes_m{0.043, 0.050, 0.015};
  double wrist_half_width_m = 0.029;  // radial/ulnar half width at the crease
  double wrist_half_depth_m = 0.019;  // dorsal/volar half thickness
  double forearm_length_m = 0.24;
  double thumb_angle_rad = 0;  // the thumb's rest direction turned about the palm normal,
                               // positive away from the index
  // Held the other way round about its long axis: the back of the hand where
  // the scene holds the palm (and the thumb on the other side).
  bool turned = false;
};

// A seeded random adult hand: size 0.8-1.2, each finger's length and width
// within +-15 % of the default's, the palm's width within +-10 %, the thumb's
// base within +-6 mm (along the palm +-8 mm) and its rest direction within
// +-0.2 rad. Right-handed and palm first; seed 0 is the default hand.
HandDimensions RandomHand(uint64_t seed);

// A posed hand: its shapes (camera frame) and the ground-truth points.
struct HandModel {
  std::vector<Shape> shapes;
  // thumb_tip ... pinky_tip (centre of the distal segment's end sphere, one radius
  // inside the skin), palm_center, wrist_radial, wrist_ulnar (surface points).
  std::map<std::string, cv::Vec3d> points;
  std::array<double, 5> tip_radius_m{};
  std::array<std::array<cv::Vec3d, 4>, 5> joints;  // per finger: base, two joints, tip
};

// Names of the ground-truth points in groundtruth.csv order.
const std::vector<std::string>& HandPointNames();

HandModel BuildHand(const HandPose& pose, const HandDimensions& dims = {});

// The direction of a finger's segment in the (right) hand's frame, posed;
// `thumb_angle_rad` as in HandDimensions.
cv::Vec3d FingerDirection(int finger, const FingerPose& pose, int segment,
                          double thumb_angle_rad = 0);

// Rotation whose columns are orthonormal axes: `a` maps onto `a_target` exactly
// and `b` as close to `b_target` as the first allows.
cv::Matx33d AlignTwoVectors(const cv::Vec3d& a, const cv::Vec3d& b, const cv::Vec3d& a_target,
                            const cv::Vec3d& b_target);

}  // namespace depthgrasp::synth
