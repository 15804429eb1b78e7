// Pinhole camera with Brown-Conrady distortion (k1, k2, p1, p2, k3), OpenCV's
// convention. Pixel coordinates have (0, 0) at the centre of the top-left pixel.
#pragma once

#include <array>
#include <string>

#include <opencv2/core.hpp>

namespace depthgrasp {

struct PinholeCamera {
  int width = 640;                     // pixels
  int height = 480;                    // pixels
  double fx = 0, fy = 0;               // focal lengths, pixels
  double cx = 0, cy = 0;               // principal point, pixels
  std::array<double, 5> distortion{};  // k1, k2, p1, p2, k3

  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  cv::Mat DistortionMat() const;  // 1x5 CV_64F
  bool HasDistortion() const;

  // Camera-frame point (metres) to distorted pixel.
  cv::Point2d Project(const cv::Point3d& p_in_cam) const;
  // Distorted pixel to normalised undistorted coordinates (x/z, y/z).
  cv::Point2d Unproject(const cv::Point2d& pixel) const;

  // False with "<prefix>.fx = -1: must be > 0" style messages.
  bool Check(const std::string& prefix, std::string* error) const;
};

// The same camera for an image of another size (e.g. RGB at 1280x1024 vs 640x480).
PinholeCamera ScaledTo(const PinholeCamera& camera, int width, int height);

}  // namespace depthgrasp
