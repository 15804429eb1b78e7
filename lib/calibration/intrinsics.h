// Camera intrinsics and Brown-Conrady distortion from chessboard views, fitted
// with Ceres (automatic derivatives): one problem over the intrinsics and every
// view's board pose, an optional robust loss, and automatic rejection of views
// whose reprojection error is an outlier. Standard deviations of the
// intrinsics come from ceres::Covariance.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "camera/rigid3.h"

namespace depthgrasp::calibration {

struct BoardSpec {
  int cols = 8, rows = 6;  // inner corners
  double square_m = 0.04;
  std::vector<cv::Point3f> ObjectPoints() const;  // row-major, z = 0
  bool Check(std::string* error) const;
};

// Corners of a board in one image (row-major as the board's object points).
// Empty if no board is found. Found by OpenCV's sector-based detector (or the
// classic one), refined by cornerSubPix in a window sized to the squares.
std::vector<cv::Point2f> DetectChessboard(const cv::Mat& image, const BoardSpec& board);

struct View {
  std::string name;
  std::vector<cv::Point2f> corners;
};

struct IntrinsicsOptions {
  bool robust_loss = false;      // Huber loss (1 px) on the corner residuals
  bool fix_k3 = false;           // keep k3 at 0 (OpenCV's CALIB_FIX_K3)
  double outlier_mad = 4.0;      // reject views whose RMS exceeds median + this many MADs ...
  double outlier_min_px = 0.5;   // ... and this absolute floor
  double min_board_area = 0.01;  // a board under this share of the image is too small to use
  int max_iterations = 200;
};

struct ViewResult {
  std::string name;
  Rigid3d cam_from_board;
  double rms_px = 0;
  bool used = true;
  std::string rejected_because;
  // A board too small to constrain the intrinsics still has a pose: solved with
  // the fitted intrinsics, for the depth fits (the far views of a capture set).
  bool pose_only = false;
};

struct IntrinsicsResult {
  PinholeCamera camera;
  // Standard deviations of fx, fy, cx, cy, k1, k2, p1, p2, k3, and their
  // covariance (row-major 9x9, same order; k1, k2 and k3 are strongly correlated,
  // so a distortion error is judged by its Mahalanobis distance, not per term).
  std::array<double, 9> stddev{};
  std::array<double, 81> covariance{};
  double rms_px = 0;  // over the used views
  std::vector<ViewResult> views;
  std::string termination;  // Ceres' termination report
  int iterations = 0;
  nlohmann::json ToJson() const;
};

// Throws UsageError when the views cannot constrain a calibration (fewer than 3
// usable views, all views parallel), saying what to capture next.
IntrinsicsResult CalibrateIntrinsics(const std::vector<View>& views, const BoardSpec& board,
                                     cv::Size image_size, const IntrinsicsOptions& options = {});

// The Kinect's two cameras seeing the same boards (the IR camera, projector
// blocked, which is the depth camera; and the RGB camera): each camera's
// intrinsics from its own corners, then one Ceres problem over both cameras'
// intrinsics, the board poses in the depth camera and the RGB camera's pose.
struct StereoResult {
  IntrinsicsResult depth, rgb;  // after the joint fit; board poses in each camera's frame
  Rigid3d rgb_from_depth;
  std::array<double, 6> extrinsic_stddev{};  // rotation (rad, angle-axis), translation (m)
  int shared_views = 0;                      // views in both cameras that tie them together
  std::vector<std::string>
      inconsistent;   // views whose two boards disagree with the others' relative pose
  double rms_px = 0;  // joint fit, both cameras' corners
  nlohmann::json ToJson() const;
};

// `depth_views` and `rgb_views` hold the same views in the same order (empty
// corners where a camera found no board). Throws UsageError with fewer than 3
// views seen by both. Errors name the cameras `depth_name` and `rgb_name`.
StereoResult CalibrateStereo(const std::vector<View>& depth_views, cv::Size depth_size,
                             const std::vector<View>& rgb_views, cv::Size rgb_size,
                             const BoardSpec& board, const IntrinsicsOptions& options = {},
                             const std::string& depth_name = "depth camera",
                             const std::string& rgb_name = "RGB camera");

}  // namespace depthgrasp::calibration
