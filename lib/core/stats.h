// Order statistics and distance bins shared by the trackers' timings, the
// evaluation, the calibration fits and the benchmarks.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace depthgrasp {

// The p-quantile (p in [0, 1]) with linear interpolation between order
// statistics (numpy's default); NaN for no values. Non-finite values are left out.
double Percentile(std::vector<double> values, double p);
// Several quantiles of one sample, sorted once.
std::vector<double> Percentiles(std::vector<double> values, const std::vector<double>& ps);

// The p-quantile as one of the values, for robust estimates inside the
// algorithms (medians of residuals, depths in a window): the value of rank
// round(p (n - 1)), so the median of an even count is the upper of the middle
// two. Found by a partial sort that reorders [begin, end) in place (no copy,
// no interpolation: the per-frame paths take thousands). The range must be
// non-empty and hold no NaN. Percentile is for the figures reported.
template <typename It>
typename std::iterator_traits<It>::value_type OrderStatistic(It begin, It end, double p) {
  const auto n = static_cast<double>(std::distance(begin, end));
  const It k = begin + static_cast<std::ptrdiff_t>(std::clamp(p, 0.0, 1.0) * (n - 1) + 0.5);
  std::nth_element(begin, k, end);
  return *k;
}
template <typename T>
T OrderStatistic(std::vector<T>& v, double p) {
  return OrderStatistic(v.begin(), v.end(), p);
}

// The difference of a quantile between two paired samples, a[i] - b[i] taken
// from the same moment (one frame's filtered and raw error), with a 95 %
// interval. The interval comes from a moving-block bootstrap: the pairs are
// resampled in runs of `block` consecutive ones (at most half of them), so
// errors correlated over time (a bias that drifts with the pose) do not
// narrow it as if every pair were independent. Pairs with a non-finite value
// are left out; with one pair left, the interval is the difference itself,
// with none all is NaN.
struct QuantileDifference {
  double value = 0;          // Percentile(a, p) - Percentile(b, p)
  double low = 0, high = 0;  // its 95 % interval
};
// One result per p in `ps`, all from the same resamples. Deterministic: the
// resamples are drawn from `seed`.
std::vector<QuantileDifference> PairedQuantileDifferences(const std::vector<double>& a,
                                                          const std::vector<double>& b,
                                                          const std::vector<double>& ps,
                                                          size_t block, int resamples = 2000,
                                                          uint32_t seed = 1);

// Residuals binned by distance: bins [k w, (k + 1) w), reported at their centres.
class DistanceBins {
 public:
  explicit DistanceBins(double width_m) : width_m_(width_m) {}
  int Index(double z_m) const;
  double Centre(int index) const { return (index + 0.5) * width_m_; }
  void Add(double z_m, double residual_m);
  // (bin centre in m, RMS residual in m) for every non-empty bin, nearest first.
  std::vector<std::pair<double, double>> Rms() const;

 private:
  double width_m_;
  std::map<int, std::pair<double, int64_t>> sum_sq_;
};

// [{"z_m": centre, "rms_m": rms}, ...] for a DistanceBins::Rms() result.
nlohmann::json RmsByDistanceJson(const std::vector<std::pair<double, double>>& bins);

}  // namespace depthgrasp
