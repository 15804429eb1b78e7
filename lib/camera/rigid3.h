// A rigid transform between two frames, after COLMAP's Rigid3d. A pose named
// `b_from_a` maps points of frame a into frame b: x_in_b = b_from_a * x_in_a;
// `c_from_b * b_from_a` is c_from_a. Metres.
#pragma once

#include <array>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace depthgrasp {

struct Rigid3d {
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d t{0, 0, 0};

  // From an angle-axis (Rodrigues) rotation and a translation.
  static Rigid3d FromAngleAxis(const cv::Vec3d& angle_axis, const cv::Vec3d& translation) {
    Rigid3d p;
    cv::Rodrigues(angle_axis, p.R);
    p.t = translation;
    return p;
  }
  // From a Ceres pose block: angle-axis rotation, then translation.
  static Rigid3d FromArray(const double* pose6) {
    return FromAngleAxis({pose6[0], pose6[1], pose6[2]}, {pose6[3], pose6[4], pose6[5]});
  }
  cv::Vec3d AngleAxis() const {
    cv::Vec3d r;
    cv::Rodrigues(R, r);
    return r;
  }
  std::array<double, 6> ToArray() const {
    const cv::Vec3d r = AngleAxis();
    return {r[0], r[1], r[2], t[0], t[1], t[2]};
  }

  cv::Vec3d operator*(const cv::Vec3d& x) const { return R * x + t; }
  Rigid3d operator*(const Rigid3d& b_from_a) const { return {R * b_from_a.R, R * b_from_a.t + t}; }
  Rigid3d Inverse() const { return {R.t(), -(R.t() * t)}; }
};

}  // namespace depthgrasp
