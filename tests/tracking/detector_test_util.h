// What the hand detector's tests share.
#pragma once

#include "camera/pinhole.h"

namespace depthgrasp {

// A Kinect v1's depth camera without distortion: 580 px focal length, the
// principal point at the image's centre (640 x 480).
inline PinholeCamera DetectorTestCamera() {
  PinholeCamera c;
  c.fx = c.fy = 580;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

}  // namespace depthgrasp
