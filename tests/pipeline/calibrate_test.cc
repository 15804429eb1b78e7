// The calibrate command end to end on synthetic chessboard captures: the
// intrinsics, the depth-to-RGB pose and the files it writes.
#include "pipeline/calibrate.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration/intrinsics.h"
#include "core/error.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp::calibration {
namespace {

using test::TempDir;

// The angle of the rotation a b^T (radians), from its trace.
double RotationAngleBetween(const cv::Matx33d& a, const cv::Matx33d& b) {
  const cv::Matx33d d = a * b.t();
  return std::acos(std::clamp((d(0, 0) + d(1, 1) + d(2, 2) - 1) / 2, -1.0, 1.0));
}

// Where a depth pixel's point lands in the RGB image through `fit`, against where
// it lands through `truth`: the largest difference (RGB pixels) over the central
// 80 % of the depth image at 0.6, 1 and 2 m.
double RegistrationErrorPx(const Calibration& fit, const Calibration& truth) {
  auto rgb_pixel = [](const Calibration& c, double u, double v, double z) {
    const cv::Point2d n = c.depth_camera.Unproject({u, v});
    const cv::Vec3d p = c.depth_from_rgb.Inverse() * cv::Vec3d(n.x * z, n.y * z, z);
    return c.rgb_camera->Project({p[0], p[1], p[2]});
  };
  double worst = 0;
  for (double z : {0.6, 1.0, 2.0})
    for (double v = 48; v <= 432; v += 16)
      for (double u = 64; u <= 576; u += 16)
        worst = std::max(worst, cv::norm(rgb_pixel(fit, u, v, z) - rgb_pixel(truth, u, v, z)));
  return worst;
}

// The acceptance capture set: 40 views of a 10x7 board (40 mm squares) at
// 0.45-1 m, tilted up to 55 degrees, IR and RGB images through the default
// sensor (RGBDemo's intrinsics, distortion and extrinsics). `calibrate --layout
// ir` recovers both cameras' focal lengths and principal points within 0.2 px
// and the depth-to-RGB translation within 2 mm. The corners are unbiased (mean
// offset from the true projections about 0.002 px), so the errors are the fit's
// noise: their standard deviations are 0.05-0.11 px here, and each error must
// also lie within 3 of them. Distortion: its five coefficients within their
// covariance (Mahalanobis distance); k1, k2 and k3 move together, so one
// unlucky direction puts all three near 2.8 sigma for the RGB camera of this
// set (seeds 1-6 give 0.05-1.96 sigma). The lens as a whole (intrinsics and
// distortion): every pixel's true ray lands within 0.2 px RMS and 0.3 px at
// worst of that pixel wherever the boards were seen (seeds 1-7: 0.06-0.17 px
// RMS, 0.08-0.21 px at worst).
TEST(Calibrate, AcceptanceSetWithinTwoTenthsOfAPixel) {
  DG_RELEASE_ONLY();
  TempDir dir;
  const Calibration truth = PresetCalibration("kinect-synth");
  synth::SynthOptions s;
  s.scene = "chessboard";
  s.frames = 40;
  s.seed = 7;
  s.board.cols = 10;
  s.board.rows = 7;
  s.board.min_distance_m = 0.45;
  s.board.max_distance_m = 1.0;
  s.board.max_tilt_deg = 55;
  s.output = dir / "cb";
  synth::RunSynth(s);
  CalibrateOptions o;
  o.captures = s.output;
  o.layout = "ir";
  o.board.cols = 10;
  o.board.rows = 7;
  o.output = dir / "cal" / "calibration.yaml";
  const CalibrateReport r = RunCalibrate(o);
  ASSERT_TRUE(r.stereo.has_value());
  EXPECT_GE(r.stereo->shared_views, 35);
  EXPECT_TRUE(r.stereo->inconsistent.empty());
  auto check_camera = [](const IntrinsicsResult& got,
                         const std::vector<std::vector<cv::Point2f>>& corners,
                         const PinholeCamera& want, const std::string& which) {
    int used = 0;
    for (const auto& v : got.views) used += v.used ? 1 : 0;
    EXPECT_GE(used, 35) << which;
    EXPECT_LT(got.rms_px, 0.1) << which;
    const PinholeCamera& fit = got.camera;
    const double values[4] = {fit.fx, fit.fy, fit.cx, fit.cy},
                 exact[4] = {want.fx, want.fy, want.cx, want.cy};
    const char* names[4] = {"fx", "fy", "cx", "cy"};
    for (int k = 0; k < 4; ++k) {
      const double sigma = got.stddev[static_cast<size_t>(k)];
      EXPECT_NEAR(values[k], exact[k], 0.2) << which << " " << names[k];
      EXPECT_GT(sigma, 0.0) << which << " " << names[k];
      EXPECT_LT(sigma, 0.2) << which << " " << names[k];
      EXPECT_NEAR(values[k], exact[k], 3 * sigma) << which << " " << names[k];
    }
    // Distortion k1 k2 p1 p2 k3 (covariance rows 4-8): d^2 = e' C^-1 e follows a
    // chi-square law with 5 degrees of freedom; 20.5 is its 99.9th percentile.
    cv::Matx<double, 5, 5> C;
    cv::Matx<double, 5, 1> e;
    for (int i = 0; i < 5; ++i) {
      e(i) = fit.distortion[static_cast<size_t>(i)] - want.distortion[static_cast<size_t>(i)];
      for (int j = 0; j < 5; ++j)
        C(i, j) = got.covariance[static_cast<size_t>((4 + i) * 9 + 4 + j)];
    }
    const double d2 = (e.t() * C.inv(cv::DECOMP_SVD) * e)(0);
    EXPECT_LT(d2, 20.5) << which << " distortion";
    std::printf("%s: distortion error d^2 = %.2f (chi-square, 5 degrees of freedom)\n",
                which.c_str(), d2);
    // The lens as a whole: where the fitted camera puts each pixel's true ray,
    // over the part of the image the boards covered (the hull of the corners).
    std::vector<cv::Point2f> seen, hull;
    for (size_t i = 0; i < got.views.size(); ++i)
      if (got.views[i].used) seen.insert(seen.end(), corners[i].begin(), corners[i].end());
    cv::convexHull(seen, hull);
    double worst = 0, sum = 0;
    int n = 0;
    for (int v = 0; v < want.height; v += 4)
      for (int u = 0; u < want.width; u += 4) {
        if (cv::pointPolygonTest(hull, cv::Point2f(static_cast<float>(u), static_cast<float>(v)),
                                 false) < 0)
          continue;
        const cv::Point2d ray = want.Unproject({static_cast<double>(u), static_cast<double>(v)});
        const double e = cv::norm(fit.Project({ray.x, ray.y, 1.0}) - cv::Point2d(u, v));
        worst = std::max(worst, e), sum += e * e, ++n;
      }
    ASSERT_GT(n, 0.4 * (want.width / 4) * (want.height / 4))
        << which;  // the boards covered 40 % of the image or more
    EXPECT_LT(std::sqrt(sum / n), 0.2) << which;
    EXPECT_LT(worst, 0.3) << which;
    std::printf("%s: rays land within %.3f px RMS, %.3f px at worst, over %d pixels\n",
                which.c_str(), std::sqrt(sum / n), worst, n);
  };
  // The corners each camera found, again (the report keeps poses, not corners).
  auto corners_of = [&](const std::string& suffix) {
    std::vector<std::vector<cv::Point2f>> out;
    for (int i = 0; i < s.frames; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%04d%s", i, suffix.c_str());
      out.push_back(
          DetectChessboard(cv::imread((s.output / name).string(), cv::IMREAD_GRAYSCALE), o.board));
    }
    return out;
  };
  check_camera(r.stereo->depth, corners_of("-ir.png"), truth.depth_camera, "depth camera");
  check_camera(r.stereo->rgb, corners_of("-c1.png"), *truth.rgb_camera, "RGB camera");
  // The calibration written: both cameras and the depth-from-RGB pose.
  const Calibration fit = ReadCalibration(o.output);
  EXPECT_DOUBLE_EQ(fit.depth_camera.fx, r.intrinsics.camera.fx);
  ASSERT_TRUE(fit.rgb_camera);
  EXPECT_DOUBLE_EQ(fit.rgb_camera->fx, r.stereo->rgb.camera.fx);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(fit.depth_from_rgb.t[k], truth.depth_from_rgb.t[k], 0.002) << "axis " << k;
    EXPECT_NEAR(fit.depth_from_rgb.t[k], truth.depth_from_rgb.t[k],
                4 * r.stereo->extrinsic_stddev[static_cast<size_t>(3 + k)] + 1e-5)
        << "axis " << k;
  }
  EXPECT_LT(RotationAngleBetween(fit.depth_from_rgb.R, truth.depth_from_rgb.R), 1e-3);
  const double registration = RegistrationErrorPx(fit, truth);
  EXPECT_LT(registration, 0.4);
  std::printf("depth-to-RGB registration: within %.2f px of the truth's\n", registration);
}

// The ir layout with RGB images beside the IR ones, end to end on a small set
// of the default 8x6 board (numbered from either end by the two cameras): the
// calibration written has both cameras and the depth-from-RGB pose.
TEST(Calibrate, IrLayoutWithRgbImagesCalibratesBothCameras) {
  TempDir dir;
  synth::SynthOptions s;
  s.scene = "chessboard";
  s.frames = 10;
  s.board.min_distance_m = 0.5;
  s.board.max_distance_m = 1.2;
  s.board.max_tilt_deg = 45;
  s.output = dir / "cb";
  synth::RunSynth(s);
  CalibrateOptions o;
  o.captures = s.output;
  o.output = dir / "calibration.yaml";
  const CalibrateReport r = RunCalibrate(o);
  ASSERT_TRUE(r.stereo.has_value());
  EXPECT_GE(r.stereo->shared_views, 8);
  EXPECT_TRUE(r.stereo->inconsistent.empty());
  const Calibration fit = ReadCalibration(o.output), truth = PresetCalibration("kinect-synth");
  ASSERT_TRUE(fit.rgb_camera);
  EXPECT_NEAR(fit.rgb_camera->fx, truth.rgb_camera->fx, 1.5);
  EXPECT_NEAR(fit.rgb_camera->cy, truth.rgb_camera->cy, 1.5);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(fit.depth_from_rgb.t[k], truth.depth_from_rgb.t[k], 0.002) << "axis " << k;
  EXPECT_LT(RotationAngleBetween(fit.depth_from_rgb.R, truth.depth_from_rgb.R), 3e-3);
  EXPECT_NE(r.BriefReport().find("RGB camera from"), std::string::npos);
  EXPECT_TRUE(r.ToJson().contains("stereo"));
  // What the calibration is for: depth pixels registered to the RGB image.
  // Over the central 80 % of the depth image that these ten boards covered
  // (at the image corners, beyond them, the fitted distortion is extrapolated:
  // up to 3 px there).
  const double worst = RegistrationErrorPx(fit, truth);
  EXPECT_LT(worst, 0.75);
  std::printf("depth-to-RGB registration: within %.2f px of the truth's\n", worst);

  // The calibration, its report and its figure appear together, with nothing
  // staged left beside them; none is replaced without overwrite, even when the
  // calibration itself is gone.
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"calibration.yaml", "calibration_report.json",
                                             "calibration_report.png", "cb"}));
  std::filesystem::remove(o.output);
  test::ExpectThrowWith<UsageError>([&] { RunCalibrate(o); },
                                    {"calibration_report.json", "--overwrite"});
  EXPECT_FALSE(std::filesystem::exists(o.output));
  o.overwrite = true;
  RunCalibrate(o);
  EXPECT_TRUE(std::filesystem::exists(o.output));
}

}  // namespace
}  // namespace depthgrasp::calibration
