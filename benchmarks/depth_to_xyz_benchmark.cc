// Raw Kinect frame -> metric XYZ, one frame per iteration, on one core, against:
// a naive per-pixel std::tan loop, OpenCV's cv::rgbd::depthTo3d on millimetre
// input (its own work only: the input is prepared outside the timed loop), and a
// memcpy of the same input and output bytes (the memory floor).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "office_frame.h"

namespace {

using namespace depthgrasp;

struct Fixture {
  Calibration calib = PresetCalibration("paper");
  cv::Mat1w raw;
  std::string source;
  Fixture() { raw = bench::OfficeFrame(calib, &source); }
};

const Fixture& Data() {
  static const Fixture f;
  return f;
}

void SetBytes(benchmark::State& state) {
  state.SetItemsProcessed(state.iterations() * 640 * 480);
  state.SetBytesProcessed(state.iterations() * (640 * 480 * (2 + 12)));
}

// The fixture's frame through `table`, once per iteration.
void RawToXyzThrough(benchmark::State& state, const DepthTable& table) {
  const Fixture& d = Data();
  const BackProjector bp(d.calib.depth_camera);
  cv::Mat3f xyz;
  for (auto _ : state) {
    bp.RawToXyz(d.raw, table, &xyz);
    benchmark::DoNotOptimize(xyz.data);
    benchmark::ClobberMemory();
  }
  SetBytes(state);
  state.SetLabel(d.source);
}

void BM_Depthgrasp_RawToXyz(benchmark::State& state) {
  RawToXyzThrough(state, DepthTable(*Data().calib.depth_model));
}
BENCHMARK(BM_Depthgrasp_RawToXyz);

// The same frame through a calibration with Herrera's disparity distortion:
// one multiply-add per pixel on tabulated inverse depth and decay, and a
// reciprocal (target: at most 1.5x the uncorrected path).
void BM_Depthgrasp_RawToXyz_DisparityDistortion(benchmark::State& state) {
  const Fixture& d = Data();
  RawToXyzThrough(state, DepthTable(*d.calib.depth_model,
                                    HerreraLikeDistortion({d.raw.cols, d.raw.rows}, 4.0)));
}
BENCHMARK(BM_Depthgrasp_RawToXyz_DisparityDistortion);

void BM_NaiveTanLoop(benchmark::State& state) {
  const Fixture& d = Data();
  const auto& c = d.calib.depth_camera;
  const auto& m = static_cast<const TangentDepthModel&>(*d.calib.depth_model);
  cv::Mat3f xyz(480, 640);
  for (auto _ : state) {
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const uint16_t r = d.raw(v, u);
        float z = NAN;
        if (r < 2047) {
          const double a = m.h_rad * r + m.l_rad;
          if (a < M_PI_2) z = static_cast<float>(m.k_m * std::tan(a) - m.o_m);
        }
        xyz(v, u) = cv::Vec3f(static_cast<float>((u - c.cx) * z / c.fx),
                              static_cast<float>((v - c.cy) * z / c.fy), z);
      }
    benchmark::DoNotOptimize(xyz.data);
    benchmark::ClobberMemory();
  }
  SetBytes(state);
}
BENCHMARK(BM_NaiveTanLoop);

void BM_OpenCv_DepthTo3d_Millimetres(benchmark::State& state) {
  const Fixture& d = Data();
  cv::setNumThreads(1);
  const DepthTable table(*d.calib.depth_model);
  cv::Mat1w mm(480, 640);
  for (int i = 0; i < 640 * 480; ++i) {
    const float z = table[d.raw(i)];
    mm(i) = std::isfinite(z) ? static_cast<uint16_t>(std::lround(z * 1000)) : 0;
  }
  const cv::Mat K(d.calib.depth_camera.K());
  cv::Mat xyz;
  for (auto _ : state) {
    cv::rgbd::depthTo3d(mm, K, xyz);
    benchmark::DoNotOptimize(xyz.data);
    benchmark::ClobberMemory();
  }
  SetBytes(state);
}
BENCHMARK(BM_OpenCv_DepthTo3d_Millimetres);

void BM_MemcpyFloor(benchmark::State& state) {
  const Fixture& d = Data();
  std::vector<uint16_t> in_copy(640 * 480);
  std::vector<float> out_src(640 * 480 * 3, 1.0f), out(640 * 480 * 3);
  for (auto _ : state) {
    std::memcpy(in_copy.data(), d.raw.data, in_copy.size() * sizeof(uint16_t));
    std::memcpy(out.data(), out_src.data(), out.size() * sizeof(float));
    benchmark::DoNotOptimize(in_copy.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  SetBytes(state);
}
BENCHMARK(BM_MemcpyFloor);

}  // namespace

// The ray grid of a distorted camera (RGBDemo's IR lens, 640x480): built once
// per BackProjector, against OpenCV's undistortPoints over the same pixels with
// the same termination (100 iterations or 1e-14).
void BM_Depthgrasp_RayGrid(benchmark::State& state) {
  const PinholeCamera cam = PresetCalibration("rgbdemo").depth_camera;
  for (auto _ : state) {
    const BackProjector bp(cam);
    benchmark::DoNotOptimize(bp.rays().data);
  }
  state.SetItemsProcessed(state.iterations() * cam.width * cam.height);
}
BENCHMARK(BM_Depthgrasp_RayGrid)->Unit(benchmark::kMillisecond);

void BM_OpenCv_UndistortPoints(benchmark::State& state) {
  const PinholeCamera cam = PresetCalibration("rgbdemo").depth_camera;
  std::vector<cv::Point2d> pixels, out;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) pixels.emplace_back(u, v);
  const cv::Mat K(cam.K()), D = cam.DistortionMat();
  for (auto _ : state) {
    cv::undistortPoints(
        pixels, out, K, D, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * cam.width * cam.height);
}
BENCHMARK(BM_OpenCv_UndistortPoints)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
