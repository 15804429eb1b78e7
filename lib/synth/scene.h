// Ray-cast scenes of simple solids, rendered to the 11-bit raw codes a Kinect v1
// would record through a calibration (intrinsics, distortion, depth model).
// Coordinates are in the depth camera frame: x right, y down, z forward, metres.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/back_projector.h"
#include "camera/calibration.h"

namespace depthgrasp::synth {

struct Plane {
  cv::Vec3d point, normal;  // any point on the plane and its unit normal
};
struct Sphere {
  cv::Vec3d centre;
  double radius_m = 0.1;
};
struct Box {  // axis-aligned
  cv::Vec3d centre, half_extent_m;
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  // Distance along a ray from the camera centre with direction `dir` (not
  // necessarily unit) to the nearest surface, in units of `dir`; +inf if none.
  double Intersect(const cv::Vec3d& dir) const;
};

// Axial noise of Kinect v1 at normal incidence, Nguyen, Izadi and Lovell (2012):
// sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 metres.
double AxialNoiseSigma(double z_m);

struct RenderOptions {
  bool noise = true;  // Gaussian axial noise (NaN-free, seeded)
  uint64_t seed = 1;
};

// Metric z per pixel (NaN where nothing is hit).
cv::Mat1f RenderDepth(const Scene& scene, const BackProjector& projector);
// Raw codes: z (plus noise) quantised through the depth model's table; 2047 where
// nothing is hit or z is outside the model's range.
cv::Mat1w RenderRaw(const Scene& scene, const BackProjector& projector, const DepthTable& table,
                    const RenderOptions& options);

}  // namespace depthgrasp::synth
