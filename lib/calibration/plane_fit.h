// The RGB capture layout (Herrera, Kannala and Heikkila, TPAMI 2012): the RGB
// camera sees the chessboard's corners, the depth camera only the flat panel
// the board is printed on. Each view's board plane, known in the RGB frame from
// the board's pose, must hold the depth pixels of the panel once they are
// back-projected through the depth camera's intrinsics and depth model and
// moved into the RGB frame: one Ceres problem over the depth intrinsics
// (fx, fy, cx, cy), the depth-to-RGB rotation and translation, and the
// inverse-disparity depth model (c0, c1). The panel's pixels are found by
// projecting the board through the current estimate, twice refined.
//
// The same problem also fits Herrera's spatially varying disparity distortion
// (camera/disparity_distortion.h): D on a coarse grid, regularised by second
// differences and held to zero mean and zero tilt (a constant or a ramp in D is
// what c0 and the extrinsics already express), and its decay alpha1. Views of a
// flat wall in depth alone (no board in RGB) add their pixels with a plane of
// their own as free parameters: they constrain D at distances the boards lack.
// Whether D is kept is decided on views held out of the fit: a distortion that
// lowers the training residual but not the held-out one is overfitting.
#pragma once

#include <memory>
#include <optional>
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
  cv::Mat1w raw;  // the depth image's raw codes
  // From the RGB intrinsics fit; none for a depth-only view of a flat surface
  // that fills the image (its plane is fitted with the rest).
  std::optional<Rigid3d> rgb_from_board;
};

struct PlaneFitOptions {
  // Where the search starts: a nominal Kinect (the depth camera's size is the raw
  // images'). The depth camera's lens distortion is taken from it and kept: planes
  // constrain the focal lengths and principal point, not a radial profile.
  Calibration initial;
  // "auto": fit D and keep it when it lowers the held-out residual; "on": keep it
  // regardless; "off": no distortion (the model alone).
  std::string disparity_distortion = "auto";
  cv::Size distortion_grid{17, 13};  // D's nodes across and down the depth image
  int holdout_every = 3;             // every n-th view is held out for validation
  // A prior on the depth camera's fx, fy, cx, cy (scaled to the depth images'
  // size), each with this standard deviation: fused with what the planes say.
  std::optional<PinholeCamera> depth_prior;
  double depth_prior_sigma_px = 10.0;
};

// Residuals of one evaluation (training or held-out views).
struct PlaneResiduals {
  double rms_m = 0;
  int64_t samples = 0;
  std::vector<std::pair<double, double>> rms_by_distance;  // bin centre (m), RMS (m)
  nlohmann::json ToJson() const;
};

struct PlaneFit {
  PinholeCamera depth_camera;
  Rigid3d depth_from_rgb;
  double c0_per_m = 0, c1_per_m = 0;
  // Standard deviations, view-robust (a view's pixels share its board pose's
  // error, so a view counts once): fx fy cx cy (px), rotation (rad,
  // angle-axis), translation (m), c0 c1, and alpha1 with a distortion.
  std::vector<double> stddev;
  // fx fy cx cy as if every pixel's error were independent (smaller; for comparison).
  std::vector<double> stddev_pixels_independent;
  bool intrinsics_from_prior = false;  // fx fy cx cy fused with PlaneFitOptions::depth_prior
  double rms_m = 0;                    // plane distances of the used samples
  int64_t samples = 0;
  std::vector<std::pair<std::string, double>> view_rms_m;  // per view
  std::vector<std::pair<double, double>>
      rms_by_distance;                            // bin centre (m), RMS (m); kRmsBinWidthM bins
  std::optional<DisparityDistortion> distortion;  // when fitted and kept
  std::vector<std::string> depth_only_views;      // used with planes of their own
  std::vector<std::string> notes;                 // views left out and why; the verdict on D
  // Held-out validation: the views, and the residuals without and with D on
  // the training and held-out views; empty when too few views to hold any out.
  nlohmann::json validation;
  nlohmann::json ToJson() const;
};

// Throws UsageError with fewer than 3 views that show the panel in depth.
PlaneFit FitDepthFromPlanes(const std::vector<PlaneView>& views, const BoardSpec& board,
                            const PlaneFitOptions& options);

}  // namespace depthgrasp::calibration
