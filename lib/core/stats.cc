#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace depthgrasp {

namespace {

// Where the p-quantile of n sorted values lies: the lower order statistic's
// index and the fraction of the way to the next (numpy's linear rule).
std::pair<size_t, double> QuantilePosition(double p, size_t n) {
  const double idx = std::clamp(p, 0.0, 1.0) * static_cast<double>(n - 1);
  const size_t i = static_cast<size_t>(idx);
  return {i, idx - static_cast<double>(i)};
}

}  // namespace

std::vector<double> Percentiles(std::vector<double> v, const std::vector<double>& ps) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  std::vector<double> out;
  if (v.empty()) return std::vector<double>(ps.size(), std::numeric_limits<double>::quiet_NaN());
  std::sort(v.begin(), v.end());
  for (double p : ps) {
    const auto [i, frac] = QuantilePosition(p, v.size());
    out.push_back(i + 1 < v.size() ? v[i] + frac * (v[i + 1] - v[i]) : v.back());
  }
  return out;
}

double Percentile(std::vector<double> values, double p) {
  return Percentiles(std::move(values), {p})[0];
}

namespace {

// Percentile's interpolated quantile of finite values, found by partial
// sorting (v is reordered): the bootstrap takes thousands of them.
double QuantileInPlace(std::vector<double>& v, double p) {
  const auto [i, frac] = QuantilePosition(p, v.size());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  if (i + 1 >= v.size()) return v[i];
  const double next = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(i) + 1, v.end());
  return v[i] + frac * (next - v[i]);
}

}  // namespace

std::vector<QuantileDifference> PairedQuantileDifferences(const std::vector<double>& a,
                                                          const std::vector<double>& b,
                                                          const std::vector<double>& ps,
                                                          size_t block, int resamples,
                                                          uint32_t seed) {
  std::vector<double> x, y;  // the finite pairs
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) x.push_back(a[i]), y.push_back(b[i]);
  std::vector<QuantileDifference> out(ps.size());
  if (x.empty()) {
    for (auto& d : out) d.value = d.low = d.high = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  const size_t n = x.size();
  for (size_t k = 0; k < ps.size(); ++k) {
    std::vector<double> xs = x, ys = y;
    out[k].value = QuantileInPlace(xs, ps[k]) - QuantileInPlace(ys, ps[k]);
    out[k].low = out[k].high = out[k].value;
  }
  if (n < 2 || resamples < 2) return out;
  // At least two runs fit, so that a resample is not the sample itself.
  block = std::clamp<size_t>(block, 1, std::max<size_t>(1, n / 2));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> start(0, n - block);
  std::vector<std::vector<double>> diffs(ps.size());
  for (auto& d : diffs) d.reserve(static_cast<size_t>(resamples));
  std::vector<double> xs(n), ys(n);
  for (int r = 0; r < resamples; ++r) {
    // n pairs from runs of `block` starting anywhere (the last run cut short).
    for (size_t filled = 0; filled < n;) {
      const size_t s = start(rng);
      for (size_t j = 0; j < block && filled < n; ++j, ++filled) {
        xs[filled] = x[s + j];
        ys[filled] = y[s + j];
      }
    }
    for (size_t k = 0; k < ps.size(); ++k)
      diffs[k].push_back(QuantileInPlace(xs, ps[k]) - QuantileInPlace(ys, ps[k]));
  }
  for (size_t k = 0; k < ps.size(); ++k) {
    const std::vector<double> q = Percentiles(std::move(diffs[k]), {0.025, 0.975});
    out[k].low = q[0];
    out[k].high = q[1];
  }
  return out;
}

int DistanceBins::Index(double z_m) const {
  // Any double has a bin: distances beyond a billion bins share the last one.
  constexpr double kLast = 1e9;
  const double k = std::floor(z_m / width_m_);
  return std::isnan(k) ? 0 : static_cast<int>(std::clamp(k, -kLast, kLast));
}

void DistanceBins::Add(double z_m, double r) {
  if (!std::isfinite(z_m) || !std::isfinite(r)) return;
  auto& b = sum_sq_[Index(z_m)];
  b.first += r * r;
  ++b.second;
}

std::vector<std::pair<double, double>> DistanceBins::Rms() const {
  std::vector<std::pair<double, double>> out;
  for (const auto& [k, b] : sum_sq_)
    out.emplace_back(Centre(k), std::sqrt(b.first / static_cast<double>(b.second)));
  return out;
}

nlohmann::json RmsByDistanceJson(const std::vector<std::pair<double, double>>& bins) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [z, r] : bins) j.push_back({{"z_m", z}, {"rms_m", r}});
  return j;
}

}  // namespace depthgrasp
