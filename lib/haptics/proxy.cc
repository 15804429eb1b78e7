#include "haptics/proxy.h"

#include <cmath>

namespace depthgrasp::haptics {

const ProxyState& GodObject::Update(const cv::Vec3d& device, const BoxPose& box) {
  const cv::Matx33d Rt = box.R.t();
  const cv::Vec3d d = Rt * (device - box.centre_m);  // device in box coordinates
  const cv::Vec3d inflated = box.half_m + cv::Vec3d::all(r_);
  // Penetration along each axis (positive inside the box inflated by the finger radius).
  double best = 1e9;
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    const double pen = inflated[a] - std::abs(d[a]);
    if (pen <= 0) {
      axis = -1;
      best = pen;
      break;
    }
    // Keep the face touched first while the contact lasts, so a deep squeeze does not flip faces.
    const double score = (stuck_local_ && a == face_axis_) ? pen - 1e3 : pen;
    if (score < best) best = score, axis = a;
  }
  ProxyState s;
  if (axis < 0) {
    stuck_local_.reset();
    face_axis_ = -1;
    s.proxy_m = device;
    state_ = s;
    return state_;
  }
  const int sign = (stuck_local_ && axis == face_axis_) ? face_sign_ : (d[axis] >= 0 ? 1 : -1);
  const double h = inflated[axis] - sign * d[axis];  // depth below the face
  // Device projected onto the face (in box coordinates).
  cv::Vec3d surface = d;
  surface[axis] = sign * inflated[axis];
  cv::Vec3d proxy_local = surface;
  if (stuck_local_) {
    // Tangential offset of the stuck point from the projected device.
    cv::Vec3d delta = *stuck_local_ - surface;
    delta[axis] = 0;
    const double dn = cv::norm(delta);
    const double limit = mu_ * h;         // |F_t| <= mu F_n  <=>  |delta| <= mu h
    if (dn > limit) delta *= limit / dn;  // slide along the cone's edge
    proxy_local = surface + delta;
  }
  // The proxy stays on the face (clamped to its extent).
  for (int a = 0; a < 3; ++a)
    if (a != axis) proxy_local[a] = std::max(-inflated[a], std::min(inflated[a], proxy_local[a]));
  stuck_local_ = proxy_local;
  face_axis_ = axis;
  face_sign_ = sign;

  cv::Vec3d n_local(0, 0, 0), t1_local(0, 0, 0);
  n_local[axis] = sign;
  t1_local[(axis + 1) % 3] = 1;
  s.contact = true;
  s.penetration_m = h;
  s.proxy_m = box.centre_m + box.R * proxy_local;
  s.normal = box.R * n_local;
  s.tangent1 = box.R * t1_local;
  s.tangent2 = s.normal.cross(s.tangent1);
  s.force_n = k_ * (s.proxy_m - device);
  s.contact_point_m = s.proxy_m - r_ * s.normal;
  s.normal_n = s.force_n.dot(s.normal);
  s.tangent1_n = s.force_n.dot(s.tangent1);
  s.tangent2_n = s.force_n.dot(s.tangent2);
  state_ = s;
  return state_;
}

}  // namespace depthgrasp::haptics
