#include "calibration/depth_fit.h"

#include "core/stats.h"

#include <cmath>
#include <map>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/frame.h"

namespace depthgrasp::calibration {

std::vector<DepthSample> BoardDepthSamples(const cv::Mat1w& raw, const BackProjector& projector,
                                           const BoardSpec& board, const Rigid3d& cam_from_board) {
  const cv::Matx33d& R = cam_from_board.R;
  const cv::Vec3d n(R(0, 2), R(1, 2), R(2, 2));
  const double d = n.dot(cam_from_board.t);
  // The board's inner-corner quad, in the depth image.
  const PinholeCamera& cam = projector.camera();
  std::vector<cv::Point> quad;
  for (const auto& c :
       {cv::Vec3d(0, 0, 0), cv::Vec3d((board.cols - 1) * board.square_m, 0, 0),
        cv::Vec3d((board.cols - 1) * board.square_m, (board.rows - 1) * board.square_m, 0),
        cv::Vec3d(0, (board.rows - 1) * board.square_m, 0)}) {
    const cv::Vec3d p = cam_from_board * c;
    const cv::Point2d px = cam.Project({p[0], p[1], p[2]});
    quad.emplace_back(static_cast<int>(std::lround(px.x)), static_cast<int>(std::lround(px.y)));
  }
  cv::Mat1b mask(raw.size(), uchar(0));
  cv::fillConvexPoly(mask, quad, 255);
  std::vector<DepthSample> out;
  const cv::Mat2f& rays = projector.rays();
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      if (!mask(v, u) || raw(v, u) >= kRawNoDepth) continue;
      const cv::Vec3d ray(rays(v, u)[0], rays(v, u)[1], 1.0);
      const double denom = n.dot(ray);
      if (std::abs(denom) < 1e-9) continue;
      out.push_back({raw(v, u), d / denom});
    }
  return out;
}

namespace {

// The samples of one raw code: the model predicts one depth for all of them, so
// their squared residuals sum to n (z(raw) - mean z)^2 plus a constant. One
// residual sqrt(n) (z(raw) - mean z) per code has the same minimiser and the
// same J^T J as one residual per sample, with at most 2048 residuals.
struct CodeGroup {
  double raw = 0, mean_z = 0, weight = 0;  // weight = sqrt(sample count)
};

struct InverseDisparityResidual {
  explicit InverseDisparityResidual(const CodeGroup& g) : g_(g) {}
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = T(g_.weight) * (T(1) / (c[1] * T(g_.raw) + c[0]) - T(g_.mean_z));
    return true;
  }
  CodeGroup g_;
};

struct TangentResidual {
  explicit TangentResidual(const CodeGroup& g) : g_(g) {}
  template <typename T>
  bool operator()(const T* p, T* r) const {  // K, H, L, O
    r[0] = T(g_.weight) * (p[0] * tan(p[1] * T(g_.raw) + p[2]) - p[3] - T(g_.mean_z));
    return true;
  }
  CodeGroup g_;
};

std::vector<CodeGroup> GroupByCode(const std::vector<DepthSample>& samples) {
  std::map<uint16_t, std::pair<double, int64_t>> sums;
  for (const auto& s : samples) {
    auto& g = sums[s.raw];
    g.first += s.z_m;
    ++g.second;
  }
  std::vector<CodeGroup> groups;
  for (const auto& [raw, g] : sums)
    groups.push_back({static_cast<double>(raw), g.first / static_cast<double>(g.second),
                      std::sqrt(static_cast<double>(g.second))});
  return groups;
}

}  // namespace

nlohmann::json DepthFit::ToJson() const {
  nlohmann::json params = nlohmann::json::object(), sd = nlohmann::json::object();
  const auto ps = model->Parameters();
  for (size_t i = 0; i < ps.size(); ++i) {
    params[ps[i].first] = ps[i].second;
    if (i < stddev.size()) sd[ps[i].first] = stddev[i];
  }
  return {{"type", model->Type()}, {"parameters", params},
          {"stddev", sd},          {"rms_m", rms_m},
          {"samples", samples},    {"rms_by_distance", RmsByDistanceJson(rms_by_distance)}};
}

DepthFit FitDepthModel(const std::vector<DepthSample>& samples, const std::string& type) {
  if (samples.size() < 100)
    throw UsageError(
        "depth model: only " + std::to_string(samples.size()) +
        " board pixels with depth: capture the board at several distances between 0.5 and 2 m");
  // Inverse disparity first: linear in 1/z, a closed-form start.
  double sxx = 0, sx = 0, sy = 0, sxy = 0, n = 0;
  for (const auto& s : samples) {
    const double x = s.raw, y = 1.0 / s.z_m;
    sxx += x * x, sx += x, sy += y, sxy += x * y, ++n;
  }
  double c[2];
  c[1] = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  c[0] = (sy - c[1] * sx) / n;
  const std::vector<CodeGroup> groups = GroupByCode(samples);
  ceres::Problem problem;
  double tan_p[4] = {0.1236, 3.5e-4, 1.18, 0.037};
  double* params = c;
  int np = 2;
  if (type == "inverse_disparity") {
    for (const auto& g : groups)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<InverseDisparityResidual, 1, 2>(
                                   new InverseDisparityResidual(g)),
                               nullptr, c);
  } else if (type == "tangent") {
    // Start from the inverse-disparity fit: match its depth and slope at the median code.
    std::vector<double> raws;
    for (const auto& s : samples) raws.push_back(s.raw);
    const double r0 = OrderStatistic(raws, 0.5);
    const double z0 = 1.0 / (c[1] * r0 + c[0]), dz = -c[1] * z0 * z0;  // dz/draw
    // With O fixed at the paper's 3.7 cm and H at its 3.5e-4, pick K and L to match z and slope.
    tan_p[1] = 3.5e-4;
    tan_p[3] = 0.037;
    // z + O = K tan(a), dz = K H sec^2(a) -> (z+O) / dz = sin(a)cos(a) / H
    const double q = (z0 + tan_p[3]) / dz * tan_p[1];  // = sin(2a) / 2
    const double a = M_PI_2 - 0.5 * std::asin(std::min(1.0, 2 * q));
    tan_p[0] = (z0 + tan_p[3]) / std::tan(a);
    tan_p[2] = a - tan_p[1] * r0;
    for (const auto& g : groups)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<TangentResidual, 1, 4>(new TangentResidual(g)), nullptr,
          tan_p);
    params = tan_p;
    np = 4;
  } else {
    throw UsageError("depth model '" + type + "': expected inverse_disparity or tangent");
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  DepthFit fit;
  if (type == "tangent")
    fit.model = std::make_unique<TangentDepthModel>(tan_p[0], tan_p[1], tan_p[2], tan_p[3]);
  else
    fit.model = std::make_unique<InverseDisparityDepthModel>(c[0], c[1]);
  fit.samples = static_cast<int64_t>(samples.size());
  DistanceBins bins(kRmsBinWidthM);
  double sum = 0;
  for (const auto& s : samples) {
    const double r = fit.model->RawToMetres(s.raw) - s.z_m;
    if (!std::isfinite(r)) continue;
    sum += r * r;
    bins.Add(s.z_m, r);
  }
  fit.rms_m = std::sqrt(sum / samples.size());
  fit.rms_by_distance = bins.Rms();
  ceres::Covariance cov({});
  const std::vector<std::pair<const double*, const double*>> blocks = {{params, params}};
  if (cov.Compute(blocks, &problem)) {
    std::vector<double> m(static_cast<size_t>(np * np));
    cov.GetCovarianceBlock(params, params, m.data());
    const double s2 = sum / std::max<double>(1.0, static_cast<double>(samples.size()) - np);
    for (int k = 0; k < np; ++k)
      fit.stddev.push_back(std::sqrt(std::max(0.0, m[static_cast<size_t>(k * np + k)] * s2)));
  }
  return fit;
}

}  // namespace depthgrasp::calibration
