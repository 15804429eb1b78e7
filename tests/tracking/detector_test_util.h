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
// than wide, a disc stretched along the hand's axis (a stadium).
inline FlatHand MakeFlatHand(int palm_stretch_px = 0) {
  FlatHand h;
  cv::Mat1b mask(480, 640, uchar(0));
  const cv::Point2f along(0, palm_stretch_px / 2.0f);
  cv::line(mask, h.palm - along, h.palm + along, 255, 2 * 36 + 1);
  // Fingers 16 px wide (a 9 mm radius at 0.7 m is ~7.5 px), rounded ends.
  const int xs[4] = {335, 312, 289,
                     266};  // index next to the thumb (right), then middle, ring, pinky
  const int tops[4] = {195, 182, 190, 210};
  for (int k = 0; k < 4; ++k) {
    cv::line(mask, {xs[k], 290}, {xs[k], tops[k]}, 255, 16);
    cv::circle(mask, {xs[k], tops[k]}, 8, 255, -1);
  }
  cv::line(mask, {335, 315}, {415, 285}, 255, 18);
  cv::circle(mask, {415, 285}, 9, 255, -1);
  // The forearm leaves through the bottom of the image.
  cv::rectangle(mask, {298, 325}, {342, 479}, 255, -1);
  h.z = cv::Mat1f(480, 640, 2.0f);
  h.z.setTo(static_cast<float>(h.depth), mask);
  h.index_tip = {335, 195 - 8};
  h.thumb_tip = {415 + 8.5f, 285 - 3};
  return h;
}

}  // namespace depthgrasp
