// The tracker's filter per 3D point: an interacting-multiple-model (IMM)
// estimator over three Kalman filters (cv::KalmanFilter) on position, velocity
// and acceleration: a constant-velocity model with little process noise, for
// a hand that holds still or moves steadily, and two constant-acceleration
// models with white jerk: a gentle one, for a hand speeding up or slowing down
// over a reach, and a manoeuvre. They are mixed every frame by how well each
// predicted the measurement, so the filter smooths at rest and follows without
// lag in motion. The measurement noise is estimated from the data: the robust
// spread of the measurements' fourth differences over the last second; until
// it has 5 of them, the measurements are reported as they are. dt
// comes from the recording's clock; the filter coasts through short losses
// while its prediction is physically possible, and resets after long losses or
// after a jump beyond the gate. A measurement a hand could not reach from the
// prediction is held back; KalmanSmoother restarts every point at once when
// the whole hand is seen that far away.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/video/tracking.hpp>

#include "core/point_state.h"

namespace depthgrasp {

struct KalmanOptions {
  double accel_noise = 0.0001;     // q of the steady model: white-acceleration density, m^2/s^3
  double gentle_jerk_noise = 0.5;  // q of the gentle model: constant acceleration with
                                   // little white jerk (m^2/s^5), for a hand speeding up
                                   // or slowing down over a reach; 0 = none
  double manoeuvre_jerk_noise = 1000.0;  // q of the manoeuvre model: white-jerk density, m^2/s^5;
                                         // 0 = none (both 0: the steady model alone)
  double switch_probability = 0.02;      // chance per frame that the motion changes model
  double outlier_probability = 0.05;     // chance that a measurement is an outlier (the
                                         // models' likelihoods of it are mixed with it)
  double measurement_sigma_m = 0.004;    // R = sigma^2 I per axis: the start, or fixed (below)
  bool adaptive_noise = true;            // R from the measurements' own scatter
  double max_accel_m_s2 = 20.0;      // a hand's peak acceleration: a measurement further from the
                                     // prediction than this allows is held back until the next
                                     // agrees with it (0 = every measurement is taken)
  double max_coast_s = 0.2;          // predict without measurements up to this long,
  double max_coast_sigma_m = 0.015;  // and while the prediction's sigma (worst axis) is under this
  double gate_m = 0.12;  // a measurement further than this from the prediction restarts the filter
  double max_speed_m_s = 3.0;    // a hand's top speed: a coasted point is reported only within
  double coast_slack_m = 0.015;  // max_speed_m_s * time since measured + this of the last state

  // The steady model alone, without the constant-acceleration ones.
  void SteadyModelOnly() { gentle_jerk_noise = manoeuvre_jerk_noise = 0; }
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
  // The measurement noise sigma in use (m).
  double measurement_sigma_m() const { return sigma_m_; }
  // Whether z at t_s is further from the prediction than a hand can accelerate
  // (Update would hold it back), without advancing the filter.
  bool Implausible(double t_s, const cv::Vec3d& z) const;
  // Starts again from the measurement z at t_s.
  void Restart(double t_s, const cv::Vec3d& z);
  // Measurements held back as physically implausible so far.
  int64_t held_back() const { return held_back_; }
  // Measurements taken and later undone: the one after was within reach only without them.
  int64_t undone() const { return undone_; }

 private:
  // Starts again at p; with a velocity v measured over dt_s when given.
  void Reset(double t_s, const cv::Vec3d& p, const cv::Vec3d& v = {0, 0, 0}, double dt_s = 0);
  void Mix();  // IMM step 1: each model starts from the probability-weighted mixture
  void SetTransition(size_t model, double dt);
  // The model's transition and process noise over dt.
  void Transition(size_t model, double dt, cv::Mat* transition, cv::Mat* noise) const;
  void ObserveNoise(const cv::Vec3d& z, bool consecutive);
  void Combine();  // the output: the models' states weighted by their probabilities
  // What a measured frame reports: the combined state, or the measurement z
  // itself while its noise is still being estimated.
  cv::Vec3d Reported(const cv::Vec3d& z) const;
  // The prediction becomes the state; `measured`: a measurement was held back.
  std::optional<cv::Vec3d> Coast(double t_s, bool measured);
  // IMM steps 3-4: each model corrected, probabilities by likelihood, then combined.
  void Correct(const cv::Vec3d& z);
  double PositionSigma() const;
  // A prediction's mean and its worst axis's variance (m^2); without `covs`,
  // the variance is the spread of the models' means alone.
  struct Prediction {
    cv::Vec3d mean{0, 0, 0};
    double variance = 0;
  };
  static Prediction Mixture(const std::vector<cv::Vec3d>& means, const std::vector<cv::Mat>& covs,
                            const std::vector<double>& mu);
  // IMM steps 1-2 to t_s: the models mixed and predicted; their mixture.
  Prediction Predict(double t_s);
  // The filter's state between frames.
  struct State {
    std::vector<cv::Mat> x, P;  // per model
    std::vector<double> mu;
    double t = 0, last_measured_t = 0;
    cv::Vec3d position, velocity, last_measured;
    double miss = 0;  // how far from its prediction the next measurement was (m)
  };
  void SaveTo(State* s) const;
  void Restore(const State& s);
  // Whether z at t_s undoes the last measurement (see Update).
  bool UndoesTheLast(double t_s, const cv::Vec3d& z) const;
  // Whether z at t_s is within a hand's reach of the prediction from `from`.
  // `miss`: z's distance from that prediction's mean.
  bool WithinReach(const State& from, double t_s, const cv::Vec3d& z, double* miss = nullptr) const;
  // The furthest a measurement may be from a prediction dt ahead (m).
  double AllowedMiss(double dt,
                     double predicted_variance) const;  // of the combined state, worst axis (m)
  KalmanOptions options_;
  std::vector<double> q_;                 // process noise per model
  std::vector<cv::KalmanFilter> models_;  // 9 states (p, v, a), 3 measurements
  std::vector<double> mu_;                // model probabilities
  cv::Vec3d position_, velocity_;         // the combined state
  std::deque<cv::Vec3d> recent_;          // last measurements of consecutive frames
  std::deque<double> differences_;        // norms of fourth differences, last second
  double sigma_m_ = 0;
  std::optional<cv::Vec3d> held_;  // the last measurement, if it was held back
  double held_t_ = 0;              // and its time
  int64_t held_back_ = 0;
  // While the last frame was measured (has_before_last_): the state before
  // its measurement; before_ is this frame's, kept between frames for its
  // matrices.
  State before_, before_last_;
  bool has_before_last_ = false;
  int64_t undone_ = 0;
  bool initialised_ = false, coasting_ = false;
  double t_ = 0, last_measured_t_ = 0;
  cv::Vec3d last_measured_{0, 0, 0};  // the combined state at the last measurement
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
