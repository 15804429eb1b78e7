#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace depthgrasp {

std::vector<double> Percentiles(std::vector<double> v, const std::vector<double>& ps) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  std::vector<double> out;
  if (v.empty()) return std::vector<double>(ps.size(), std::numeric_limits<double>::quiet_NaN());
  std::sort(v.begin(), v.end());
  for (double p : ps) {
    const double idx = std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
    const size_t i = static_cast<size_t>(idx);
    out.push_back(i + 1 < v.size() ? v[i] + (idx - static_cast<double>(i)) * (v[i + 1] - v[i])
                                   : v.back());
  }
  return out;
}

double Percentile(std::vector<double> values, double p) {
  return Percentiles(std::move(values), {p})[0];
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
