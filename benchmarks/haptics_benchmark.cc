// Simulated seconds per wall-clock second of the grasp simulation at 1 kHz with
// both fingers holding the cube (two proxy contacts every step), one core.
// Real time (1x) is what a haptic loop must sustain.
#include <benchmark/benchmark.h>

#include "haptics/simulation.h"

namespace {

using namespace depthgrasp::haptics;

void BM_GraspStepTwoContacts(benchmark::State& state) {
  SimulationOptions o;
  o.cube_start_m = {0, 0, 0.7};
  o.floor_point_m = {0, 1.0, 0.7};
  GraspSimulation sim(o);
  const double x = 0.05 + o.finger_radius_m - 0.03;
  int64_t steps = 0;
  for (auto _ : state) {
    const ForceSample s = sim.Step(cv::Vec3d(x, 0, 0.7), cv::Vec3d(-x, 0, 0.7));
    benchmark::DoNotOptimize(s.cube_m);
    ++steps;
  }
  // Simulated time per wall time = items per second * step.
  state.counters["real_time_factor"] =
      benchmark::Counter(static_cast<double>(steps) * o.step_s, benchmark::Counter::kIsRate);
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_GraspStepTwoContacts);

}  // namespace

BENCHMARK_MAIN();
