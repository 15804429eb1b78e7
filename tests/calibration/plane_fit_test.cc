// The RGB capture layout on synthetic captures with a known answer: the depth
// camera never sees the corners; its intrinsics, its pose relative to the RGB
// camera and the depth model come from the panel planes alone.
#include "calibration/plane_fit.h"

#include <opencv2/calib3d.hpp>

#include "camera/calibration.h"
#include "core/error.h"
#include "pipeline/calibrate.h"
#include "synth/recording.h"
#include "synth/sensor.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

TEST(PlaneFit, RgbLayoutRecoversDepthCameraExtrinsicsAndDepthModel) {
  TempDir dir;
  synth::SynthOptions s;
  s.scene = "chessboard";
  s.frames = 20;
  s.output = dir / "cb";
  synth::RunSynth(s);
  CalibrateOptions o;
  o.captures = s.output;
  o.layout = "rgb";
  o.output = dir / "cal" / "calibration.yaml";
  // The nominal start (RGBDemo's Kinect), not the rendering's truth.
  o.initial = "preset:rgbdemo";
  const CalibrateReport r = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  const Calibration truth = PresetCalibration("kinect-synth");
  ASSERT_TRUE(fit.rgb_camera);
  // The RGB camera from its corners.
  EXPECT_NEAR(fit.rgb_camera->fx, truth.rgb_camera->fx, 1.5);
  EXPECT_NEAR(fit.rgb_camera->cy, truth.rgb_camera->cy, 1.5);
  // Depth intrinsics from planes: within 0.3 % in focal length, 1.5 px in principal point.
  EXPECT_NEAR(fit.depth_camera.fx, truth.depth_camera.fx, 0.003 * truth.depth_camera.fx);
  EXPECT_NEAR(fit.depth_camera.fy, truth.depth_camera.fy, 0.003 * truth.depth_camera.fy);
  EXPECT_NEAR(fit.depth_camera.cx, truth.depth_camera.cx, 1.5);
  EXPECT_NEAR(fit.depth_camera.cy, truth.depth_camera.cy, 1.5);
  // The depth-from-RGB translation within 2 mm on every axis, the rotation within 3 mrad.
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(fit.depth_from_rgb.t[k], truth.depth_from_rgb.t[k], 0.002) << "axis " << k;
  cv::Vec3d dr;
  cv::Rodrigues(fit.depth_from_rgb.R * truth.depth_from_rgb.R.t(), dr);
  EXPECT_LT(cv::norm(dr), 0.003);
  // The depth model within 0.5 % of the truth over the working range (0.58-1.8 m).
  for (int raw = 500; raw <= 950; raw += 50) {
    const double want = truth.depth_model->RawToMetres(static_cast<uint16_t>(raw));
    EXPECT_NEAR(fit.depth_model->RawToMetres(static_cast<uint16_t>(raw)), want, 0.005 * want)
        << "raw " << raw;
  }
  // Plane residuals at the sensor's noise (a few mm over 0.5-2 m), with standard deviations.
  ASSERT_TRUE(r.depth.has_value());
  EXPECT_LT((*r.depth)["rms_m"].get<double>(), 0.006);
  EXPECT_GT((*r.depth)["stddev"]["tx_m"].get<double>(), 0.0);
  // The summary names what each camera's figures are; the figure is written whole.
  EXPECT_NE(r.BriefReport().find("RGB camera fx"), std::string::npos) << r.BriefReport();
  EXPECT_NE(r.BriefReport().find("depth camera from the panel planes fx"), std::string::npos)
      << r.BriefReport();
  EXPECT_TRUE(fs::exists(dir / "cal" / "calibration_report.png"));
  EXPECT_FALSE(fs::exists(dir / "cal" / "calibration_report.tmp.png"));
}

// Herrera, Kannala and Heikkila's own captures (a real Kinect, 1280x1024 RGB).
// Checked against the hardware: inverse disparity is 1/z = (d_off - raw) /
// (8 f b), so c1 = -1 / (8 fx b) gives the projector-to-IR-camera baseline b,
// 7.5 cm on every Kinect v1 (its zero_plane_info dcmos_emitter_distance); the
// RGB camera sits about 2.5 cm from the IR camera along x.
TEST(PlaneFit, HerreraCapturesMatchTheKinectsGeometry) {
  DG_RELEASE_ONLY();
  DG_REQUIRE_DATASET(captures, "herrera-dcct-original");
  TempDir dir;
  CalibrateOptions o;
  o.captures = captures;
  o.layout = "rgb";
  o.output = dir / "calibration.yaml";
  const CalibrateReport r = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  int used = 0, pose_only = 0;
  for (const auto& v : r.intrinsics.views) used += v.used ? 1 : 0, pose_only += v.pose_only ? 1 : 0;
  EXPECT_GE(used, 35);
  EXPECT_LT(r.intrinsics.rms_px, 0.3);
  // The far views (boards under 1 % of the image) still give the depth fit their poses.
  EXPECT_GE(pose_only, 10);
  ASSERT_TRUE(r.depth.has_value());
  EXPECT_GT((*r.depth)["rms_by_distance"].back()["z_m"].get<double>(), 3.0);
  const auto* model = dynamic_cast<const InverseDisparityDepthModel*>(fit.depth_model.get());
  ASSERT_NE(model, nullptr);
  const double baseline_m = -1.0 / (8.0 * model->c1_per_m * fit.depth_camera.fx);
  EXPECT_NEAR(baseline_m, 0.075, 0.003);
  EXPECT_NEAR(fit.depth_from_rgb.t[0], 0.025, 0.004);
  EXPECT_LT(std::abs(fit.depth_from_rgb.t[1]), 0.01);
  EXPECT_LT(std::abs(fit.depth_from_rgb.t[2]), 0.01);
  // Near the sensor the panel is flat to within a few millimetres.
  EXPECT_LT((*r.depth)["rms_by_distance"].front()["rms_m"].get<double>(), 0.006);
  // From 1.5 m on, the residual is the Kinect's own axial noise (Nguyen, Izadi
  // and Lovell 2012: 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2), within 25 %; nearer,
  // where that noise is 1.3-3 mm, 3.4-3.7 mm remain (the spatially varying
  // disparity distortion that this model leaves out).
  int far_bins = 0;
  for (const auto& b : (*r.depth)["rms_by_distance"]) {
    const double z = b["z_m"].get<double>();
    if (z < 1.5) continue;
    ++far_bins;
    EXPECT_LT(b["rms_m"].get<double>(), 1.25 * synth::AxialNoiseSigma(z)) << "at " << z << " m";
  }
  EXPECT_GE(far_bins, 6);
}

TEST(PlaneFit, TooFewViewsSayWhatToCapture) {
  try {
    calibration::FitDepthFromPlanes({}, {}, {});
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("capture at least 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace depthgrasp
