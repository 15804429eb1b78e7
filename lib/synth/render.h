// Ray casting of a Scene into a camera. Each view precomputes its pixels' rays
// (with the camera's distortion) and, per 16x16 tile, the shapes whose bounding
// spheres can reach it, so a frame costs a few shape tests per pixel.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "camera/rigid3.h"
#include "synth/geometry.h"

namespace depthgrasp::synth {

// A camera placed in the world: x_in_world = world_from_cam * x_in_cam.
class View {
 public:
  View(const PinholeCamera& camera, const Rigid3d& world_from_cam);

  const PinholeCamera& camera() const { return camera_; }
  const cv::Vec3d& origin() const { return t_; }
  const cv::Matx33d& rotation() const { return R_; }
  // World direction of pixel (u, v) whose camera-frame z component is 1.
  cv::Vec3d Ray(int u, int v) const {
    const cv::Vec2f r = rays_(v, u);
    return R_ * cv::Vec3d(r[0], r[1], 1.0);
  }
  // Undistorted normalised ray per pixel.
  const cv::Mat2f& rays() const { return rays_; }

  // Shapes that may be seen in each tile, for this scene.
  struct Tiles {
    int size = 16, cols = 0, rows = 0;
    std::vector<std::vector<int>> shapes;  // per tile, row-major
    const std::vector<int>& At(int u, int v) const {
      return shapes[static_cast<size_t>((v / size) * cols + u / size)];
    }
  };
  Tiles BuildTiles(const Scene& scene) const;

 private:
  PinholeCamera camera_;
  cv::Matx33d R_;
  cv::Vec3d t_;
  cv::Mat2f rays_;
  std::vector<cv::Vec4f> tile_bounds_;  // per tile: min/max of xn, yn
  int tile_cols_ = 0, tile_rows_ = 0;
};

// Per pixel: z in the camera frame (NaN = nothing), the shape hit and the unit
// normal (world frame, facing the camera).
struct HitImage {
  cv::Mat1f z;
  cv::Mat1i shape;
  cv::Mat3f normal;
};

HitImage RenderView(const Scene& scene, const View& view, const View::Tiles& tiles);
// The same into `out`, reusing its images when they already have the view's size.
void RenderView(const Scene& scene, const View& view, const View::Tiles& tiles, HitImage* out);

// Nearest hit along origin + t dir among `candidates`, t in (t_min, t_max).
bool IntersectList(const Scene& scene, const std::vector<int>& candidates, const cv::Vec3d& origin,
                   const cv::Vec3d& dir, double t_min, double t_max, Hit* hit);
// Whether any of `candidates` (every shape if null) meets the ray within
// (t_min, t_max): an occlusion test, which stops at the first hit.
bool AnyHit(const Scene& scene, const std::vector<int>* candidates, const cv::Vec3d& origin,
            const cv::Vec3d& dir, double t_min, double t_max);

}  // namespace depthgrasp::synth
