// A sensor calibration: depth (IR) camera, optional RGB camera, the rigid
// transform between them and the depth model, stored as OpenCV FileStorage YAML
// (readable by cv::FileStorage in any language). Lengths in metres.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "camera/depth_model.h"
#include "camera/pinhole.h"

namespace depthgrasp {

struct Calibration {
  PinholeCamera depth_camera;
  std::optional<PinholeCamera> rgb_camera;
  // p_in_depth = depth_from_rgb_R * p_in_rgb + depth_from_rgb_t (metres).
  cv::Matx33d depth_from_rgb_R = cv::Matx33d::eye();
  cv::Vec3d depth_from_rgb_t{0, 0, 0};
  std::shared_ptr<const DepthModel> depth_model;
  // Free-form provenance: source, created, software, notes.
  std::map<std::string, std::string> provenance;

  // The inverse transform, for projecting depth points into the RGB camera.
  cv::Matx33d rgb_from_depth_R() const { return depth_from_rgb_R.t(); }
  cv::Vec3d rgb_from_depth_t() const { return -(depth_from_rgb_R.t() * depth_from_rgb_t); }

  // False with a message naming the field.
  bool Check(std::string* error) const;
};

// Throws DataError "<file>: <field>: <problem>" for a missing field, a non-finite
// value, a non-rotation matrix, or an invalid depth model.
Calibration ReadCalibration(const std::filesystem::path& path);
void WriteCalibration(const std::filesystem::path& path, const Calibration& calibration);

// Built-in presets, also shipped as files in calibration/:
// "paper" (the source paper's depth intrinsics and tangent model),
// "rgbdemo" (Nicolas Burrus' RGBDemo Kinect v1 calibration) and "kinect-synth"
// (RGBDemo's cameras with an inverse-disparity model whose raw code is exactly
// 1/8 px of disparity over a 7.5 cm baseline: the synthetic sensor's default).
Calibration PresetCalibration(const std::string& name);
// A calibration file path, or "preset:NAME".
Calibration LoadCalibration(const std::string& spec);

}  // namespace depthgrasp
