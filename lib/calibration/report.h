// What `calibrate` found, as a summary and as a figure a person can read.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calibration/intrinsics.h"

namespace depthgrasp {

struct CalibrateReport {
  std::string layout = "ir";  // ir, rgb or images, as calibrated
  calibration::IntrinsicsResult
      intrinsics;  // the depth camera (ir layout), the RGB camera (rgb) or the camera (images)
  std::optional<calibration::StereoResult>
      stereo;  // ir layout with RGB images beside: both cameras and their pose
  std::optional<nlohmann::json> depth;  // the depth model fit (ir) or the plane fit (rgb)
  std::vector<std::string> no_board;    // views where no board was found
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// Per-view RMS bars, the fitted parameters with their standard deviations and,
// when a depth model was fitted, its residual against distance.
cv::Mat3b DrawCalibrationReport(const CalibrateReport& report);

}  // namespace depthgrasp
