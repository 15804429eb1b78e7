#include "camera/pinhole.h"

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "core/check.h"

namespace depthgrasp {

cv::Mat PinholeCamera::DistortionMat() const {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(i) = distortion[i];
  return d;
}

bool PinholeCamera::HasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

cv::Point2d PinholeCamera::Project(const cv::Point3d& p) const {
  const double x = p.x / p.z, y = p.y / p.z;
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

cv::Point2d PinholeCamera::Unproject(const cv::Point2d& pixel) const {
  if (!HasDistortion()) return {(pixel.x - cx) / fx, (pixel.y - cy) / fy};
  std::vector<cv::Point2d> in{pixel}, out;
  cv::undistortPoints(
      in, out, cv::Mat(K()), DistortionMat(), cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  return out[0];
}

bool PinholeCamera::Check(const std::string& prefix, std::string* error) const {
  OptionCheck c(prefix, error);
  c.Gt("image_width", width, 0).Gt("image_height", height, 0);
  c.Finite("fx", fx)
      .Finite("fy", fy)
      .Finite("cx", cx)
      .Finite("cy", cy)
      .Gt("fx", fx, 0.0)
      .Gt("fy", fy, 0.0);
  static const char* kNames[] = {"distortion.k1", "distortion.k2", "distortion.p1", "distortion.p2",
                                 "distortion.k3"};
  for (int i = 0; i < 5; ++i) c.Finite(kNames[i], distortion[i]);
  return c.ok();
}

PinholeCamera ScaledTo(const PinholeCamera& c, int width, int height) {
  PinholeCamera s = c;
  const double sx = static_cast<double>(width) / c.width,
               sy = static_cast<double>(height) / c.height;
  s.width = width;
  s.height = height;
  s.fx *= sx;
  s.fy *= sy;
  // Pixel centres: (u + 0.5) scales, so cx' = (cx + 0.5) sx - 0.5.
  s.cx = (c.cx + 0.5) * sx - 0.5;
  s.cy = (c.cy + 0.5) * sy - 0.5;
  return s;
}

}  // namespace depthgrasp
