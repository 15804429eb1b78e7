#include "tracking/kalman.h"

#include <algorithm>
#include <cmath>

#include "core/check.h"
#include "core/stats.h"

namespace depthgrasp {
namespace {

// The measurement noise is estimated from fourth differences of consecutive
// measurements, z[t] - 4 z[t-1] + 6 z[t-2] - 4 z[t-3] + z[t-4], over the last
// second. Second differences hold the motion's acceleration times dt^2: on a
// hand waving at 1.5 Hz that is 10 mm, and the noise read from them was 2 mm
// where the sensor's is 0.5 mm; the filter then smoothed its measurements as
// if they were that noisy, and lagged. A fourth difference holds the motion's
// fourth derivative times dt^4 (0.6 mm there, less than the noise's share).
constexpr int kNoiseDifferenceOrder = 4;
constexpr double kNoiseDifferenceWeights[kNoiseDifferenceOrder + 1] = {1, -4, 6, -4, 1};
constexpr size_t kNoiseWindow = 30;
constexpr size_t kNoiseMinSamples = 5;
// For white noise of sigma per axis, that difference is sqrt(1 + 16 + 36 + 16 + 1)
// = sqrt(70) sigma per axis, and its norm that times a chi variable with 3
// degrees of freedom, whose median is 1.538.
constexpr double kMedianDifferencePerSigma = 8.367 * 1.538;
constexpr double kMinSigmaM = 0.0005, kMaxSigmaM = 0.03;
constexpr double kOutlierVolumeM3 = 0.1 * 0.1 * 0.1;  // where an outlier may fall
// The 99 % bound of a 3D Gaussian's distance from its mean, in sigmas
// (sqrt of chi-square's 99 % point with 3 degrees of freedom, 11.34).
constexpr double kBound99Sigmas = 3.37;
// Points that must all have moved implausibly far for the hand to have jumped.
constexpr int kMinPointsForHandJump = 3;

cv::Vec3d Head(const cv::Mat& state) {
  return {state.at<double>(0), state.at<double>(1), state.at<double>(2)};
}
cv::Vec3d Tail(const cv::Mat& state) {
  return {state.at<double>(3), state.at<double>(4), state.at<double>(5)};
}

}  // namespace

bool KalmanOptions::Check(std::string* error) const {
  return OptionCheck("kalman", error)
      .Gt("accel_noise", accel_noise, 0.0)
      .Ge("gentle_jerk_noise", gentle_jerk_noise, 0.0)
      .Ge("manoeuvre_jerk_noise", manoeuvre_jerk_noise, 0.0)
      .Gt("switch_probability", switch_probability, 0.0)
      .That(switch_probability < 0.5, "switch_probability", switch_probability, "must be < 0.5")
      .Gt("measurement_sigma_m", measurement_sigma_m, 0.0)
      .Ge("max_accel_m_s2", max_accel_m_s2, 0.0)
      .Ge("max_coast_s", max_coast_s, 0.0)
      .Gt("max_coast_sigma_m", max_coast_sigma_m, 0.0)
      .Gt("gate_m", gate_m, 0.0)
      .That(outlier_probability >= 0 && outlier_probability < 1, "outlier_probability",
            outlier_probability, "must be in [0, 1)")
      .Gt("max_speed_m_s", max_speed_m_s, 0.0)
      .Ge("coast_slack_m", coast_slack_m, 0.0)
      .ok();
}

PointKalman::PointKalman(const KalmanOptions& options) : options_(options) {
  q_ = {options.accel_noise};
  if (options.gentle_jerk_noise > 0) q_.push_back(options.gentle_jerk_noise);
  if (options.manoeuvre_jerk_noise > 0) q_.push_back(options.manoeuvre_jerk_noise);
  // cv::KalmanFilter predicts; Correct (below) updates.
  for (size_t j = 0; j < q_.size(); ++j) models_.emplace_back(9, 3, 0, CV_64F);
  mu_.assign(q_.size(), 1.0 / static_cast<double>(q_.size()));
  sigma_m_ = options.measurement_sigma_m;
}

void PointKalman::SetTransition(size_t model, double dt) {
  Transition(model, dt, &models_[model].transitionMatrix, &models_[model].processNoiseCov);
}

void PointKalman::Transition(size_t model, double dt, cv::Mat* transition, cv::Mat* noise) const {
  // State: position, velocity, acceleration. Model 0 is constant velocity
  // (acceleration held at zero), the manoeuvre model constant acceleration.
  const double q = q_[model];
  const bool ca = model > 0;
  *transition = cv::Mat::eye(9, 9, CV_64F);
  *noise = cv::Mat::zeros(9, 9, CV_64F);
  cv::Mat& F = *transition;
  cv::Mat& Q = *noise;
  for (int i = 0; i < 3; ++i) {
    F.at<double>(i, i + 3) = dt;
    if (ca) {
      F.at<double>(i, i + 6) = dt * dt / 2;
      F.at<double>(i + 3, i + 6) = dt;
      // Discrete white-noise jerk.
      const double d[3] = {dt * dt * dt * dt * dt / 20, dt * dt * dt / 3, dt};
      const double x01 = dt * dt * dt * dt / 8, x02 = dt * dt * dt / 6, x12 = dt * dt / 2;
      Q.at<double>(i, i) = q * d[0];
      Q.at<double>(i + 3, i + 3) = q * d[1];
      Q.at<double>(i + 6, i + 6) = q * d[2];
      Q.at<double>(i, i + 3) = Q.at<double>(i + 3, i) = q * x01;
      Q.at<double>(i, i + 6) = Q.at<double>(i + 6, i) = q * x02;
      Q.at<double>(i + 3, i + 6) = Q.at<double>(i + 6, i + 3) = q * x12;
    } else {
      F.at<double>(i + 6, i + 6) = 0;
      // Discrete white-noise acceleration: Q = q [dt^3/3, dt^2/2; dt^2/2, dt] per axis.
      Q.at<double>(i, i) = q * dt * dt * dt / 3;
      Q.at<double>(i, i + 3) = Q.at<double>(i + 3, i) = q * dt * dt / 2;
      Q.at<double>(i + 3, i + 3) = q * dt;
    }
  }
}

void PointKalman::ObserveNoise(const cv::Vec3d& z, bool consecutive) {
  if (!options_.adaptive_noise) return;
  if (!consecutive) recent_.clear();
  recent_.push_back(z);
  constexpr size_t kSpan = kNoiseDifferenceOrder + 1;
  if (recent_.size() > kSpan) recent_.pop_front();
  if (recent_.size() < kSpan) return;
  cv::Vec3d d(0, 0, 0);
  for (size_t j = 0; j < kSpan; ++j) d += kNoiseDifferenceWeights[j] * recent_[j];
  differences_.push_back(cv::norm(d));
  if (differences_.size() > kNoiseWindow) differences_.pop_front();
  if (differences_.size() < kNoiseMinSamples) return;
  const double sigma =
      Percentile({differences_.begin(), differences_.end()}, 0.5) / kMedianDifferencePerSigma;
  sigma_m_ = std::clamp(sigma, kMinSigmaM, kMaxSigmaM);
}

void PointKalman::Reset(double t_s, const cv::Vec3d& p, const cv::Vec3d& v, double dt_s) {
  const double r2 = sigma_m_ * sigma_m_;
  // A velocity from two measurements dt_s apart has 2 r2 / dt_s^2 variance.
  const double v2 = dt_s > 0 ? 2.0 * r2 / (dt_s * dt_s) : 1.0;  // else (1 m/s)^2: unknown
  for (auto& kf : models_) {
    kf.statePost = (cv::Mat_<double>(9, 1) << p[0], p[1], p[2], v[0], v[1], v[2], 0, 0, 0);
    kf.errorCovPost = cv::Mat::zeros(9, 9, CV_64F);
    for (int i = 0; i < 3; ++i) {
      kf.errorCovPost.at<double>(i, i) = r2;
      kf.errorCovPost.at<double>(i + 3, i + 3) = v2;
      kf.errorCovPost.at<double>(i + 6, i + 6) = 4.0;  // (2 m/s^2)^2: acceleration unknown
    }
  }
  mu_.assign(models_.size(), 1.0 / static_cast<double>(models_.size()));
  position_ = p;
  velocity_ = v;
  initialised_ = true;
  coasting_ = false;
  t_ = last_measured_t_ = t_s;
  last_measured_ = p;
  has_before_last_ = false;
}

void PointKalman::Mix() {
  const size_t m = models_.size();
  if (m == 1) return;
  const double stay = 1.0 - options_.switch_probability;
  const double move = options_.switch_probability / static_cast<double>(m - 1);
  std::vector<double> c(m, 0.0);  // predicted model probabilities
  for (size_t j = 0; j < m; ++j)
    for (size_t i = 0; i < m; ++i) c[j] += (i == j ? stay : move) * mu_[i];
  std::vector<cv::Mat> x(m), P(m);
  for (size_t j = 0; j < m; ++j) {
    x[j] = cv::Mat::zeros(9, 1, CV_64F);
    P[j] = cv::Mat::zeros(9, 9, CV_64F);
    for (size_t i = 0; i < m; ++i)
      x[j] += ((i == j ? stay : move) * mu_[i] / c[j]) * models_[i].statePost;
    for (size_t i = 0; i < m; ++i) {
      const cv::Mat d = models_[i].statePost - x[j];
      P[j] += ((i == j ? stay : move) * mu_[i] / c[j]) * (models_[i].errorCovPost + d * d.t());
    }
  }
  for (size_t j = 0; j < m; ++j) {
    x[j].copyTo(models_[j].statePost);
    P[j].copyTo(models_[j].errorCovPost);
  }
  mu_ = c;
}

void PointKalman::Combine() {
  position_ = velocity_ = cv::Vec3d(0, 0, 0);
  for (size_t j = 0; j < models_.size(); ++j) {
    position_ += mu_[j] * Head(models_[j].statePost);
    velocity_ += mu_[j] * Tail(models_[j].statePost);
  }
}

std::optional<cv::Vec3d> PointKalman::Update(double t_s, const std::optional<cv::Vec3d>& z) {
  if (!initialised_) {
    if (!z) return std::nullopt;
    ObserveNoise(*z, false);
    Reset(t_s, *z);
    return *z;
  }
  const bool consecutive = !coasting_;  // the last frame was measured
  const double dt = std::max(1e-4, t_s - t_);
  SaveTo(&before_);  // to go back to if this frame's measurement proves an outlier
  const Prediction predicted = Predict(t_s);
  if (z) {
    const double miss = cv::norm(*z - predicted.mean);
    if (miss > options_.gate_m) {  // a jump: start again from the measurement
      ObserveNoise(*z, false);
      Reset(t_s, *z);
      return *z;
    }
    // Further from the prediction than a hand can accelerate in dt (with the
    // noise's 99 % bound for three axes): held back, unless the measurement
    // before was held back too and this one follows it at no more than a
    // hand's speed. Then the prediction was wrong (a bad measurement before
    // spoilt its velocity), and the filter starts again from the two, with
    // their velocity.
    if (options_.max_accel_m_s2 > 0 && miss > AllowedMiss(dt, predicted.variance)) {
      // The last frame's measurement, not this one, may have been the
      // outlier: within reach, it was taken and spoilt the prediction's
      // velocity. If this one is within reach of the state before it, and
      // nearer that state's prediction than the last one was to its own, the
      // last one is undone and this one taken instead.
      if (UndoesTheLast(t_s, *z)) {
        Restore(before_last_);
        Predict(t_s);
        ++undone_;
        held_.reset();
        ObserveNoise(*z, false);
        Correct(*z);
        last_measured_t_ = t_s;
        last_measured_ = position_;
        coasting_ = false;
        return Reported(*z);
      }
      const double held_dt = t_s - held_t_;
      if (held_ && held_dt > 0 &&
          cv::norm(*z - *held_) <= options_.max_speed_m_s * held_dt + kBound99Sigmas * sigma_m_) {
        const cv::Vec3d v = (*z - *held_) / held_dt;
        held_.reset();
        ObserveNoise(*z, false);
        Reset(t_s, *z, v, held_dt);
        return *z;
      }
      held_ = *z;
      held_t_ = t_s;
      ++held_back_;
      return Coast(t_s, /*measured=*/true);
    }
    held_.reset();
    ObserveNoise(*z, consecutive);
    Correct(*z);
    before_.miss = miss;
    std::swap(before_, before_last_);
    has_before_last_ = true;
    last_measured_t_ = t_s;
    last_measured_ = position_;
    coasting_ = false;
    return Reported(*z);
  }
  held_.reset();
  return Coast(t_s, /*measured=*/false);
}

cv::Vec3d PointKalman::Reported(const cv::Vec3d& z) const {
  // Until the measurements' noise is known the filter cannot tell how much to
  // smooth them (measurement_sigma_m is only a start): it reports them as
  // they are, while its state follows them from that start.
  const bool noise_known = !options_.adaptive_noise || differences_.size() >= kNoiseMinSamples;
  return noise_known ? position_ : z;
}

PointKalman::Prediction PointKalman::Mixture(const std::vector<cv::Vec3d>& means,
                                             const std::vector<cv::Mat>& covs,
                                             const std::vector<double>& mu) {
  // The models' mixture: the mean weighted by their probabilities; the worst
  // axis's variance, each model's plus the spread of their means.
  Prediction out;
  for (size_t j = 0; j < means.size(); ++j) out.mean += mu[j] * means[j];
  for (int i = 0; i < 3; ++i) {
    double var = 0;
    for (size_t j = 0; j < means.size(); ++j) {
      const double d = means[j][i] - out.mean[i];
      var += mu[j] * ((covs.empty() ? 0.0 : covs[j].at<double>(i, i)) + d * d);
    }
    out.variance = std::max(out.variance, var);
  }
  return out;
}

double PointKalman::AllowedMiss(double dt, double predicted_variance) const {
  // A hand's acceleration over dt, beyond the 99 % bound of where the
  // prediction (with its own uncertainty) and the measurement's noise put it.
  return 0.5 * options_.max_accel_m_s2 * dt * dt +
         kBound99Sigmas * std::sqrt(sigma_m_ * sigma_m_ + predicted_variance);
}

bool PointKalman::Implausible(double t_s, const cv::Vec3d& z) const {
  if (!initialised_ || options_.max_accel_m_s2 <= 0) return false;
  State now;
  for (const cv::KalmanFilter& kf : models_) {
    now.x.push_back(kf.statePost);
    now.P.push_back(kf.errorCovPost);
  }
  now.mu = mu_;
  now.t = t_;
  // Update takes z from the state before the last measurement too.
  return !WithinReach(now, t_s, z) && !UndoesTheLast(t_s, z);
}

bool PointKalman::UndoesTheLast(double t_s, const cv::Vec3d& z) const {
  double miss = 0;
  return has_before_last_ && WithinReach(before_last_, t_s, z, &miss) && miss < before_last_.miss;
}

bool PointKalman::WithinReach(const State& from, double t_s, const cv::Vec3d& z,
                              double* miss) const {
  const double dt = std::max(1e-4, t_s - from.t);
  // Each model's own prediction; the mixing step moves the models' states
  // towards each other, not their weighted mean.
  std::vector<cv::Vec3d> means(models_.size());
  std::vector<cv::Mat> F(models_.size()), Q(models_.size());
  for (size_t j = 0; j < models_.size(); ++j) {
    Transition(j, dt, &F[j], &Q[j]);
    means[j] = Head(cv::Mat(F[j] * from.x[j]));
  }
  const Prediction mean_only = Mixture(means, {}, from.mu);
  const double d = cv::norm(z - mean_only.mean);
  if (miss) *miss = d;
  // The prediction's uncertainty only widens the bound: a measurement within
  // the narrowest one needs no covariances.
  if (d <= AllowedMiss(dt, 0)) return true;
  std::vector<cv::Mat> covs(models_.size());
  for (size_t j = 0; j < models_.size(); ++j) covs[j] = F[j] * from.P[j] * F[j].t() + Q[j];
  const Prediction predicted = Mixture(means, covs, from.mu);
  return d <= AllowedMiss(dt, predicted.variance);
}

void PointKalman::SaveTo(State* s) const {
  // Into the matrices already there: nothing is allocated once they are.
  s->x.resize(models_.size());
  s->P.resize(models_.size());
  for (size_t j = 0; j < models_.size(); ++j) {
    models_[j].statePost.copyTo(s->x[j]);
    models_[j].errorCovPost.copyTo(s->P[j]);
  }
  s->mu = mu_;
  s->t = t_;
  s->last_measured_t = last_measured_t_;
  s->position = position_;
  s->velocity = velocity_;
  s->last_measured = last_measured_;
}

void PointKalman::Restore(const State& s) {
  for (size_t j = 0; j < models_.size(); ++j) {
    s.x[j].copyTo(models_[j].statePost);
    s.P[j].copyTo(models_[j].errorCovPost);
  }
  mu_ = s.mu;
  t_ = s.t;
  last_measured_t_ = s.last_measured_t;
  position_ = s.position;
  velocity_ = s.velocity;
  last_measured_ = s.last_measured;
  has_before_last_ = false;
}

PointKalman::Prediction PointKalman::Predict(double t_s) {
  const double dt = std::max(1e-4, t_s - t_);
  Mix();
  std::vector<cv::Vec3d> means(models_.size());
  std::vector<cv::Mat> covs(models_.size());
  for (size_t j = 0; j < models_.size(); ++j) {
    SetTransition(j, dt);
    means[j] = Head(models_[j].predict());
    covs[j] = models_[j].errorCovPre;
  }
  t_ = t_s;
  return Mixture(means, covs, mu_);
}

void PointKalman::Restart(double t_s, const cv::Vec3d& z) {
  held_.reset();
  ObserveNoise(z, false);
  Reset(t_s, z);
}

void PointKalman::Correct(const cv::Vec3d& z) {
  // Each model's update, in fixed-size matrices: H = [I 0 0] picks the
  // position, R = sigma^2 I. The posterior covariance is in Joseph's form,
  // (I - K H) P (I - K H)' + K R K', which stays symmetric and positive
  // definite: cv::KalmanFilter::correct's P - K H P did not where the
  // prediction was far less certain than the measurement (after a manoeuvre,
  // a 0.5 mm measurement on a prediction of 9 mm), and the steady model's
  // covariance came out with a position-velocity correlation above 1. It then
  // took every measurement as it was for a second after the hand came to rest.
  using Mat9 = cv::Matx<double, 9, 9>;
  using Mat93 = cv::Matx<double, 9, 3>;
  const double r2 = sigma_m_ * sigma_m_;
  std::vector<double> log_l(models_.size());
  for (size_t j = 0; j < models_.size(); ++j) {
    cv::KalmanFilter& kf = models_[j];
    const Mat9 P(kf.errorCovPre.ptr<double>());
    const cv::Matx<double, 9, 1> x(kf.statePre.ptr<double>());
    cv::Matx33d S;
    Mat93 PHt;
    for (int r = 0; r < 9; ++r)
      for (int c = 0; c < 3; ++c) PHt(r, c) = P(r, c);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) S(r, c) = P(r, c) + (r == c ? r2 : 0.0);
    const cv::Vec3d y(z[0] - x(0), z[1] - x(1), z[2] - x(2));
    const cv::Matx33d S_inv = S.inv(cv::DECOMP_CHOLESKY);
    // Its log likelihood of the measurement: the innovation under its covariance.
    log_l[j] = -0.5 * (y.dot(S_inv * y) + std::log(cv::determinant(S)));
    // Mixed with the chance that the measurement is an outlier (uniform over
    // a 10 cm cube): a single bad measurement is then about as likely under
    // both models and does not switch the filter to the manoeuvre model.
    const double eps = options_.outlier_probability;
    if (eps > 0) {
      const double gauss = log_l[j] - 1.5 * std::log(2 * M_PI) + std::log(1 - eps);
      const double outlier = std::log(eps / kOutlierVolumeM3);
      const double hi = std::max(gauss, outlier);
      log_l[j] = hi + std::log(std::exp(gauss - hi) + std::exp(outlier - hi));
    }
    const Mat93 K = PHt * S_inv;
    const cv::Matx<double, 9, 1> x_post = x + K * cv::Matx31d(y[0], y[1], y[2]);
    Mat9 IKH = Mat9::eye();
    for (int r = 0; r < 9; ++r)
      for (int c = 0; c < 3; ++c) IKH(r, c) -= K(r, c);
    const Mat9 P_post = IKH * P * IKH.t() + r2 * (K * K.t());
    std::copy(x_post.val, x_post.val + 9, kf.statePost.ptr<double>());
    std::copy(P_post.val, P_post.val + 81, kf.errorCovPost.ptr<double>());
  }
  const double best = *std::max_element(log_l.begin(), log_l.end());
  double total = 0;
  for (size_t j = 0; j < models_.size(); ++j) total += mu_[j] *= std::exp(log_l[j] - best);
  for (double& p : mu_) p /= total;
  Combine();
}

std::optional<cv::Vec3d> PointKalman::Coast(double t_s, bool measured) {
  has_before_last_ = false;
  // No measurement: the prediction is the state.
  for (auto& kf : models_) {
    kf.statePost = kf.statePre.clone();
    kf.errorCovPost = kf.errorCovPre.clone();
  }
  Combine();
  // A prediction is reported while it is still a measurement's worth: not for
  // longer than max_coast_s and, with nothing measured, not once its own
  // uncertainty (after a manoeuvre, or a restart whose velocity is unknown)
  // exceeds max_coast_sigma_m. A measurement held back is further off still.
  // Nor once it is further from the last measured state than a hand moving at
  // its fastest could be, plus coast_slack_m: a prediction that says more than
  // physics allows is no measurement's worth.
  const double since = t_s - last_measured_t_;
  if (since > options_.max_coast_s || (!measured && PositionSigma() > options_.max_coast_sigma_m) ||
      cv::norm(position_ - last_measured_) >
          options_.max_speed_m_s * since + options_.coast_slack_m) {
    initialised_ = false;
    coasting_ = false;
    return std::nullopt;
  }
  coasting_ = true;
  return position_;
}

double PointKalman::PositionSigma() const {
  // The mixture's covariance: each model's, plus the spread of their means.
  double worst = 0;
  for (int i = 0; i < 3; ++i) {
    double var = 0;
    for (size_t j = 0; j < models_.size(); ++j) {
      const double d = models_[j].statePost.at<double>(i) - position_[i];
      var += mu_[j] * (models_[j].errorCovPost.at<double>(i, i) + d * d);
    }
    worst = std::max(worst, var);
  }
  return std::sqrt(worst);
}

std::optional<cv::Vec3d> PointKalman::velocity() const {
  if (!initialised_) return std::nullopt;
  return velocity_;
}

std::map<std::string, PointState> KalmanSmoother::Update(double t_s,
                                                         const std::map<std::string, cv::Vec3d>& z,
                                                         const std::vector<std::string>& names) {
  std::map<std::string, PointState> out;
  // Every point measured further from its prediction than a hand can
  // accelerate: not one bad measurement (a wrong fingertip is one point) but
  // the whole hand seen elsewhere, a new hand or a gap in the recording. Each
  // filter starts again from its measurement rather than hold it back.
  int implausible = 0;
  bool all_implausible = true;
  for (const auto& [name, p] : z) {
    const auto it = filters_.find(name);
    if (it == filters_.end() || !it->second.initialised()) continue;
    if (!it->second.Implausible(t_s, p)) {
      all_implausible = false;
      break;
    }
    ++implausible;
  }
  const bool hand_jumped = all_implausible && implausible >= kMinPointsForHandJump;
  for (const auto& name : names) {
    auto it = filters_.find(name);
    if (it == filters_.end()) it = filters_.emplace(name, PointKalman(options_)).first;
    const auto m = z.find(name);
    if (hand_jumped && m != z.end() && it->second.initialised()) {
      it->second.Restart(t_s, m->second);
      out[name] = {t_s, m->second, *it->second.velocity()};
      continue;
    }
    const auto p =
        it->second.Update(t_s, m == z.end() ? std::nullopt : std::optional<cv::Vec3d>(m->second));
    if (p) out[name] = {t_s, *p, *it->second.velocity()};
  }
  return out;
}

}  // namespace depthgrasp
