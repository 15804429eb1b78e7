#include "synth/scene.h"

#include <cmath>
#include <limits>
#include <random>

namespace depthgrasp::synth {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

double Scene::Intersect(const cv::Vec3d& d) const {
  double best = kInf;
  for (const Plane& p : planes) {
    const double denom = p.normal.dot(d);
    if (std::abs(denom) < 1e-12) continue;
    const double t = p.normal.dot(p.point) / denom;
    if (t > 0 && t < best) best = t;
  }
  for (const Sphere& s : spheres) {
    // |t d - c|^2 = r^2
    const double a = d.dot(d), b = -2 * d.dot(s.centre), c = s.centre.dot(s.centre) - s.radius_m * s.radius_m;
    const double disc = b * b - 4 * a * c;
    if (disc < 0) continue;
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    if (t > 0 && t < best) best = t;
  }
  for (const Box& box : boxes) {
    double t0 = -kInf, t1 = kInf;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      const double lo = box.centre[k] - box.half_extent_m[k], hi = box.centre[k] + box.half_extent_m[k];
      if (std::abs(d[k]) < 1e-15) {
        if (0 < lo || 0 > hi) miss = true;
        continue;
      }
      double a = lo / d[k], b = hi / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) miss = true;
    }
    if (!miss && t0 > 0 && t0 < best) best = t0;
  }
  return best;
}

double AxialNoiseSigma(double z_m) { return 0.0012 + 0.0019 * (z_m - 0.4) * (z_m - 0.4); }

cv::Mat1f RenderDepth(const Scene& scene, const BackProjector& projector) {
  const cv::Mat2f& rays = projector.rays();
  cv::Mat1f z(rays.size(), std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < rays.rows; ++v)
    for (int u = 0; u < rays.cols; ++u) {
      const cv::Vec2f r = rays(v, u);
      // With dir = (xn, yn, 1) the ray parameter is the z coordinate itself.
      const double t = scene.Intersect({r[0], r[1], 1.0});
      if (std::isfinite(t)) z(v, u) = static_cast<float>(t);
    }
  return z;
}

cv::Mat1w RenderRaw(const Scene& scene, const BackProjector& projector, const DepthTable& table,
                    const RenderOptions& options) {
  const cv::Mat1f z = RenderDepth(scene, projector);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  cv::Mat1w raw(z.size(), kRawNoDepth);
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const double zt = z(v, u);
      if (!std::isfinite(zt)) continue;
      const double zn = options.noise ? zt + AxialNoiseSigma(zt) * gauss(rng) : zt;
      raw(v, u) = table.MetresToRaw(zn);
    }
  return raw;
}

}  // namespace depthgrasp::synth
