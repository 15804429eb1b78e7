// Whole hand-tracker CPU time per 640x480 frame on one core (raw frame in, filtered
// thumb/index/palm/wrist out), over the synthetic pinch, open-hand and hard-cases sequences:
// median and 99th percentile, against the source paper's 30 ms per frame.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include <opencv2/core.hpp>

#include "core/stats.h"
#include "io/pgm_source.h"
#include "synth/sensor.h"
#include "synth/sequences.h"
#include "tracking/background.h"
#include "tracking/tracker.h"

namespace {

using namespace depthgrasp;

std::vector<RawFrame> Render(const std::string& scene, const Calibration& calib) {
  const auto seq = synth::MakeSequence(scene);
  const synth::KinectSensor sensor(calib, {});
  std::vector<RawFrame> frames;
  for (int64_t i = 0; i < seq->NaturalFrames(); ++i) {
    RawFrame f;
    f.index = i;
    SynthesiseTimestamps(i, 30.0, &f);
    f.depth =
        sensor.RenderDepth(seq->Frame(i, seq->NaturalFrames()).scene, static_cast<uint64_t>(i)).raw;
    frames.push_back(f);
  }
  return frames;
}

void BM_HandTracker(benchmark::State& state, const std::string& scene,
                    const TrackerOptions& options) {
  cv::setNumThreads(1);  // one core: no OpenCV worker threads to hand work to or wait for
  const Calibration calib = PresetCalibration("kinect-synth");
  const std::vector<RawFrame> frames = Render(scene, calib);
  const DepthTable table = MakeDepthTable(calib);
  std::vector<double> cpu_ms;
  for (auto _ : state) {
    auto tracker = MakeTracker(calib, options);
    for (const RawFrame& f : frames) {
      const TrackFrame t = tracker->Process(DepthFrame(f, table));
      cpu_ms.push_back(t.cpu_ms);
      benchmark::DoNotOptimize(t.points.size());
    }
  }
  const std::vector<double> q = Percentiles(cpu_ms, {0.5, 0.99});
  const double median = q[0], p99 = q[1];
  state.counters["frame_ms_median"] = median;
  state.counters["frame_ms_p99"] = p99;
  state.counters["paper_30ms_over_median"] = 30.0 / median;
  state.counters["frames"] = static_cast<double>(frames.size());
}
// The filter as one constant-velocity model with a fixed noise, for the IMM's cost.
TrackerOptions OneModel() {
  TrackerOptions o;
  o.kalman.SteadyModelOnly();
  o.kalman.adaptive_noise = false;
  return o;
}
BENCHMARK_CAPTURE(BM_HandTracker, pinch, std::string("pinch"), TrackerOptions{})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_HandTracker, pinch_one_model, std::string("pinch"), OneModel())
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_HandTracker, open_hand, std::string("open-hand"), TrackerOptions{})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_HandTracker, open_hand_one_model, std::string("open-hand"), OneModel())
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
// Fingers at the camera, an occluder, the body behind the palm, a table under
// the hand: the detector's searches beyond the nearest blob.
BENCHMARK_CAPTURE(BM_HandTracker, hard_cases, std::string("hard-cases"), TrackerOptions{})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// The background model's work per frame after learning (--background): the
// foreground mask and the check for what has left its learned place, on a
// noisy 640x480 wall at 1.5 m.
void BM_Background(benchmark::State& state, bool uncover) {
  cv::setNumThreads(1);
  BackgroundOptions o;
  o.frames = 10;
  o.uncover_frames = uncover ? 15 : 0;
  BackgroundModel m(o);
  cv::RNG rng(1);
  std::vector<cv::Mat1f> frames(16);
  for (cv::Mat1f& z : frames) {
    z.create(480, 640);
    rng.fill(z, cv::RNG::NORMAL, 1.5, 0.002);
  }
  for (int i = 0; i < o.frames; ++i) m.Learn(frames[static_cast<size_t>(i)]);
  size_t k = 0;
  for (auto _ : state) {
    const cv::Mat1f& z = frames[k++ % frames.size()];
    m.Uncover(z);
    benchmark::DoNotOptimize(m.Foreground(z).data);
  }
}
BENCHMARK_CAPTURE(BM_Background, foreground, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Background, foreground_and_uncover, true)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
