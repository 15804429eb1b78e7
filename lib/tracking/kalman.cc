#include "tracking/kalman.h"

#include <cmath>

#include "core/check.h"

namespace depthgrasp {

bool KalmanOptions::Check(std::string* error) const {
  return OptionCheck("kalman", error)
      .Gt("accel_noise", accel_noise, 0.0)
      .Gt("measurement_sigma_m", measurement_sigma_m, 0.0)
      .Ge("max_coast_s", max_coast_s, 0.0)
      .Gt("gate_m", gate_m, 0.0)
      .ok();
}

PointKalman::PointKalman(const KalmanOptions& options) : options_(options), kf_(6, 3, 0, CV_64F) {
  kf_.measurementMatrix = cv::Mat::zeros(3, 6, CV_64F);
  for (int i = 0; i < 3; ++i) kf_.measurementMatrix.at<double>(i, i) = 1.0;
  kf_.measurementNoiseCov =
      cv::Mat::eye(3, 3, CV_64F) * (options.measurement_sigma_m * options.measurement_sigma_m);
}

void PointKalman::SetTransition(double dt) {
  kf_.transitionMatrix = cv::Mat::eye(6, 6, CV_64F);
  for (int i = 0; i < 3; ++i) kf_.transitionMatrix.at<double>(i, i + 3) = dt;
  // Discrete white-noise acceleration: Q = q [dt^3/3, dt^2/2; dt^2/2, dt] per axis.
  kf_.processNoiseCov = cv::Mat::zeros(6, 6, CV_64F);
  const double q = options_.accel_noise;
  for (int i = 0; i < 3; ++i) {
    kf_.processNoiseCov.at<double>(i, i) = q * dt * dt * dt / 3;
    kf_.processNoiseCov.at<double>(i, i + 3) = kf_.processNoiseCov.at<double>(i + 3, i) =
        q * dt * dt / 2;
    kf_.processNoiseCov.at<double>(i + 3, i + 3) = q * dt;
  }
}

void PointKalman::Reset(double t_s, const cv::Vec3d& p) {
  kf_.statePost = (cv::Mat_<double>(6, 1) << p[0], p[1], p[2], 0, 0, 0);
  kf_.errorCovPost = cv::Mat::zeros(6, 6, CV_64F);
  const double r2 = options_.measurement_sigma_m * options_.measurement_sigma_m;
  for (int i = 0; i < 3; ++i) {
    kf_.errorCovPost.at<double>(i, i) = r2;
    kf_.errorCovPost.at<double>(i + 3, i + 3) = 1.0;  // (1 m/s)^2: velocity unknown
  }
  initialised_ = true;
  coasting_ = false;
  t_ = last_measured_t_ = t_s;
}

std::optional<cv::Vec3d> PointKalman::Update(double t_s, const std::optional<cv::Vec3d>& z) {
  if (!initialised_) {
    if (!z) return std::nullopt;
    Reset(t_s, *z);
    return *z;
  }
  const double dt = std::max(1e-4, t_s - t_);
  SetTransition(dt);
  const cv::Mat pred = kf_.predict();
  t_ = t_s;
  const cv::Vec3d p(pred.at<double>(0), pred.at<double>(1), pred.at<double>(2));
  if (z) {
    if (cv::norm(*z - p) > options_.gate_m) {  // a jump: start again from the measurement
      Reset(t_s, *z);
      return *z;
    }
    const cv::Mat corrected = kf_.correct((cv::Mat_<double>(3, 1) << (*z)[0], (*z)[1], (*z)[2]));
    last_measured_t_ = t_s;
    coasting_ = false;
    return cv::Vec3d(corrected.at<double>(0), corrected.at<double>(1), corrected.at<double>(2));
  }
  // No measurement: the prediction is the state.
  kf_.statePost = kf_.statePre.clone();
  kf_.errorCovPost = kf_.errorCovPre.clone();
  if (t_s - last_measured_t_ > options_.max_coast_s) {
    initialised_ = false;
    coasting_ = false;
    return std::nullopt;
  }
  coasting_ = true;
  return p;
}

std::optional<cv::Vec3d> PointKalman::velocity() const {
  if (!initialised_) return std::nullopt;
  return cv::Vec3d(kf_.statePost.at<double>(3), kf_.statePost.at<double>(4),
                   kf_.statePost.at<double>(5));
}

std::optional<cv::Vec3d> PointKalman::PredictAt(double t_s) const {
  if (!initialised_) return std::nullopt;
  const double dt = t_s - t_;
  const cv::Mat& s = kf_.statePost;
  return cv::Vec3d(s.at<double>(0) + dt * s.at<double>(3), s.at<double>(1) + dt * s.at<double>(4),
                   s.at<double>(2) + dt * s.at<double>(5));
}

std::map<std::string, PointState> KalmanSmoother::Update(double t_s,
                                                         const std::map<std::string, cv::Vec3d>& z,
                                                         const std::vector<std::string>& names) {
  std::map<std::string, PointState> out;
  for (const auto& name : names) {
    auto it = filters_.find(name);
    if (it == filters_.end()) it = filters_.emplace(name, PointKalman(options_)).first;
    const auto m = z.find(name);
    const auto p =
        it->second.Update(t_s, m == z.end() ? std::nullopt : std::optional<cv::Vec3d>(m->second));
    if (p) out[name] = {*p, *it->second.velocity()};
  }
  return out;
}

}  // namespace depthgrasp
