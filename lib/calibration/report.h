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
  std::vector<std::string> notes;       // plain-words warnings and findings
  // Every view's corners and reprojection residuals in the calibrated camera:
  // {camera, width, height, views: [{name, used, pose_only, corners, residuals}]}.
  nlohmann::json coverage;
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// Per-view RMS bars, the fitted parameters with their standard deviations and,
// when a depth model was fitted, its residual against distance: the figure
// drawn with OpenCV alone, where matplotlib is missing.
cv::Mat3b DrawCalibrationReport(const CalibrateReport& report);

// Corners and residuals of every view with a board (for `coverage`), and the
// plain-words warnings they and the depth fit call for: too few views, image
// edges where no corner was seen, depths the views do not cover.
nlohmann::json CoverageJson(const std::vector<calibration::View>& views,
                            const calibration::IntrinsicsResult& result,
                            const calibration::BoardSpec& board, const std::string& camera);
std::vector<std::string> CaptureWarnings(const CalibrateReport& report);

}  // namespace depthgrasp
