// The RGB capture layout on synthetic captures with a known answer: the depth
// camera never sees the corners; its intrinsics, its pose relative to the RGB
// camera and the depth model come from the panel planes alone.
#include "calibration/plane_fit.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "core/error.h"
#include "io/pnm.h"
#include "pipeline/calibrate.h"
#include "quantisation_util.h"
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
  // Herrera's disparity distortion, fitted with the depth-only wall views
  // (0038-0053), is kept because it helps the views held out of the fit: there
  // the plane residual is the Kinect's own axial noise (Nguyen, Izadi and Lovell
  // 2012: 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2) within 25 % in every bin from
  // 0.6 m. Without it, 3-5 mm remain at 0.6-1.6 m, where that noise is 1.3-4 mm.
  EXPECT_TRUE(fit.disparity_distortion);
  EXPECT_EQ((*r.depth)["depth_only_views"].size(), 16u);
  const auto& v = (*r.depth)["validation"];
  ASSERT_TRUE(v["distortion_kept"].get<bool>()) << v.dump();
  int bins = 0;
  for (const auto& b : v["held_out"]["with_distortion"]["rms_by_distance"]) {
    const double z = b["z_m"].get<double>();
    if (z < 0.6) continue;
    ++bins;
    EXPECT_LT(b["rms_m"].get<double>(), 1.25 * synth::AxialNoiseSigma(z)) << "at " << z << " m";
  }
  EXPECT_GE(bins, 8);
  for (const auto& b : v["held_out"]["without_distortion"]["rms_by_distance"]) {
    if (b["z_m"].get<double>() < 1.0) {
      EXPECT_GT(b["rms_m"].get<double>(), 1.5 * synth::AxialNoiseSigma(b["z_m"].get<double>()));
    }
  }
  // Overall, clearly below the 7.4 mm of the model alone on the board views.
  EXPECT_LT((*r.depth)["rms_m"].get<double>(), 0.006);
}

// Renders the chessboard capture set `s` (its board and views) into `dir`/cb
// and returns the options that calibrate it in the rgb layout into `dir`/cal.yaml.
CalibrateOptions RgbCaptures(const fs::path& dir, synth::SynthOptions s) {
  s.scene = "chessboard";
  s.output = dir / "cb";
  synth::RunSynth(s);
  CalibrateOptions o;
  o.captures = s.output;
  o.layout = "rgb";
  o.board = {s.board.cols, s.board.rows, s.board.square_m};
  o.output = dir / "cal.yaml";
  return o;
}

// RMS distance of a depth image's points from their least-squares plane.
double PlaneRms(const cv::Mat1w& raw, const Calibration& c) {
  cv::Mat3f xyz;
  BackProjector(c.depth_camera).RawToXyz(raw, MakeDepthTable(c), &xyz);
  cv::Matx33d A = cv::Matx33d::zeros();
  cv::Vec3d b(0, 0, 0);
  std::vector<cv::Vec3d> pts;
  for (const cv::Vec3f& p : xyz)
    if (std::isfinite(p[2])) {
      pts.emplace_back(p[0], p[1], p[2]);
      const cv::Vec3d x(p[0], p[1], 1.0);
      A += x * x.t(), b += x * double(p[2]);
    }
  const cv::Vec3d q = A.solve(b, cv::DECOMP_SVD);
  double sum = 0;
  for (const cv::Vec3d& p : pts) {
    const double r =
        (q[0] * p[0] + q[1] * p[1] + q[2] - p[2]) / std::sqrt(1 + q[0] * q[0] + q[1] * q[1]);
    sum += r * r;
  }
  return std::sqrt(sum / pts.size());
}

// Correlation of two distortions' corrections exp(alpha0 - alpha1 d) D(u, v)
// over the image at raw code d.
double CorrectionCorrelation(const DisparityDistortion& a, const DisparityDistortion& b, double d) {
  const cv::Mat1f ma = a.Map() * a.Decay(d), mb = b.Map() * b.Decay(d);
  cv::Scalar mean_a, sd_a, mean_b, sd_b;
  cv::meanStdDev(ma, mean_a, sd_a);
  cv::meanStdDev(mb, mean_b, sd_b);
  const cv::Mat1f ca = ma - mean_a[0], cb = mb - mean_b[0];
  return ca.dot(cb) / (ma.total() * sd_a[0] * sd_b[0]);
}

// A capture set rendered through Herrera's distortion shape (4 codes at the
// corners at code 700, decaying with distance), with depth-only wall views:
// the fit finds the shape, keeps it because it helps held-out views, and
// brings every distance bin down to the rendering's own noise.
TEST(PlaneFit, RgbLayoutRecoversARenderedDisparityDistortion) {
  DG_RELEASE_ONLY();
  TempDir dir;
  synth::SynthOptions s;
  s.frames = 20;
  s.board.wall_views = 10;
  s.disparity_distortion = "herrera:4";
  const CalibrateOptions o = RgbCaptures(dir.path(), s);
  const Calibration truth = ReadCalibration(o.captures / "calibration.yaml");
  ASSERT_TRUE(truth.disparity_distortion);
  const CalibrateReport r = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  ASSERT_TRUE(fit.disparity_distortion) << r.ToJson().dump();
  for (double d : {600.0, 750.0, 900.0}) {
    const double c =
        CorrectionCorrelation(*fit.disparity_distortion, *truth.disparity_distortion, d);
    EXPECT_GE(c, 0.9) << "at code " << d;
    std::printf("correlation with the truth at code %.0f: %.3f\n", d, c);
  }
  // The decay: within 30 % of the truth's per-code rate.
  EXPECT_NEAR(fit.disparity_distortion->alpha1, truth.disparity_distortion->alpha1,
              0.3 * truth.disparity_distortion->alpha1);
  const auto& v = (*r.depth)["validation"];
  ASSERT_TRUE(v["distortion_kept"].get<bool>());
  EXPECT_LT(v["held_out"]["with_distortion"]["rms_m"].get<double>(),
            0.8 * v["held_out"]["without_distortion"]["rms_m"].get<double>());
  // Every bin at the rendered axial noise plus a code's quantisation (the model
  // is exact, so nothing else should remain).
  const synth::KinectSensor sensor(truth, {});
  for (const auto& b : (*r.depth)["rms_by_distance"]) {
    const double z = b["z_m"].get<double>();
    const double q = test::QuantisationStep(sensor.table(), z) / std::sqrt(12.0);
    EXPECT_LT(b["rms_m"].get<double>(), 1.25 * std::hypot(synth::AxialNoiseSigma(z), q))
        << "at " << z << " m";
  }
  // The calibration carries it to every consumer: the wall views, back-projected
  // through it, are flatter than through the same calibration without D.
  Calibration model_only = fit;
  model_only.disparity_distortion.reset();
  double with_d = 0, without_d = 0;
  for (int k = 20; k < 30; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d-d.pgm", k);
    const cv::Mat1w raw = ReadDepthPgm(o.captures / name, ByteOrderMode::kAuto, k).depth;
    with_d += PlaneRms(raw, fit);
    without_d += PlaneRms(raw, model_only);
  }
  EXPECT_LT(with_d, 0.7 * without_d) << with_d / 10 << " m against " << without_d / 10 << " m";
}

// Without a distortion in the data, a fitted D does not help the held-out
// views, and auto leaves it out.
TEST(PlaneFit, NoDistortionIsFittedWhereThereIsNone) {
  DG_RELEASE_ONLY();
  TempDir dir;
  synth::SynthOptions s;
  s.frames = 20;
  s.board.wall_views = 6;
  const CalibrateOptions o = RgbCaptures(dir.path(), s);
  const CalibrateReport r = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  EXPECT_FALSE(fit.disparity_distortion) << (*r.depth)["validation"].dump();
  EXPECT_FALSE((*r.depth)["validation"]["distortion_kept"].get<bool>());
}

// A capture set as thin as a typical hand-held one (29 views of an 8x5 board,
// 45 mm squares, tilted at most 8 degrees, 0.7-1.6 m): the depth intrinsics
// come from the planes alone, and their reported standard deviations (view-
// robust: a view's pixels share its pose's error) cover the actual error.
TEST(PlaneFit, ThinCaptureSetsStandardDeviationsCoverTheError) {
  DG_RELEASE_ONLY();
  TempDir dir;
  synth::SynthOptions s;
  s.frames = 29;
  s.board.cols = 8, s.board.rows = 5, s.board.square_m = 0.045;
  s.board.max_tilt_deg = 8;
  s.board.min_distance_m = 0.7, s.board.max_distance_m = 1.6;
  const CalibrateOptions o = RgbCaptures(dir.path(), s);
  const CalibrateReport r = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  const PinholeCamera truth = PresetCalibration("kinect-synth").depth_camera;
  const auto& sd = (*r.depth)["stddev"];
  const auto& naive = (*r.depth)["stddev_pixels_independent"];
  const std::pair<const char*, double> err[] = {{"fx", fit.depth_camera.fx - truth.fx},
                                                {"fy", fit.depth_camera.fy - truth.fy},
                                                {"cx", fit.depth_camera.cx - truth.cx},
                                                {"cy", fit.depth_camera.cy - truth.cy}};
  for (const auto& [k, e] : err) {
    EXPECT_LT(std::abs(e), 3 * sd[k].get<double>()) << k << " off by " << e << " px";
    EXPECT_GE(sd[k].get<double>(), naive[k].get<double>()) << k;
  }
}

// Views that leave the focal length weak (a dozen near-frontal boards) are
// said to in plain words, and a prior on the intrinsics then holds them: the
// fused estimate's deviation is below both the planes' and the prior's.
TEST(PlaneFit, WeakFocalLengthIsSaidAndAPriorHoldsIt) {
  DG_RELEASE_ONLY();
  TempDir dir;
  synth::SynthOptions s;
  s.frames = 12;
  s.board.cols = 8, s.board.rows = 5, s.board.square_m = 0.045;
  s.board.max_tilt_deg = 2;
  s.board.min_distance_m = 0.9, s.board.max_distance_m = 1.3;
  CalibrateOptions o = RgbCaptures(dir.path(), s);
  const CalibrateReport weak = RunCalibrate(o);
  const double weak_sd = (*weak.depth)["stddev"]["fx"].get<double>();
  EXPECT_TRUE(std::any_of(weak.notes.begin(), weak.notes.end(), [](const std::string& n) {
    return n.find("focal length is weakly determined") != std::string::npos &&
           n.find("--depth-prior") != std::string::npos;
  })) << weak.ToJson()["notes"].dump();
  o.output = dir / "prior.yaml";
  o.depth_prior = "preset:rgbdemo";
  o.depth_prior_sigma_px = 10;
  const CalibrateReport held = RunCalibrate(o);
  const Calibration fit = ReadCalibration(o.output);
  ASSERT_TRUE((*held.depth)["intrinsics_from_prior"].get<bool>());
  const double sd = (*held.depth)["stddev"]["fx"].get<double>();
  EXPECT_LT(sd, std::min(10.0, weak_sd));
  EXPECT_LT(std::abs(fit.depth_camera.fx - PresetCalibration("kinect-synth").depth_camera.fx),
            3 * sd);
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
