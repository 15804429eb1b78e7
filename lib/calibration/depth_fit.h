// The depth model from chessboard captures: in each view the board's plane is
// known from its pose, so every depth pixel on the board pairs its raw code
// with the true z of the plane along its ray. The tangent model (K, H, L, O) and
// the inverse-disparity model (c0, c1) are fitted to those pairs with Ceres.
#pragma once

#include <memory>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calibration/intrinsics.h"
#include "camera/back_projector.h"
#include "camera/depth_model.h"

namespace depthgrasp::calibration {

// Width of the distance bins the depth fits report their residuals in.
inline constexpr double kRmsBinWidthM = 0.25;

struct DepthSample {
  uint16_t raw;
  double z_m;  // the board plane's depth along this pixel's ray
};

// Samples from one view: pixels inside the board (one square in from its outer
// corners), with a depth reading. `cam_from_board` from the intrinsics fit.
std::vector<DepthSample> BoardDepthSamples(const cv::Mat1w& raw, const BackProjector& projector,
                                           const BoardSpec& board, const Rigid3d& cam_from_board);

struct DepthFit {
  std::unique_ptr<DepthModel> model;
  double rms_m = 0;
  int64_t samples = 0;
  std::vector<std::pair<double, double>>
      rms_by_distance;         // bin centre (m), RMS residual (m); kRmsBinWidthM bins
  std::vector<double> stddev;  // per parameter, in Parameters() order
  nlohmann::json ToJson() const;
};

// "inverse_disparity" or "tangent". Throws UsageError with too few samples.
DepthFit FitDepthModel(const std::vector<DepthSample>& samples, const std::string& type);

}  // namespace depthgrasp::calibration
