// Per-frame cost of the second source paper's applications on top of their
// tracker, on one core: the pen (closest-point tracker, background model,
// strokes and one zone) over the synthetic pen scene, the gesture recogniser
// and the arm (hand tracker) over the open-hand scene. Each reports the
// tracker's time per frame and the application's own time per frame.
#include <benchmark/benchmark.h>

#include <chrono>

#include <opencv2/core.hpp>

#include "apps/arm.h"
#include "apps/gestures.h"
#include "apps/pen.h"
#include "io/pgm_source.h"
#include "synth/sensor.h"
#include "synth/sequences.h"
#include "tracking/tracker.h"

namespace {

using namespace depthgrasp;
using Clock = std::chrono::steady_clock;

std::vector<RawFrame> Render(const std::string& scene, const Calibration& calib, int64_t frames) {
  const auto seq = synth::MakeSequence(scene);
  const synth::KinectSensor sensor(calib, {});
  const int64_t n = seq->NaturalFrames();
  std::vector<RawFrame> out;
  for (int64_t i = 0; i < std::min(frames, n); ++i) {
    RawFrame f;
    f.index = i;
    SynthesiseTimestamps(i, 30.0, &f);
    f.depth = sensor.RenderDepth(seq->Frame(i, n).scene, static_cast<uint64_t>(i)).raw;
    out.push_back(f);
  }
  return out;
}

double Us(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

void Report(benchmark::State& state, double tracker_us, double app_us, size_t frames) {
  state.counters["tracker_us_per_frame"] = tracker_us / frames;
  state.counters["app_us_per_frame"] = app_us / frames;
  state.counters["app_share_of_tracker"] = app_us / tracker_us;
}

void BM_Pen(benchmark::State& state) {
  cv::setNumThreads(1);
  const Calibration calib = PresetCalibration("kinect-synth");
  const std::vector<RawFrame> frames = Render("pen", calib, 150);
  const DepthTable table = MakeDepthTable(calib);
  TrackerOptions t;
  t.kind = "closest";
  t.background.frames = 25;
  PenOptions p;
  p.near_m = 0.5, p.far_m = 1.3;
  p.zones = {ParseZone("-0.2,-0.2,0.5,0.2,0.2,1.0", 0)};
  double tracker_us = 0, app_us = 0;
  size_t n = 0;
  for (auto _ : state) {
    auto tracker = MakeTracker(calib, t);
    PenSession pen(p, calib.depth_camera);
    for (const RawFrame& f : frames) {
      const auto t0 = Clock::now();
      const TrackFrame tf = tracker->Process(DepthFrame(f, table));
      const auto t1 = Clock::now();
      pen.Add(tf, tracker->last_depth());
      const auto t2 = Clock::now();
      tracker_us += Us(t1 - t0), app_us += Us(t2 - t1), ++n;
    }
    benchmark::DoNotOptimize(pen.Finish().size());
  }
  Report(state, tracker_us, app_us, n);
}
BENCHMARK(BM_Pen)->Unit(benchmark::kMillisecond)->Iterations(3);

// The hand tracker's frames, tracked once, then fed to the gesture recogniser
// and the arm: their cost is timed alone.
void BM_GesturesAndArm(benchmark::State& state) {
  cv::setNumThreads(1);
  const Calibration calib = PresetCalibration("kinect-synth");
  const std::vector<RawFrame> frames = Render("open-hand", calib, 150);
  const DepthTable table = MakeDepthTable(calib);
  double tracker_us = 0;
  std::vector<TrackFrame> tracked;
  {
    auto tracker = MakeTracker(calib, {});
    for (const RawFrame& f : frames) {
      const auto t0 = Clock::now();
      tracked.push_back(tracker->Process(DepthFrame(f, table)));
      tracker_us += Us(Clock::now() - t0);
    }
  }
  double gestures_us = 0, arm_us = 0;
  size_t n = 0;
  for (auto _ : state) {
    GestureRecognizer g({});
    ArmSession arm({}, {});
    for (const TrackFrame& f : tracked) {
      const auto t0 = Clock::now();
      g.Add(GestureInputFrom(f));
      const auto t1 = Clock::now();
      arm.Follow(f.frame, f.device_ts, f.t_s, f.points.at("palm_center").FilteredPosition());
      const auto t2 = Clock::now();
      gestures_us += Us(t1 - t0), arm_us += Us(t2 - t1), ++n;
    }
    benchmark::DoNotOptimize(g.events().size() + arm.rows().size());
  }
  const double per_run = static_cast<double>(n) / tracked.size();
  state.counters["tracker_us_per_frame"] = tracker_us / tracked.size();
  state.counters["gestures_us_per_frame"] = gestures_us / n;
  state.counters["arm_us_per_frame"] = arm_us / n;
  state.counters["gestures_share_of_tracker"] = gestures_us / per_run / tracker_us;
  state.counters["arm_share_of_tracker"] = arm_us / per_run / tracker_us;
}
BENCHMARK(BM_GesturesAndArm)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
