#include "synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/frame.h"

namespace depthgrasp::synth {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

PinholeCamera ProjectorCamera(const PinholeCamera& depth) {
  // An ideal pinhole with the IR camera's focal length and a wider field, so that
  // every point the camera sees is inside the projector's image.
  PinholeCamera p;
  p.width = depth.width + 320;
  p.height = depth.height + 240;
  p.fx = depth.fx;
  p.fy = depth.fy;
  p.cx = (p.width - 1) / 2.0;
  p.cy = (p.height - 1) / 2.0;
  return p;
}

double Clamp01(double x) { return std::min(1.0, std::max(0.0, x)); }

// `steps` times over: each pixel whose 4-neighbour is nearer by more than
// `edge_rel` of its depth, or that sees nothing beside a pixel that does,
// takes the nearest such neighbour's surface (depth, shadow, normal).
void DilateNearer(int steps, double edge_rel, cv::Mat1f* z, cv::Mat1b* shadow, cv::Mat3f* normal) {
  const int w = z->cols, h = z->rows;
  for (int step = 0; step < steps; ++step) {
    const cv::Mat1f z0 = z->clone();
    const cv::Mat1b s0 = shadow->clone();
    const cv::Mat3f n0 = normal->clone();
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const float here = z0(v, u);
        float best = std::isnan(here) ? std::numeric_limits<float>::infinity()
                                      : static_cast<float>(here * (1 - edge_rel));
        int bu = u, bv = v;
        const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
        for (int k = 0; k < 4; ++k) {
          const int x = u + du[k], y = v + dv[k];
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          const float n = z0(y, x);
          if (!std::isnan(n) && n < best) best = n, bu = x, bv = y;
        }
        if (bu == u && bv == v) continue;
        (*z)(v, u) = best;
        (*shadow)(v, u) = s0(bv, bu);
        (*normal)(v, u) = n0(bv, bu);
      }
  }
}

// An h x w field of unit-variance Gaussian noise correlated between pixels:
// white noise (from `gauss`, a unit normal, and `rng`) smoothed over a
// Gaussian of `sigma_px`.
cv::Mat1f CorrelatedUnitNoise(int h, int w, double sigma_px,
                              std::normal_distribution<double>* gauss, std::mt19937_64* rng) {
  cv::Mat1f noise(h, w);
  for (float& x : noise) x = static_cast<float>((*gauss)(*rng));
  const int size = 2 * static_cast<int>(std::ceil(3 * sigma_px)) + 1;
  const cv::Mat k = cv::getGaussianKernel(size, sigma_px, CV_64F);
  cv::sepFilter2D(noise, noise, -1, k, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  // Smoothed by the separable kernel k k^T, unit white noise has variance
  // sum(k^2)^2: its sigma is the 1D kernel's sum of squares.
  noise *= 1.0 / cv::norm(k, cv::NORM_L2SQR);
  return noise;
}

}  // namespace

bool SensorOptions::Check(std::string* error) const {
  return OptionCheck("sensor", error)
      .Gt("min_range_m", min_range_m, 0.0)
      .That(max_range_m > min_range_m, "max_range_m", max_range_m, "must be > min_range_m")
      .Gt("far_dropout_span_m", far_dropout_span_m, 0.0)
      .That(grazing_end_deg > grazing_start_deg, "grazing_end_deg", grazing_end_deg,
            "must be > grazing_start_deg")
      .Ge("image_supersampling", image_supersampling, 1)
      .Ge("noise_correlation_px", noise_correlation_px, 0.0)
      .That(noise_correlation_px <= 20, "noise_correlation_px", noise_correlation_px,
            "must be at most 20")
      .Ge("edge_dilation_px", edge_dilation_px, 0)
      .That(edge_dilation_px <= 5, "edge_dilation_px", edge_dilation_px, "must be at most 5")
      .ok();
}

double AxialNoiseSigma(double z, double theta) {
  // Nguyen et al. measured up to about 80 degrees; the angle term is held there
  // beyond, where it would otherwise diverge (surfaces that steep mostly drop out).
  const double t = std::min(theta, 80.0 * M_PI / 180.0);
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) +
         0.0001 / std::sqrt(z) * t * t / ((M_PI_2 - t) * (M_PI_2 - t));
}

KinectSensor::KinectSensor(const Calibration& calibration, const SensorOptions& options)
    : calib_(calibration),
      options_(options),
      table_(*calibration.depth_model),
      depth_view_(calibration.depth_camera, Rigid3d()),
      projector_view_(ProjectorCamera(calibration.depth_camera),
                      Rigid3d{cv::Matx33d::eye(), {options.baseline_m, 0, 0}}) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
}

DepthRender KinectSensor::RenderDepth(const Scene& scene, uint64_t seed) const {
  const View::Tiles tiles = depth_view_.BuildTiles(scene);
  const HitImage hits = RenderView(scene, depth_view_, tiles);
  const int w = hits.z.cols, h = hits.z.rows;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);

  // Projector visibility of each camera pixel's point.
  const View::Tiles ptiles = projector_view_.BuildTiles(scene);
  const PinholeCamera& pc = projector_view_.camera();
  const cv::Vec3d proj = projector_view_.origin();
  cv::Mat1b shadow(h, w, uchar(0));
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = hits.z(v, u);
      if (std::isnan(z)) continue;
      const cv::Vec3d p = depth_view_.Ray(u, v) * static_cast<double>(z);
      const cv::Vec3d pp = p - proj;
      if (pp[2] <= 1e-6) {
        shadow(v, u) = 255;
        continue;
      }
      const int pu = static_cast<int>(std::lround(pc.fx * pp[0] / pp[2] + pc.cx));
      const int pv = static_cast<int>(std::lround(pc.fy * pp[1] / pp[2] + pc.cy));
      const cv::Vec3d dir = pp / pp[2];
      const double t_max = pp[2] - options_.shadow_tolerance_m;
      const bool in_view = pu >= 0 && pv >= 0 && pu < pc.width && pv < pc.height;
      if (AnyHit(scene, in_view ? &ptiles.At(pu, pv) : nullptr, proj, dir, 1e-6, t_max))
        shadow(v, u) = 255;
    }

  DepthRender out;
  out.ideal_z = hits.z.clone();
  out.shape = hits.shape.clone();
  out.shadow = shadow;
  out.raw = cv::Mat1w(h, w, kRawNoDepth);

  // Lateral noise: pixels at depth edges take the surface of a nearby pixel.
  cv::Mat1f z = hits.z.clone();
  cv::Mat1b shadow_seen = shadow.clone();
  cv::Mat3f normal = hits.normal.clone();
  if (options_.noise && options_.lateral_sigma_px > 0) {
    auto edge = [&](int u, int v) {
      const float c = hits.z(v, u);
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int x = u + du[k], y = v + dv[k];
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        const float n = hits.z(y, x);
        if (std::isnan(c) != std::isnan(n)) return true;
        if (!std::isnan(c) && std::abs(n - c) > options_.edge_threshold_rel * c) return true;
      }
      return false;
    };
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (!edge(u, v)) continue;
        const int x = std::clamp(
            u + static_cast<int>(std::lround(options_.lateral_sigma_px * gauss(rng))), 0, w - 1);
        const int y = std::clamp(
            v + static_cast<int>(std::lround(options_.lateral_sigma_px * gauss(rng))), 0, h - 1);
        z(v, u) = hits.z(y, x);
        shadow_seen(v, u) = shadow(y, x);
        normal(v, u) = hits.normal(y, x);
      }
  }

  if (options_.edge_dilation_px > 0)
    DilateNearer(options_.edge_dilation_px, options_.edge_threshold_rel, &z, &shadow_seen, &normal);
  // Unit Gaussian noise per pixel: independent (drawn as it is used), or
  // correlated between pixels.
  const cv::Mat1f correlated =
      options_.noise && options_.noise_correlation_px > 0
          ? CorrelatedUnitNoise(h, w, options_.noise_correlation_px, &gauss, &rng)
          : cv::Mat1f();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double zt = z(v, u);
      if (std::isnan(zt) || shadow_seen(v, u)) continue;
      const cv::Vec3d ray = depth_view_.Ray(u, v);
      const cv::Vec3f nf = normal(v, u);
      const double cos_t = std::abs(ray.dot(cv::Vec3d(nf[0], nf[1], nf[2]))) / cv::norm(ray);
      const double theta = std::acos(std::min(1.0, cos_t));
      if (zt < options_.min_range_m) continue;
      double drop = Clamp01((theta * 180 / M_PI - options_.grazing_start_deg) /
                            (options_.grazing_end_deg - options_.grazing_start_deg));
      drop = std::max(drop, Clamp01((zt - options_.max_range_m) / options_.far_dropout_span_m));
      double zn = zt;
      if (options_.noise) {
        if (drop > 0 && uniform(rng) < drop) continue;
        zn += AxialNoiseSigma(zt, theta) * (correlated.empty() ? gauss(rng) : correlated(v, u));
      } else if (drop >= 1.0) {
        continue;
      }
      out.raw(v, u) = RawCode(zn, u, v);
    }
  return out;
}

uint16_t KinectSensor::RawCode(double z_m, int u, int v) const {
  const uint16_t c = table_.MetresToRaw(z_m);
  const DisparityDistortion* dd = calib_.disparity_distortion.get();
  if (!dd || c == kRawNoDepth) return c;
  // The code z would have without distortion, as a fraction between the two
  // codes whose inverse depths bracket it; then the code the sensor reports,
  // which the distortion moves by D(u, v) exp(alpha0 - alpha1 d): d = d' - D e(d),
  // solved by fixed-point iteration.
  const int lo = table_.first_valid(), hi = table_.last_valid();
  const double w = 1.0 / z_m, wc = 1.0 / table_[c];
  const int n = std::clamp(
      (w - wc) * (1.0 / table_[std::min<int>(c + 1, hi)] - wc) > 0 ? c + 1 : c - 1, lo, hi);
  const double wn = 1.0 / table_[static_cast<uint16_t>(n)];
  const double ideal = n == c || wn == wc ? c : c + (w - wc) / (wn - wc) * (n - c);
  const double d_uv = dd->At(u, v);
  double d = ideal;
  for (int k = 0; k < 4; ++k) d = ideal - d_uv * dd->Decay(d);
  const long code = std::lround(d);
  return code < lo || code > hi ? kRawNoDepth : static_cast<uint16_t>(code);
}

const View& KinectSensor::IrView() const {
  std::call_once(ir_once_, [&] {
    const int s = options_.image_supersampling;
    const PinholeCamera& c = calib_.depth_camera;
    ir_view_ = std::make_unique<View>(ScaledTo(c, c.width * s, c.height * s), Rigid3d());
  });
  return *ir_view_;
}

const View& KinectSensor::RgbView() const {
  std::call_once(rgb_once_, [&] {
    const int s = options_.image_supersampling;
    const PinholeCamera& c = *calib_.rgb_camera;
    rgb_view_ =
        std::make_unique<View>(ScaledTo(c, c.width * s, c.height * s), calib_.depth_from_rgb);
  });
  return *rgb_view_;
}

cv::Mat3f KinectSensor::RenderShaded(const Scene& scene, const View& view,
                                     const PinholeCamera& camera, bool colour) const {
  const PinholeCamera& fine = view.camera();
  const cv::Vec3d t = view.origin();
  const View::Tiles tiles = view.BuildTiles(scene);
  // The supersampled images are large (1920x1440): each rendering thread keeps
  // its own between views instead of mapping fresh pages for every one.
  thread_local HitImage hits;
  thread_local cv::Mat3f img;
  RenderView(scene, view, tiles, &hits);
  img.create(fine.height, fine.width);
  img.setTo(cv::Vec3f(0, 0, 0));
  for (int v = 0; v < fine.height; ++v)
    for (int u = 0; u < fine.width; ++u) {
      const float z = hits.z(v, u);
      if (std::isnan(z)) continue;
      const cv::Vec3d ray = view.Ray(u, v);
      const cv::Vec3d p = t + ray * static_cast<double>(z);
      const cv::Vec3f nf = hits.normal(v, u);
      const double cos_t = std::abs(ray.dot(cv::Vec3d(nf[0], nf[1], nf[2]))) / cv::norm(ray);
      // A lamp at the camera: Lambertian, falling off with distance (1 at 1 m).
      const double light =
          colour ? 0.35 + 0.65 * cos_t : cos_t / std::max(0.25, static_cast<double>(z) * z);
      if (colour) {
        const cv::Vec3b c = scene.Colour(hits.shape(v, u), p);
        img(v, u) = cv::Vec3f(static_cast<float>(c[0] * light), static_cast<float>(c[1] * light),
                              static_cast<float>(c[2] * light));
      } else {
        const float g = static_cast<float>(255.0 * 0.9 * scene.Albedo(hits.shape(v, u), p) * light);
        img(v, u) = cv::Vec3f(g, g, g);
      }
    }
  cv::Mat3f small;
  cv::resize(img, small, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  return small;
}

cv::Mat1b KinectSensor::RenderIr(const Scene& scene, uint64_t seed) const {
  const cv::Mat3f shaded = RenderShaded(scene, IrView(), calib_.depth_camera, false);
  // Auto exposure: the brightest 0.5 % of the lit pixels reach 230.
  std::vector<float> lit;
  for (int i = 0; i < shaded.rows * shaded.cols; ++i)
    if (shaded(i)[0] > 0) lit.push_back(shaded(i)[0]);
  double gain = 1.0;
  if (!lit.empty()) {
    // The rank floor(0.995 (n - 1)), not OrderStatistic's rounded one: every
    // render's IR gain since the first seeds, which one seed must repeat.
    auto q = lit.begin() + static_cast<std::ptrdiff_t>(0.995 * (lit.size() - 1));
    std::nth_element(lit.begin(), q, lit.end());
    if (*q > 0) gain = 230.0 / *q;
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, options_.noise ? 1.5 : 0.0);
  cv::Mat1b out(shaded.rows, shaded.cols);
  for (int i = 0; i < out.rows * out.cols; ++i)
    out(i) = cv::saturate_cast<uchar>(gain * shaded(i)[0] + gauss(rng));
  return out;
}

cv::Mat3b KinectSensor::RenderRgb(const Scene& scene, uint64_t seed) const {
  if (!calib_.rgb_camera) throw UsageError("RGB rendering: the calibration has no rgb_camera");
  const cv::Mat3f shaded = RenderShaded(scene, RgbView(), *calib_.rgb_camera, true);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, options_.noise ? 1.5 : 0.0);
  cv::Mat3b out(shaded.rows, shaded.cols);
  for (int i = 0; i < out.rows * out.cols; ++i)
    for (int k = 0; k < 3; ++k) out(i)[k] = cv::saturate_cast<uchar>(shaded(i)[k] + gauss(rng));
  return out;
}

}  // namespace depthgrasp::synth
