// Spatially varying disparity distortion (Herrera, Kannala and Heikkila,
// "Joint depth and color camera calibration with distortion correction", IEEE
// TPAMI 2012): the raw code d at pixel (u, v) is corrected to
//   d' = d + D(u, v) exp(alpha0 - alpha1 d)
// before the depth model turns it into metres. D is held on a coarse grid of
// nodes spanning the depth image and interpolated bilinearly between them, so
// that a fit cannot follow the noise of single pixels.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace depthgrasp {

struct DisparityDistortion {
  cv::Size image_size{640, 480};  // the depth image the grid spans
  cv::Size grid{17, 13};          // nodes across and down (at least 2 x 2)
  cv::Mat1d nodes;                // grid.height x grid.width, raw codes
  double alpha0 = 0.0;            // decay: exp(alpha0 - alpha1 d)
  double alpha1 = 0.0;            // per raw code

  // A zero distortion on the given grid.
  static DisparityDistortion Zero(cv::Size image_size, cv::Size grid);

  // The node grid's spacing in pixels and the bilinear weights of pixel (u, v):
  // nodes (i, j), (i, j+1), (i+1, j), (i+1, j+1) (row i, column j).
  struct Weights {
    int i = 0, j = 0;
    double w00 = 1, w01 = 0, w10 = 0, w11 = 0;
  };
  Weights WeightsAt(double u, double v) const;
  // D at a pixel (raw codes).
  double At(double u, double v) const;
  // D at every pixel of the image.
  cv::Mat1f Map() const;
  // exp(alpha0 - alpha1 d).
  double Decay(double raw) const;
  // The corrected code d'.
  double Correct(double raw, double u, double v) const { return raw + At(u, v) * Decay(raw); }

  // False with a message naming the field ("disparity_distortion.nodes: ...").
  bool Check(std::string* error) const;
};

// A FileStorage map {image_size, grid, alpha0, alpha1, nodes}.
void WriteDisparityDistortion(cv::FileStorage& fs, const DisparityDistortion& d);
// Throws DataError naming `file` and the field.
DisparityDistortion ReadDisparityDistortion(const cv::FileNode& node, const std::string& file);

// Herrera's published shape for tests and rendering: strongest at the image
// corners, `corner_codes` there at raw code `reference_code`, zero mean over the
// image, halving every `half_codes` raw codes further away.
DisparityDistortion HerreraLikeDistortion(cv::Size image_size, double corner_codes,
                                          double reference_code = 700.0, double half_codes = 250.0);

}  // namespace depthgrasp
