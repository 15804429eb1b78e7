// The RGB capture layout (Herrera, Kannala and Heikkila, TPAMI 2012): the RGB
// camera sees the chessboard's corners, the depth camera only the flat panel
// the board is printed on. Each view's board plane, known in the RGB frame from
// the board's pose, must hold the depth pixels of the panel once they are
// back-projected through the depth camera's intrinsics and depth model and
// moved into the RGB frame: one Ceres problem over the depth intrinsics
// (fx, fy, cx, cy), the depth-to-RGB rotation and translation, and the
// inverse-disparity depth model (c0, c1). The panel's pixels are found by
// projecting the board through the current estimate, twice refined.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calibration/depth_fit.h"
#include "calibration/intrinsics.h"
#include "camera/calibration.h"

namespace depthgrasp::calibration {

struct PlaneView {
  std::string name;
  cv::Mat1w raw;           // the depth image's raw codes
  Rigid3d rgb_from_board;  // from the RGB intrinsics fit
};

struct PlaneFitOptions {
  // Where the search starts: a nominal Kinect (the depth camera's size is the raw
  // images'). The depth camera's lens distortion is taken from it and kept: planes
  // constrain the focal lengths and principal point, not a radial profile.
  Calibration initial;
};

struct PlaneFit {
  PinholeCamera depth_camera;
  Rigid3d depth_from_rgb;
  double c0_per_m = 0, c1_per_m = 0;
  // Standard deviations: fx fy cx cy (px), rotation (rad, angle-axis), translation (m), c0 c1.
  std::vector<double> stddev;
  double rms_m = 0;  // plane distances of the used samples
  int64_t samples = 0;
  std::vector<std::pair<std::string, double>> view_rms_m;  // per view
  std::vector<std::pair<double, double>>
      rms_by_distance;  // bin centre (m), RMS (m); kRmsBinWidthM bins
  nlohmann::json ToJson() const;
};

// Throws UsageError with fewer than 3 views that show the panel in depth.
PlaneFit FitDepthFromPlanes(const std::vector<PlaneView>& views, const BoardSpec& board,
                            const PlaneFitOptions& options);

}  // namespace depthgrasp::calibration
