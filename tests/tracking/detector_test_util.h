// What the hand detector's tests share.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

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

// A flat cut-out adult hand at 0.7 m in front of a wall at 2 m (1 px = 1.2 mm):
// a palm disc, four fingers pointing up and a thumb pointing right, with known
// tip pixels.
struct FlatHand {
  cv::Mat1f z;
  cv::Point2f palm{320, 300}, thumb_tip, index_tip;
  double depth = 0.7;
};

// A flat hand at 0.7 m; `palm_stretch_px` > 0 makes its palm that much longer
// than wide, a disc stretched along the hand's axis (a stadium). Its fingers'
// and thumb's radii in pixels: 8 and 9 (1 and 1.1 cm).
inline FlatHand MakeFlatHand(int palm_stretch_px = 0, int finger_radius_px = 8,
                             int thumb_radius_px = 9) {
  FlatHand h;
  cv::Mat1b mask(480, 640, uchar(0));
  const cv::Point2f along(0, palm_stretch_px / 2.0f);
  cv::line(mask, h.palm - along, h.palm + along, 255, 2 * 36 + 1);
  // Fingers 2r px wide (by default 16: a 9 mm radius at 0.7 m is ~7.5 px),
  // rounded ends.
  const int xs[4] = {335, 312, 289,
                     266};  // index next to the thumb (right), then middle, ring, pinky
  const int tops[4] = {195, 182, 190, 210};
  const int r = finger_radius_px, rt = thumb_radius_px;
  for (int k = 0; k < 4; ++k) {
    cv::line(mask, {xs[k], 290}, {xs[k], tops[k]}, 255, 2 * r);
    cv::circle(mask, {xs[k], tops[k]}, r, 255, -1);
  }
  cv::line(mask, {335, 315}, {415, 285}, 255, 2 * rt);
  cv::circle(mask, {415, 285}, rt, 255, -1);
  // The forearm leaves through the bottom of the image.
  cv::rectangle(mask, {298, 325}, {342, 479}, 255, -1);
  h.z = cv::Mat1f(480, 640, 2.0f);
  h.z.setTo(static_cast<float>(h.depth), mask);
  h.index_tip = {335, static_cast<float>(195 - r)};
  h.thumb_tip = {415 + rt - 0.5f, 285 - 3};
  return h;
}

}  // namespace depthgrasp
