// Period jitter of live mode's 1 kHz haptic loop (RunPeriodicLoop: absolute
// deadlines with sleep_until) against the naive loop it replaces (work, then
// sleep_for 1 ms), each stepping the real grasp simulation with both fingers
// holding the cube through HapticDriver, as live mode does. Wall-clock
// measurements: run on an otherwise idle machine.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "haptics/driver.h"

namespace {

using namespace depthgrasp;

std::unique_ptr<haptics::HapticDriver> HoldingDriver() {
  haptics::SimulationOptions o;
  o.cube_start_m = {0, 0, 0.7};
  o.floor_point_m = {0, 1.0, 0.7};
  auto d = std::make_unique<haptics::HapticDriver>(o, haptics::HapticOutputs{});
  const double x = 0.05 + o.finger_radius_m - 0.03;
  d->Measure(PointState{0.0, {x, 0, 0.7}, {0, 0, 0}}, PointState{0.0, {-x, 0, 0.7}, {0, 0, 0}});
  return d;
}

void Report(benchmark::State& state, const std::vector<double>& periods) {
  const haptics::PeriodStatistics s = haptics::SummarisePeriods(periods, 1.1e-3);
  state.counters["period_mean_us"] = s.mean_us;
  state.counters["period_std_us"] = s.std_us;
  state.counters["period_p99_us"] = s.p99_us;
  state.counters["period_max_us"] = s.max_us;
  state.counters["late_over_1.1ms"] = s.late_share;
  state.counters["steps"] = static_cast<double>(periods.size());
}

constexpr double kSeconds = 3.0;

void BM_PeriodicLoopDeadlines(benchmark::State& state) {
  for (auto _ : state) {
    auto driver = HoldingDriver();
    std::atomic<bool> stop{false};
    std::thread timer([&] {
      std::this_thread::sleep_for(std::chrono::duration<double>(kSeconds));
      stop = true;
    });
    const std::vector<double> periods =
        haptics::RunPeriodicLoop(0.001, stop, [&] { driver->Step(); });
    timer.join();
    Report(state, periods);
  }
}
BENCHMARK(BM_PeriodicLoopDeadlines)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_NaiveSleepForLoop(benchmark::State& state) {
  for (auto _ : state) {
    auto driver = HoldingDriver();
    std::vector<double> periods;
    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
           kSeconds) {
      driver->Step();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const auto now = std::chrono::steady_clock::now();
      periods.push_back(std::chrono::duration<double>(now - last).count());
      last = now;
    }
    Report(state, periods);
  }
}
BENCHMARK(BM_NaiveSleepForLoop)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
