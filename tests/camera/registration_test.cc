#include "camera/registration.h"

#include "test_util.h"

namespace depthgrasp {
namespace {

PinholeCamera Cam(double f) {
  PinholeCamera c;
  c.fx = c.fy = f;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

// A wall at 2 m with a square at 1 m in front of it, seen by a depth camera and
// an RGB camera 10 cm to its right whose image is red left of u = 320, blue right.
TEST(Registration, ZBufferHidesOccludedPointsAndColoursVisibleOnes) {
  const PinholeCamera depth = Cam(580), rgb = Cam(520);
  cv::Mat3f xyz(480, 640);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const bool square = u >= 280 && u < 360 && v >= 200 && v < 280;
      const double z = square ? 1.0 : 2.0;
      xyz(v, u) =
          cv::Vec3f(static_cast<float>((u - depth.cx) * z / depth.fx),
                    static_cast<float>((v - depth.cy) * z / depth.fy), static_cast<float>(z));
    }
  cv::Mat3b image(480, 640, cv::Vec3b(255, 0, 0));
  image.colRange(320, 640).setTo(cv::Vec3b(0, 0, 255));
  // RGB camera at x = +0.1 m in the depth frame: p_rgb = p_depth - (0.1, 0, 0).
  const ColorizeResult r =
      ColorizeCloud(xyz, image, rgb, depth, Rigid3d{cv::Matx33d::eye(), cv::Vec3d(-0.1, 0, 0)});

  // Independent check by geometry: a wall point is hidden iff the ray from the RGB
  // centre to it crosses the square's plane z = 1 m inside the square.
  const double sx0 = (280 - depth.cx) / depth.fx, sx1 = (359 - depth.cx) / depth.fx;
  const double sy0 = (200 - depth.cy) / depth.fy, sy1 = (279 - depth.cy) / depth.fy;
  int64_t checked = 0, wrong = 0;
  for (int v = 0; v < 480; v += 3)
    for (int u = 0; u < 640; u += 3) {
      const cv::Vec3f p = xyz(v, u);
      const cv::Vec3d q(p[0] - 0.1, p[1], p[2]);
      const double pu = rgb.fx * q[0] / q[2] + rgb.cx, pv = rgb.fy * q[1] / q[2] + rgb.cy;
      if (pu < 1 || pv < 1 || pu > 638 || pv > 478) continue;
      bool hidden = false;
      if (p[2] > 1.5) {
        const double hx = 0.1 + (q[0] / q[2]) * 1.0,
                     hy = q[1] / q[2];  // crossing of z = 1 in depth frame
        hidden = hx > sx0 - 0.004 && hx < sx1 + 0.004 && hy > sy0 - 0.004 && hy < sy1 + 0.004;
        const bool near_edge = std::abs(hx - sx0) < 0.01 || std::abs(hx - sx1) < 0.01 ||
                               std::abs(hy - sy0) < 0.01 || std::abs(hy - sy1) < 0.01;
        if (near_edge) continue;
      }
      ++checked;
      const bool coloured = r.has_color(v, u) != 0;
      if (coloured == hidden) ++wrong;
      if (coloured) {
        const cv::Vec3b expect = pu < 319.5 ? cv::Vec3b(255, 0, 0) : cv::Vec3b(0, 0, 255);
        if (std::abs(pu - 319.5) > 2 && r.rgb(v, u) != expect) ++wrong;
      }
    }
  EXPECT_GT(checked, 20000);
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(r.occluded, 1000);  // the square's shadow in the RGB view
}

}  // namespace
}  // namespace depthgrasp
