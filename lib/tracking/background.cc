#include "tracking/background.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/stats.h"

namespace depthgrasp {

bool BackgroundOptions::Check(std::string* error) const {
  OptionCheck c("background", error);
  c.Ge("frames", frames, 0)
      .Ge("min_margin_m", min_margin_m, 0.0)
      .Finite("min_margin_m", min_margin_m)
      .Ge("sigmas", sigmas, 0.0)
      .Finite("sigmas", sigmas)
      .Ge("open_px", open_px, 0)
      .Ge("uncover_frames", uncover_frames, 0);
  return c.ok();
}

nlohmann::json BackgroundOptions::ToJson() const {
  return {{"frames", frames},
          {"min_margin_m", min_margin_m},
          {"sigmas", sigmas},
          {"open_px", open_px},
          {"uncover_frames", uncover_frames},
          {"model",
           "per-pixel median depth of the first frames; foreground is nearer by more than "
           "max(min_margin_m, sigmas * max(spread, Kinect noise at that depth)); a pixel read "
           "farther than that for uncover_frames frames in a row takes the new depth"}};
}

double KinectDepthSigmaM(double z_m) { return 1.425e-3 * z_m * z_m; }

BackgroundModel::BackgroundModel(const BackgroundOptions& options) : options_(options) {
  std::string why;
  if (!options_.Check(&why)) throw UsageError(why);
}

void BackgroundModel::Learn(const cv::Mat1f& z_m) {
  if (!learning()) return;
  if (!frames_.empty() && z_m.size() != frames_.front().size())
    throw DataError({}, "background: frame size changed while learning");
  frames_.push_back(z_m.clone());
  if (static_cast<int>(frames_.size()) >= options_.frames) Finish();
}

void BackgroundModel::Finish() {
  const cv::Size size = frames_.front().size();
  median_.create(size);
  spread_.create(size);
  threshold_.create(size);
  far_.create(size);
  std::vector<float> samples, deviations;
  samples.reserve(frames_.size());
  deviations.reserve(frames_.size());
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      samples.clear();
      for (const auto& f : frames_)
        if (const float z = f(v, u); z > 0 && std::isfinite(z)) samples.push_back(z);
      if (samples.empty()) {
        // Never valid: anything seen there later is foreground, and nothing behind.
        median_(v, u) = 0;
        spread_(v, u) = 0;
        threshold_(v, u) = far_(v, u) = std::numeric_limits<float>::infinity();
        continue;
      }
      const float median = OrderStatistic(samples, 0.5);
      deviations.clear();
      for (float z : samples) deviations.push_back(std::abs(z - median));
      Set(v, u, median, 1.4826 * OrderStatistic(deviations, 0.5));
    }
  }
  frames_.clear();
  frames_.shrink_to_fit();
  behind_ = cv::Mat1w::zeros(size);
  learned_ = true;
}

void BackgroundModel::Set(int v, int u, float z, double spread) {
  const double margin =
      std::max(options_.min_margin_m, options_.sigmas * std::max(spread, KinectDepthSigmaM(z)));
  median_(v, u) = z;
  spread_(v, u) = static_cast<float>(spread);
  threshold_(v, u) = static_cast<float>(z - margin);
  far_(v, u) = static_cast<float>(z + margin);
}

void BackgroundModel::Uncover(const cv::Mat1f& z_m) {
  DG_CHECK(learned_);
  if (options_.uncover_frames <= 0) return;
  if (z_m.size() != median_.size())
    throw DataError({}, "background: frame size differs from the learned background");
  const int needed = std::min(options_.uncover_frames, 65535);
  // Each pixel's frames in a row farther than its background's far bound
  // (branch-free, for the compiler to vectorise); the background moves only
  // where a count reaches `needed`.
  int most = 0;
  for (int v = 0; v < z_m.rows; ++v) {
    const float* z = z_m[v];
    const float* far = far_[v];
    uint16_t* behind = behind_[v];
    uint16_t row_most = 0;
    for (int u = 0; u < z_m.cols; ++u) {
      const auto keep = static_cast<uint16_t>(-static_cast<int>(z[u] > far[u]));
      const auto b = static_cast<uint16_t>((behind[u] + 1) & keep);
      behind[u] = b;
      row_most = b > row_most ? b : row_most;
    }
    most = std::max<int>(most, row_most);
  }
  if (most < needed) return;
  for (int v = 0; v < z_m.rows; ++v) {
    uint16_t* behind = behind_[v];
    for (int u = 0; u < z_m.cols; ++u) {
      if (behind[u] < needed) continue;
      Set(v, u, z_m(v, u), 0);
      behind[u] = 0;
      ++uncovered_;
    }
  }
}

cv::Mat1b BackgroundModel::Foreground(const cv::Mat1f& z_m) const {
  DG_CHECK(learned_);
  if (z_m.size() != threshold_.size())
    throw DataError({}, "background: frame size differs from the learned background");
  cv::Mat1b mask(z_m.size());
  for (int v = 0; v < z_m.rows; ++v) {
    const float* z = z_m[v];
    const float* t = threshold_[v];
    uint8_t* m = mask[v];
    for (int u = 0; u < z_m.cols; ++u) m[u] = (z[u] > 0 && z[u] < t[u]) ? 255 : 0;
  }
  if (options_.open_px > 0)
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN,
                     cv::getStructuringElement(
                         cv::MORPH_ELLIPSE, {2 * options_.open_px + 1, 2 * options_.open_px + 1}));
  return mask;
}

void BackgroundModel::Apply(cv::Mat1f* z_m) const {
  mask_ = Foreground(*z_m);
  z_m->setTo(0.0f, mask_ == 0);
}

double BackgroundModel::valid_share() const {
  if (!learned_) return 0;
  return static_cast<double>(cv::countNonZero(median_ > 0)) / median_.total();
}

}  // namespace depthgrasp
