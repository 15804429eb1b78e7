// One frame on its way through the tracker, the overlay and the
// applications: its raw data and clock (RawFrame), and its depth in metres
// through the calibration's one table, computed the first time a step asks
// for it and then shared by every later one.
#pragma once

#include <opencv2/core.hpp>

#include "camera/depth_model.h"
#include "core/frame.h"

namespace depthgrasp {

class DepthFrame {
 public:
  // Both are referenced, not copied: they outlive the frame's way through.
  DepthFrame(const RawFrame& raw, const DepthTable& table) : raw_(raw), table_(table) {}
  DepthFrame(const DepthFrame&) = delete;
  DepthFrame& operator=(const DepthFrame&) = delete;

  const RawFrame& raw() const { return raw_; }
  const DepthTable& table() const { return table_; }
  // Metric z (NaN = no depth), computed once. The matrix's data is its own:
  // a step may keep it (cv::Mat shares it) but must not write it.
  const cv::Mat1f& depth() const;

 private:
  const RawFrame& raw_;
  const DepthTable& table_;
  mutable cv::Mat1f z_;
};

}  // namespace depthgrasp
