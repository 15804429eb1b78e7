#include "calibration/plane_fit.h"

#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/back_projector.h"
#include "core/error.h"
#include "core/frame.h"

namespace depthgrasp::calibration {
namespace {

struct Sample {
  double u, v,
      raw;  // u, v: the pixel with the depth camera's distortion removed (fixed at the initial's)
  cv::Vec3d n;  // the view's board plane in the RGB frame: n . x = d
  double d;
  size_t view;
};

// Signed distance of a depth pixel, back-projected and moved into the RGB
// frame, from its view's board plane.
struct PlaneResidual {
  explicit PlaneResidual(const Sample& s) : s_(s) {}
  template <typename T>
  bool operator()(const T* intr, const T* pose, const T* model, T* r) const {
    const T z = T(1) / (model[1] * T(s_.raw) + model[0]);
    const T xd[3] = {(T(s_.u) - intr[2]) / intr[0] * z, (T(s_.v) - intr[3]) / intr[1] * z, z};
    T xc[3];
    ceres::AngleAxisRotatePoint(pose, xd, xc);
    for (int k = 0; k < 3; ++k) xc[k] += pose[3 + k];
    r[0] = T(s_.n[0]) * xc[0] + T(s_.n[1]) * xc[1] + T(s_.n[2]) * xc[2] - T(s_.d);
    return true;
  }
  Sample s_;
};

// Robust loss scale on the plane distances: about three times the Kinect's
// axial noise at 2 m, so that the panel's edges and mixed pixels weigh less.
constexpr double kHuberM = 0.01;
// Pixels sampled per view: the fit's cost grows with them, its precision
// barely past a few hundred (neighbouring pixels share their noise).
constexpr int kSamplesPerView = 600;

struct State {
  double intr[4];
  double pose[6];   // rgb_from_depth: angle-axis, translation
  double model[2];  // c0, c1
};

// The panel's pixels in one view, through the current estimate: inside the
// board's outer corners, pulled in by `shrink` (a share of the board) for the
// estimate's error, with a depth reading; every n-th to keep about `want`.
std::vector<Sample> ViewSamples(const PlaneView& view, size_t index, const BoardSpec& board,
                                const State& st, double shrink, int want,
                                const BackProjector& undistort) {
  const Rigid3d& rgb_from_board = view.rgb_from_board;
  const cv::Vec3d n(rgb_from_board.R(0, 2), rgb_from_board.R(1, 2), rgb_from_board.R(2, 2));
  const double d = n.dot(rgb_from_board.t);
  // The board through the current estimate into the depth camera.
  const Rigid3d depth_from_board = Rigid3d::FromArray(st.pose).Inverse() * rgb_from_board;
  const double w = (board.cols - 1) * board.square_m, h = (board.rows - 1) * board.square_m;
  std::vector<cv::Point> quad;
  for (const auto& c : {cv::Vec3d(-board.square_m, -board.square_m, 0),
                        cv::Vec3d(w + board.square_m, -board.square_m, 0),
                        cv::Vec3d(w + board.square_m, h + board.square_m, 0),
                        cv::Vec3d(-board.square_m, h + board.square_m, 0)}) {
    const cv::Vec3d centre(0.5 * w, 0.5 * h, 0);
    const cv::Vec3d b = centre + (1.0 - shrink) * (c - centre);
    const cv::Vec3d pd = depth_from_board * b;
    if (pd[2] <= 0.05) return {};
    quad.emplace_back(static_cast<int>(std::lround(st.intr[0] * pd[0] / pd[2] + st.intr[2])),
                      static_cast<int>(std::lround(st.intr[1] * pd[1] / pd[2] + st.intr[3])));
  }
  cv::Mat1b mask(view.raw.size(), uchar(0));
  cv::fillConvexPoly(mask, quad, 255);
  std::vector<Sample> all;
  for (int v = 0; v < view.raw.rows; ++v)
    for (int u = 0; u < view.raw.cols; ++u)
      if (mask(v, u) && view.raw(v, u) < kRawNoDepth) {
        // Distortion removed once, through the initial intrinsics: the fit moves
        // fx fy cx cy, the distortion stays the initial calibration's.
        const cv::Vec2f r = undistort.rays()(v, u);
        const PinholeCamera& c = undistort.camera();
        all.push_back(
            {r[0] * c.fx + c.cx, r[1] * c.fy + c.cy, double(view.raw(v, u)), n, d, index});
      }
  if (all.size() <= static_cast<size_t>(want)) return all;
  std::vector<Sample> out;
  const double step = static_cast<double>(all.size()) / want;
  for (double k = 0; k < all.size(); k += step) out.push_back(all[static_cast<size_t>(k)]);
  return out;
}

double Residual(const Sample& s, const State& st) {
  double r;
  const PlaneResidual f(s);
  f(st.intr, st.pose, st.model, &r);
  return r;
}

}  // namespace

nlohmann::json PlaneFit::ToJson() const {
  const cv::Vec3d rv = depth_from_rgb.AngleAxis();
  nlohmann::json views = nlohmann::json::array();
  for (const auto& [n, r] : view_rms_m) views.push_back({{"name", n}, {"rms_m", r}});
  static const char* names[] = {"fx", "fy",   "cx",   "cy",   "rx",       "ry",
                                "rz", "tx_m", "ty_m", "tz_m", "c0_per_m", "c1_per_m"};
  nlohmann::json sd = nlohmann::json::object();
  for (size_t i = 0; i < stddev.size() && i < 12; ++i) sd[names[i]] = stddev[i];
  return {{"depth_camera",
           {{"fx", depth_camera.fx},
            {"fy", depth_camera.fy},
            {"cx", depth_camera.cx},
            {"cy", depth_camera.cy}}},
          {"depth_from_rgb",
           {{"rotation_rodrigues", {rv[0], rv[1], rv[2]}},
            {"translation_m", {depth_from_rgb.t[0], depth_from_rgb.t[1], depth_from_rgb.t[2]}}}},
          {"depth_model",
           {{"type", "inverse_disparity"}, {"c0_per_m", c0_per_m}, {"c1_per_m", c1_per_m}}},
          {"stddev", sd},
          {"type", "inverse_disparity"},
          {"rms_m", rms_m},
          {"samples", samples},
          {"views", views},
          {"rms_by_distance", RmsByDistanceJson(rms_by_distance)}};
}

PlaneFit FitDepthFromPlanes(const std::vector<PlaneView>& views, const BoardSpec& board,
                            const PlaneFitOptions& o) {
  if (views.size() < 3)
    throw UsageError("rgb layout: " + std::to_string(views.size()) +
                     " views with the board seen in RGB and a depth image; capture at least 3 "
                     "(better 10+) at different "
                     "distances and tilts");
  const Calibration& init = o.initial;
  const auto* idm = dynamic_cast<const InverseDisparityDepthModel*>(init.depth_model.get());
  if (!idm)
    throw UsageError("rgb layout: the initial calibration needs an inverse_disparity depth model");
  State st{};
  const PinholeCamera& d0 = init.depth_camera;
  const double sx = static_cast<double>(views[0].raw.cols) / d0.width,
               sy = static_cast<double>(views[0].raw.rows) / d0.height;
  st.intr[0] = d0.fx * sx, st.intr[1] = d0.fy * sy, st.intr[2] = d0.cx * sx,
  st.intr[3] = d0.cy * sy;
  const std::array<double, 6> rgb_from_depth = init.depth_from_rgb.Inverse().ToArray();
  std::copy(rgb_from_depth.begin(), rgb_from_depth.end(), st.pose);
  st.model[0] = idm->c0_per_m, st.model[1] = idm->c1_per_m;
  PinholeCamera start = d0;
  start.width = views[0].raw.cols, start.height = views[0].raw.rows;
  start.fx = st.intr[0], start.fy = st.intr[1], start.cx = st.intr[2], start.cy = st.intr[3];
  const BackProjector undistort(start);

  std::vector<Sample> samples;
  std::unique_ptr<ceres::Problem> problem;
  // Rounds: the panel region through the estimate (wide margin first), outliers
  // against the estimate dropped, then the joint fit.
  const double shrinks[] = {0.35, 0.15, 0.1};
  for (int round = 0; round < 3; ++round) {
    samples.clear();
    for (size_t i = 0; i < views.size(); ++i) {
      std::vector<Sample> s =
          ViewSamples(views[i], i, board, st, shrinks[round], kSamplesPerView, undistort);
      if (round > 0) {
        std::vector<double> a;
        for (const Sample& x : s) a.push_back(std::abs(Residual(x, st)));
        if (a.empty()) continue;
        std::vector<double> sorted = a;
        std::nth_element(sorted.begin(),
                         sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                         sorted.end());
        const double limit = std::max(0.01, 4.0 * 1.4826 * sorted[sorted.size() / 2]);
        std::vector<Sample> kept;
        for (size_t k = 0; k < s.size(); ++k)
          if (a[k] <= limit) kept.push_back(s[k]);
        s.swap(kept);
      }
      samples.insert(samples.end(), s.begin(), s.end());
    }
    if (samples.size() < 300)
      throw UsageError(
          "rgb layout: only " + std::to_string(samples.size()) +
          " panel pixels with depth; the depth images must show the board's panel from 0.5 to 2 m");
    problem = std::make_unique<ceres::Problem>();
    for (const Sample& s : samples)
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<PlaneResidual, 1, 4, 6, 2>(new PlaneResidual(s)),
          new ceres::HuberLoss(kHuberM), st.intr, st.pose, st.model);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
  }
  // The fit of the last round, its residuals and its covariance.
  PlaneFit fit;
  fit.depth_camera = d0;
  fit.depth_camera.width = views[0].raw.cols, fit.depth_camera.height = views[0].raw.rows;
  fit.depth_camera.fx = st.intr[0], fit.depth_camera.fy = st.intr[1],
  fit.depth_camera.cx = st.intr[2], fit.depth_camera.cy = st.intr[3];
  fit.depth_from_rgb = Rigid3d::FromArray(st.pose).Inverse();
  fit.c0_per_m = st.model[0], fit.c1_per_m = st.model[1];
  fit.samples = static_cast<int64_t>(samples.size());
  double sum = 0;
  std::map<size_t, std::pair<double, int64_t>> per_view;
  DistanceBins bins(kRmsBinWidthM);
  for (const Sample& s : samples) {
    const double r = Residual(s, st);
    sum += r * r;
    per_view[s.view].first += r * r, ++per_view[s.view].second;
    const double z = 1.0 / (st.model[1] * s.raw + st.model[0]);
    bins.Add(z, r);
  }
  fit.rms_m = std::sqrt(sum / samples.size());
  for (const auto& [v, b] : per_view)
    fit.view_rms_m.emplace_back(views[v].name, std::sqrt(b.first / b.second));
  fit.rms_by_distance = bins.Rms();
  ceres::Covariance cov({});
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {st.intr, st.intr}, {st.pose, st.pose}, {st.model, st.model}};
  if (cov.Compute(blocks, problem.get())) {
    const double s2 = sum / std::max<double>(1.0, static_cast<double>(samples.size()) - 12);
    double ci[16], cp[36], cm[4];
    cov.GetCovarianceBlock(st.intr, st.intr, ci);
    cov.GetCovarianceBlock(st.pose, st.pose, cp);
    cov.GetCovarianceBlock(st.model, st.model, cm);
    for (int k = 0; k < 4; ++k) fit.stddev.push_back(std::sqrt(std::max(0.0, ci[k * 5] * s2)));
    for (int k = 0; k < 6; ++k) fit.stddev.push_back(std::sqrt(std::max(0.0, cp[k * 7] * s2)));
    for (int k = 0; k < 2; ++k) fit.stddev.push_back(std::sqrt(std::max(0.0, cm[k * 3] * s2)));
  }
  return fit;
}

}  // namespace depthgrasp::calibration
