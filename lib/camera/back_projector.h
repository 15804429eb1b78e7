// Back-projection of depth images to organized XYZ clouds in the depth camera
// frame (metres): x = xn z, y = yn z, where (xn, yn) is the undistorted
// normalised ray of the pixel, precomputed once for the whole grid. Without
// distortion this is x = (u - cx) z / fx, y = (v - cy) z / fy.
#pragma once

#include <opencv2/core.hpp>

#include "camera/depth_model.h"
#include "camera/pinhole.h"
#include "core/frame.h"

namespace depthgrasp {

class BackProjector {
 public:
  explicit BackProjector(const PinholeCamera& camera);

  // Raw 11-bit codes through `table`; NaN points where there is no depth.
  void RawToXyz(const cv::Mat1w& raw, const DepthTable& table, cv::Mat3f* xyz) const;
  // Metric z (metres, NaN or 0 = no depth).
  void DepthToXyz(const cv::Mat1f& z_m, cv::Mat3f* xyz) const;
  // Raw codes to metric z.
  static void RawToDepth(const cv::Mat1w& raw, const DepthTable& table, cv::Mat1f* z_m);
  // A frame of either encoding to metric z.
  static void FrameToDepth(const RawFrame& frame, const DepthTable& table, cv::Mat1f* z_m);

  const PinholeCamera& camera() const { return camera_; }
  // Interleaved (xn, yn) per pixel.
  const cv::Mat2f& rays() const { return rays_; }

 private:
  PinholeCamera camera_;
  cv::Mat2f rays_;
  // (xn, yn, 1) per pixel, so that a point is its ray scaled by z: the hot loop is
  // then one table load and three multiplies per pixel with plain SIMD stores.
  cv::Mat3f rays3_;
};

}  // namespace depthgrasp
