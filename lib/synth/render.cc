#include "synth/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "camera/back_projector.h"

namespace depthgrasp::synth {

View::View(const PinholeCamera& camera, const Rigid3d& world_from_cam)
    : camera_(camera),
      R_(world_from_cam.R),
      t_(world_from_cam.t),
      rays_(BackProjector(camera).rays()) {
  const int ts = 16;
  tile_cols_ = (camera.width + ts - 1) / ts;
  tile_rows_ = (camera.height + ts - 1) / ts;
  tile_bounds_.assign(
      static_cast<size_t>(tile_cols_ * tile_rows_),
      cv::Vec4f(std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                std::numeric_limits<float>::max(), -std::numeric_limits<float>::max()));
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      cv::Vec4f& b = tile_bounds_[static_cast<size_t>((v / ts) * tile_cols_ + u / ts)];
      const cv::Vec2f r = rays_(v, u);
      b[0] = std::min(b[0], r[0]);
      b[1] = std::max(b[1], r[0]);
      b[2] = std::min(b[2], r[1]);
      b[3] = std::max(b[3], r[1]);
    }
}

View::Tiles View::BuildTiles(const Scene& scene) const {
  Tiles tiles;
  tiles.cols = tile_cols_;
  tiles.rows = tile_rows_;
  tiles.shapes.assign(tile_bounds_.size(), {});
  const cv::Matx33d Rt = R_.t();
  for (size_t i = 0; i < scene.shapes.size(); ++i) {
    cv::Vec3d c;
    double r;
    const int id = static_cast<int>(i);
    if (!BoundingSphere(scene.shapes[i], &c, &r)) {
      for (auto& list : tiles.shapes) list.push_back(id);
      continue;
    }
    const cv::Vec3d cc = Rt * (c - t_);
    if (cc[2] + r <= 0) continue;  // behind the camera
    if (cc[2] - r <= 1e-3) {       // around the camera: may cover anything
      for (auto& list : tiles.shapes) list.push_back(id);
      continue;
    }
    // Normalised-coordinate box of the sphere's bounding cube (corners are extreme).
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (double sz : {-r, r}) {
      const double z = cc[2] + sz;
      for (double s : {-r, r}) {
        x0 = std::min(x0, (cc[0] + s) / z);
        x1 = std::max(x1, (cc[0] + s) / z);
        y0 = std::min(y0, (cc[1] + s) / z);
        y1 = std::max(y1, (cc[1] + s) / z);
      }
    }
    for (size_t k = 0; k < tile_bounds_.size(); ++k) {
      const cv::Vec4f& b = tile_bounds_[k];
      if (b[1] < x0 || b[0] > x1 || b[3] < y0 || b[2] > y1) continue;
      tiles.shapes[k].push_back(id);
    }
  }
  return tiles;
}

bool IntersectList(const Scene& scene, const std::vector<int>& candidates, const cv::Vec3d& o,
                   const cv::Vec3d& d, double t_min, double t_max, Hit* hit) {
  bool any = false;
  for (int id : candidates) {
    Hit h;
    if (Intersect(scene.shapes[static_cast<size_t>(id)], o, d, t_min, t_max, &h)) {
      t_max = h.t;
      h.shape = id;
      *hit = h;
      any = true;
    }
  }
  return any;
}

bool AnyHit(const Scene& scene, const std::vector<int>* candidates, const cv::Vec3d& o,
            const cv::Vec3d& d, double t_min, double t_max) {
  Hit h;
  if (!candidates) {
    for (const Shape& s : scene.shapes)
      if (Intersect(s, o, d, t_min, t_max, &h)) return true;
    return false;
  }
  for (int id : *candidates)
    if (Intersect(scene.shapes[static_cast<size_t>(id)], o, d, t_min, t_max, &h)) return true;
  return false;
}

HitImage RenderView(const Scene& scene, const View& view, const View::Tiles& tiles) {
  HitImage out;
  RenderView(scene, view, tiles, &out);
  return out;
}

void RenderView(const Scene& scene, const View& view, const View::Tiles& tiles, HitImage* hits) {
  const int w = view.camera().width, h = view.camera().height;
  HitImage& out = *hits;
  out.z.create(h, w);
  out.z.setTo(std::numeric_limits<float>::quiet_NaN());
  out.shape.create(h, w);
  out.shape.setTo(-1);
  out.normal.create(h, w);
  out.normal.setTo(cv::Vec3f(0, 0, 0));
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::vector<int>& list = tiles.At(u, v);
      if (list.empty()) continue;
      Hit hit;
      // With the ray's camera-frame z = 1, t is the camera-frame depth.
      if (!IntersectList(scene, list, view.origin(), view.Ray(u, v), 1e-6, 1e9, &hit)) continue;
      out.z(v, u) = static_cast<float>(hit.t);
      out.shape(v, u) = hit.shape;
      out.normal(v, u) =
          cv::Vec3f(static_cast<float>(hit.normal[0]), static_cast<float>(hit.normal[1]),
                    static_cast<float>(hit.normal[2]));
    }
}

}  // namespace depthgrasp::synth
