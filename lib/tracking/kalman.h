// Constant-velocity Kalman filter per 3D point (cv::KalmanFilter): state
// position and velocity, white-acceleration process noise, dt from the
// recording's timestamps; coasts through short losses and resets after long ones.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/video/tracking.hpp>

namespace depthgrasp {

struct KalmanOptions {
  double accel_noise = 0.5;  // q: process noise spectral density, m^2/s^3 (hand accelerations)
  double measurement_sigma_m =
      0.012;                 // R = sigma^2 I per axis (fingertip contour points wander ~1 cm)
  double max_coast_s = 0.2;  // predict without measurements up to this long
  double gate_m = 0.12;  // a measurement further than this from the prediction restarts the filter

  bool Check(std::string* error) const;
};

class PointKalman {
 public:
  explicit PointKalman(const KalmanOptions& options);
  // Advances to time t_s and folds in the measurement if there is one. Returns the
  // filtered position, or nothing if the filter has no state (never measured or lost).
  std::optional<cv::Vec3d> Update(double t_s, const std::optional<cv::Vec3d>& measurement);
  bool coasting() const { return coasting_; }
  bool initialised() const { return initialised_; }
  std::optional<cv::Vec3d> velocity() const;
  // Position predicted at t_s without changing the state.
  std::optional<cv::Vec3d> PredictAt(double t_s) const;

 private:
  void Reset(double t_s, const cv::Vec3d& p);
  void SetTransition(double dt);
  KalmanOptions options_;
  cv::KalmanFilter kf_;
  bool initialised_ = false, coasting_ = false;
  double t_ = 0, last_measured_t_ = 0;
};

// A filter's state after a frame: position and velocity (camera frame).
struct PointState {
  cv::Vec3d position_m;
  cv::Vec3d velocity_m_s;
};

// One filter per named point.
class KalmanSmoother {
 public:
  explicit KalmanSmoother(const KalmanOptions& options) : options_(options) {}
  // State of every point that has one at t_s.
  std::map<std::string, PointState> Update(double t_s,
                                           const std::map<std::string, cv::Vec3d>& measurements,
                                           const std::vector<std::string>& names);
  void Reset() { filters_.clear(); }

 private:
  KalmanOptions options_;
  std::map<std::string, PointKalman> filters_;
};

}  // namespace depthgrasp
