// `depthgrasp calibrate`: a sensor calibration from chessboard captures.
//   layout ir:     NNNN-ir.png (projector blocked) + NNNN-d.pgm per view: the depth
//                  camera's intrinsics and distortion from the IR corners, then the
//                  depth model from the board planes against the raw depth. With
//                  NNNN-c1.png|jpg beside them, the RGB camera and the depth-to-RGB
//                  pose too, jointly with the depth camera from both cameras' corners.
//   layout images: a folder of images of one camera: its intrinsics only.
//   layout rgb:    NNNN-c1.png|jpg (RGB) + NNNN-d.pgm per view: the RGB camera's
//                  intrinsics from the corners, then the depth camera's
//                  intrinsics, the depth-to-RGB pose and the depth model jointly
//                  from the panel planes (Herrera et al. 2012), starting from
//                  `initial` (a nominal Kinect); with Herrera's spatially
//                  varying disparity distortion, also constrained by depth-only
//                  views (NNNN-d.pgm without an RGB image: a flat wall filling
//                  the view).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "calibration/depth_fit.h"
#include "calibration/intrinsics.h"
#include "calibration/report.h"

namespace depthgrasp {

struct CalibrateOptions {
  std::filesystem::path captures;  // folder of views
  std::string layout = "ir";       // ir | images
  calibration::BoardSpec board;
  std::filesystem::path output;                   // calibration YAML (ir) or camera YAML (images)
  std::string depth_model = "inverse_disparity";  // inverse_disparity | tangent (ir layout)
  std::string initial = "preset:rgbdemo";  // rgb layout: where the depth camera's search starts
  // rgb layout: Herrera's disparity distortion, auto (kept when it lowers the
  // held-out residual) | on | off.
  std::string disparity_distortion = "auto";
  // rgb layout: a prior on the depth intrinsics (a calibration or preset:NAME;
  // empty: none), each of fx fy cx cy with this standard deviation.
  std::string depth_prior;
  double depth_prior_sigma_px = 10.0;
  calibration::IntrinsicsOptions intrinsics;
  bool overwrite = false;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Writes `output` and, beside it, <output stem>_report.json and _report.png.
CalibrateReport RunCalibrate(const CalibrateOptions& options);

}  // namespace depthgrasp
