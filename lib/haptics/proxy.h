// God-object (proxy) rendering of a fingertip against a box. The device point
// is the tracked fingertip (the centre of the finger's end sphere); the proxy
// is where that sphere would be if it could not enter the box. The rendered
// force is F = K (proxy - device). Contacts carry Coulomb friction: the proxy
// sticks to the surface while |F_t| <= mu F_n and slides on the cone's edge
// otherwise. Positions in metres, forces in newtons.
#pragma once

#include <optional>

#include <opencv2/core.hpp>

namespace depthgrasp::haptics {

struct BoxPose {
  cv::Vec3d centre_m{0, 0, 0};
  cv::Matx33d R = cv::Matx33d::eye();  // box axes as columns (world from box)
  cv::Vec3d half_m{0.05, 0.05, 0.05};
};

struct ProxyState {
  bool contact = false;
  cv::Vec3d proxy_m{0, 0, 0};                      // world
  cv::Vec3d force_n{0, 0, 0};                      // on the finger: K (proxy - device)
  cv::Vec3d normal{0, 0, 0};                       // contact normal, out of the box (world)
  cv::Vec3d tangent1{0, 0, 0}, tangent2{0, 0, 0};  // the pad frame's tangential axes
  cv::Vec3d contact_point_m{0, 0, 0};              // on the box surface, where the reaction acts
  double penetration_m = 0;                        // how deep the device is inside the inflated box
  // Pad-frame components of force_n.
  double normal_n = 0, tangent1_n = 0, tangent2_n = 0;
};

class GodObject {
 public:
  GodObject(double stiffness_n_per_m, double friction, double finger_radius_m)
      : k_(stiffness_n_per_m), mu_(friction), r_(finger_radius_m) {}
  // One haptic step with the box where it is now.
  const ProxyState& Update(const cv::Vec3d& device_m, const BoxPose& box);
  const ProxyState& state() const { return state_; }
  void Reset() {
    state_ = ProxyState();
    stuck_local_.reset();
  }

 private:
  double k_, mu_, r_;
  ProxyState state_;
  std::optional<cv::Vec3d> stuck_local_;  // proxy in box coordinates while in contact
  int face_axis_ = -1, face_sign_ = 0;
};

}  // namespace depthgrasp::haptics
