// Order statistics and distance bins shared by the trackers' timings, the
// evaluation, the calibration fits and the benchmarks.
#pragma once

#include <cstdint>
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
