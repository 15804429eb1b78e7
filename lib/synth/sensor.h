// The Kinect v1 sensor model. Depth: the scene is ray cast from the IR camera;
// points the projector (baseline_m along +x) cannot see are shadowed and read
// 2047; edges jitter laterally; axial noise follows Nguyen, Izadi and Lovell
// (2012), sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) theta^2 /
// (pi/2 - theta)^2 m; grazing surfaces and ranges beyond min/max drop out; z is
// quantised to the calibration depth model's raw codes (1/8-pixel disparity
// steps for the kinect-synth preset). Optionally the axial noise is spatially
// correlated and nearer surfaces widen at depth edges (SensorOptions). IR
// (projector blocked) and RGB images come from the same scene through the
// calibration's cameras.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>

#include <opencv2/core.hpp>

#include "camera/calibration.h"
#include "synth/render.h"

namespace depthgrasp::synth {

struct SensorOptions {
  double baseline_m = kKinectBaselineM;  // projector position along +x of the IR camera
  bool noise = true;                     // axial + lateral noise and random dropouts
  double min_range_m = 0.5;              // nothing closer is measured
  double max_range_m = 4.0;              // dropouts ramp from here ...
  double far_dropout_span_m = 1.0;       // ... to certain loss this much further
  double grazing_start_deg = 75.0;       // dropout probability 0 here ...
  double grazing_end_deg = 88.0;         // ... and 1 here (angle to the surface normal)
  double lateral_sigma_px = 0.8;         // Nguyen's lateral noise at normal incidence
  double edge_threshold_rel = 0.03;      // neighbour depth step that makes a pixel an edge
  double shadow_tolerance_m = 0.002;     // occluder must be this much in front to shadow
  int image_supersampling = 3;           // IR/RGB rays per pixel side (anti-aliased edges)
  // The sensor's block matching, which these two model, shares one window's
  // error among its pixels and carries a nearer surface's disparity over the
  // edge onto the farther one. Both are off by default.
  double noise_correlation_px = 0;  // axial noise smoothed over a Gaussian of this sigma
                                    // (its per-pixel sigma kept); 0 = independent pixels
  int edge_dilation_px = 0;         // nearer surfaces grow by this many pixels over
                                    // farther ones and over pixels that see nothing

  bool Check(std::string* error) const;
};

// Axial noise standard deviation (metres) at depth z and incidence angle theta
// (radians; the angle term is held at its 80-degree value beyond).
double AxialNoiseSigma(double z_m, double theta_rad = 0.0);

struct DepthRender {
  cv::Mat1w raw;      // 11-bit codes as the sensor records them
  cv::Mat1f ideal_z;  // noise-free z of the surface seen at each pixel (NaN = nothing)
  cv::Mat1b shadow;   // 255 where the projector cannot see the point
  cv::Mat1i shape;    // shape seen at each pixel (-1 = nothing)
};

class KinectSensor {
 public:
  KinectSensor(const Calibration& calibration, const SensorOptions& options);

  // One depth frame; `seed` fixes every random draw of the frame.
  DepthRender RenderDepth(const Scene& scene, uint64_t seed) const;
  // IR image with the projector blocked, lit from the camera, auto-exposed (8-bit).
  cv::Mat1b RenderIr(const Scene& scene, uint64_t seed) const;
  // RGB image through the calibration's RGB camera (requires one).
  cv::Mat3b RenderRgb(const Scene& scene, uint64_t seed) const;

  const Calibration& calibration() const { return calib_; }
  const DepthTable& table() const { return table_; }
  const SensorOptions& options() const { return options_; }
  const View& depth_view() const { return depth_view_; }
  // The raw code the sensor reports for depth z at pixel (u, v), through the
  // calibration's disparity distortion when it has one (2047 out of range).
  uint16_t RawCode(double z_m, int u, int v) const;

 private:
  cv::Mat3f RenderShaded(const Scene& scene, const View& fine_view, const PinholeCamera& camera,
                         bool colour) const;
  // Supersampled views for IR and RGB images, built on first use (undistorting
  // millions of rays costs seconds).
  const View& IrView() const;
  const View& RgbView() const;

  Calibration calib_;
  SensorOptions options_;
  DepthTable table_;
  View depth_view_;
  View projector_view_;
  mutable std::once_flag ir_once_, rgb_once_;
  mutable std::unique_ptr<View> ir_view_, rgb_view_;
};

}  // namespace depthgrasp::synth
