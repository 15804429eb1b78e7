// Synthetic Kinect frames per second for the hand scenes (one core): the full
// sensor model (tiled ray casting, projector shadows, noise, quantisation)
// against brute-force ray casting of the same scene's depth alone (every shape
// tested at every pixel), the peer that the tiles replace.
#include <benchmark/benchmark.h>

#include "camera/calibration.h"
#include "synth/sensor.h"
#include "synth/sequences.h"

namespace {

using namespace depthgrasp;
using namespace depthgrasp::synth;

const Calibration& Calib() {
  static const Calibration c = PresetCalibration("kinect-synth");
  return c;
}

SequenceFrame SceneFor(const std::string& name) {
  const auto seq = MakeSequence(name);
  return seq->Frame(seq->NaturalFrames() / 2, seq->NaturalFrames());
}

void BM_SensorFrame(benchmark::State& state, const std::string& scene) {
  const KinectSensor sensor(Calib(), {});
  const SequenceFrame f = SceneFor(scene);
  uint64_t seed = 0;
  for (auto _ : state) {
    DepthRender r = sensor.RenderDepth(f.scene, ++seed);
    benchmark::DoNotOptimize(r.raw.data);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["shapes"] = static_cast<double>(f.scene.shapes.size());
}
BENCHMARK_CAPTURE(BM_SensorFrame, open_hand, std::string("open-hand"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SensorFrame, pinch, std::string("pinch"))->Unit(benchmark::kMillisecond);

void BM_BruteForceDepth(benchmark::State& state, const std::string& scene) {
  const View view(Calib().depth_camera, Rigid3d());
  const SequenceFrame f = SceneFor(scene);
  cv::Mat1f z(480, 640);
  for (auto _ : state) {
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        Hit hit;
        z(v, u) = f.scene.IntersectAll(view.origin(), view.Ray(u, v), 1e-6, 1e9, &hit)
                      ? static_cast<float>(hit.t)
                      : NAN;
      }
    benchmark::DoNotOptimize(z.data);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_BruteForceDepth, open_hand, std::string("open-hand"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BruteForceDepth, pinch, std::string("pinch"))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
