// Intrinsics calibration time for 20 views: depthgrasp's Ceres fit
// (CalibrateIntrinsics: initial guess, joint fit, outlier-view check, refit,
// covariance) against OpenCV 4.6 calibrateCamera (the same 5-coefficient model)
// on the same detected corners, one core. Views: the synthetic sensor's IR
// chessboard captures (8x6 corners, 0.5-2 m).
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "calibration/intrinsics.h"
#include "synth/chessboard.h"
#include "synth/sensor.h"

namespace {

using namespace depthgrasp;

struct Views {
  std::vector<calibration::View> views;
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> images;
};

const Views& TwentyViews() {
  static const Views v = [] {
    Views out;
    const Calibration calib = PresetCalibration("kinect-synth");
    synth::ChessboardOptions o;
    o.views = 24;  // poses to spare: a board may go undetected
    const synth::KinectSensor sensor(calib, {});
    calibration::BoardSpec board;
    for (const synth::BoardPose& pose : synth::ChessboardPoses(o, calib, 7)) {
      const cv::Mat1b ir = sensor.RenderIr(synth::ChessboardScene(o, pose), 11);
      calibration::View view{"v" + std::to_string(out.views.size()),
                             calibration::DetectChessboard(ir, board)};
      if (view.corners.empty() || out.views.size() == 20) continue;
      out.views.push_back(view);
      out.objects.push_back(board.ObjectPoints());
      out.images.push_back(view.corners);
    }
    return out;
  }();
  return v;
}

void BM_DepthgraspCeres(benchmark::State& state) {
  cv::setNumThreads(1);
  const Views& v = TwentyViews();
  double rms = 0;
  for (auto _ : state) {
    const auto r = calibration::CalibrateIntrinsics(v.views, calibration::BoardSpec{}, {640, 480});
    rms = r.rms_px;
    benchmark::DoNotOptimize(r.camera.fx);
  }
  state.counters["views"] = static_cast<double>(v.views.size());
  state.counters["rms_px"] = rms;
}
BENCHMARK(BM_DepthgraspCeres)->Unit(benchmark::kMillisecond);

void BM_OpenCvCalibrateCamera(benchmark::State& state) {
  cv::setNumThreads(1);
  const Views& v = TwentyViews();
  double rms = 0;
  for (auto _ : state) {
    cv::Mat K, D;
    std::vector<cv::Mat> rv, tv;
    rms = cv::calibrateCamera(v.objects, v.images, {640, 480}, K, D, rv, tv);
    benchmark::DoNotOptimize(K.data);
  }
  state.counters["views"] = static_cast<double>(v.views.size());
  state.counters["rms_px"] = rms;
}
BENCHMARK(BM_OpenCvCalibrateCamera)->Unit(benchmark::kMillisecond);

// OpenCV with its standard deviations (calibrateCamera with stdDeviations), like the Ceres fit's
// covariance.
void BM_OpenCvCalibrateCameraExtended(benchmark::State& state) {
  cv::setNumThreads(1);
  const Views& v = TwentyViews();
  for (auto _ : state) {
    cv::Mat K, D, sdi, sde, per_view;
    std::vector<cv::Mat> rv, tv;
    benchmark::DoNotOptimize(
        cv::calibrateCamera(v.objects, v.images, {640, 480}, K, D, rv, tv, sdi, sde, per_view));
  }
}
BENCHMARK(BM_OpenCvCalibrateCameraExtended)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
