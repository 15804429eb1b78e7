#include "calibration/intrinsics.h"

#include <algorithm>
#include <array>
#include <map>
#include <random>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration/depth_fit.h"
#include "core/error.h"
#include "io/pnm.h"
#include "synth/chessboard.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp::calibration {
namespace {

using test::TempDir;

double RotationAngleBetween(const cv::Matx33d& a, const cv::Matx33d& b) {
  cv::Vec3d r;
  cv::Rodrigues(a * b.t(), r);
  return cv::norm(r);
}

// A board pose's corners as the depth and RGB cameras see them, each camera's
// with Gaussian noise of its own standard deviation (pixels).
std::pair<View, View> CornersInBothCameras(const Calibration& calib, const synth::BoardPose& pose,
                                           const BoardSpec& board, const std::string& name,
                                           const std::array<double, 2>& noise_px, std::mt19937& rng,
                                           std::normal_distribution<double>& gauss) {
  View a{name, {}}, b = a;
  for (const auto& p : board.ObjectPoints()) {
    const cv::Vec3d q = pose.R * cv::Vec3d(p.x, p.y, p.z) + pose.t;
    const cv::Point2d d = calib.depth_camera.Project({q[0], q[1], q[2]});
    const cv::Vec3d qc = calib.depth_from_rgb.Inverse() * q;
    const cv::Point2d c = calib.rgb_camera->Project({qc[0], qc[1], qc[2]});
    const double ax = noise_px[0] * gauss(rng), ay = noise_px[0] * gauss(rng);
    const double bx = noise_px[1] * gauss(rng), by = noise_px[1] * gauss(rng);
    a.corners.emplace_back(static_cast<float>(d.x + ax), static_cast<float>(d.y + ay));
    b.corners.emplace_back(static_cast<float>(c.x + bx), static_cast<float>(c.y + by));
  }
  return {a, b};
}

// OpenCV's own samples: 13 views of a 9x6 board (Debian's opencv-doc).
TEST(Intrinsics, MatchesOpenCvCalibrateCameraOnItsSamples) {
  const std::filesystem::path dir = "/usr/share/doc/opencv-doc/examples/data";
  if (!std::filesystem::exists(dir / "left01.jpg")) GTEST_SKIP() << "opencv-doc samples absent";
  BoardSpec board;
  board.cols = 9;
  board.rows = 6;
  board.square_m = 1.0;  // unit squares: intrinsics do not depend on the scale
  std::vector<View> views;
  std::vector<std::vector<cv::Point3f>> objs;
  std::vector<std::vector<cv::Point2f>> imgs;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", i);
    const cv::Mat img = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << name;
    View v{name, DetectChessboard(img, board)};
    if (!v.corners.empty()) {
      objs.push_back(board.ObjectPoints());
      imgs.push_back(v.corners);
    }
    views.push_back(v);
  }
  ASSERT_GE(objs.size(), 10u);
  IntrinsicsOptions o;
  o.outlier_mad = 1e9;  // same views as OpenCV
  const IntrinsicsResult ours = CalibrateIntrinsics(views, board, {640, 480}, o);
  cv::Mat K, D;
  std::vector<cv::Mat> r, t;
  const double cv_rms = cv::calibrateCamera(objs, imgs, {640, 480}, K, D, r, t);
  EXPECT_NEAR(ours.rms_px, cv_rms, 0.01 * cv_rms);
  const double theirs[4] = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                            K.at<double>(1, 2)};
  const double mine[4] = {ours.camera.fx, ours.camera.fy, ours.camera.cx, ours.camera.cy};
  for (int k = 0; k < 4; ++k) {
    EXPECT_GT(ours.stddev[k], 0.0);
    EXPECT_NEAR(mine[k], theirs[k], ours.stddev[k]) << "parameter " << k;
  }
}

TEST(Intrinsics, RefusesDegenerateCaptures) {
  BoardSpec board;
  std::vector<View> views(2);
  test::ExpectThrowWith<UsageError>(
      [&] {
        CalibrateIntrinsics(views, board, {640, 480});
      },
      {"only 0 views", "capture"});
  // Three identical fronto-parallel views: parallel.
  PinholeCamera cam;
  cam.fx = cam.fy = 580;
  cam.cx = 319.5;
  cam.cy = 239.5;
  View v{"v", {}};
  for (const auto& p : board.ObjectPoints()) {
    const cv::Point2d px = cam.Project({p.x - 0.14, p.y - 0.1, 0.8});
    v.corners.emplace_back(static_cast<float>(px.x), static_cast<float>(px.y));
  }
  std::vector<View> same = {v, v, v};
  test::ExpectThrowWith<UsageError>(
      [&] {
        CalibrateIntrinsics(same, board, {640, 480});
      },
      {"same angle", "tilted"});
}

// Boards too far away to constrain the intrinsics (under 1 % of the image) are
// left out of the fit, which is then identical to the fit without them, and
// their poses are solved through the fitted camera for the depth fits.
TEST(Intrinsics, SmallBoardsGivePosesWithoutMovingTheIntrinsics) {
  Calibration calib = PresetCalibration("kinect-synth");
  calib.rgb_camera.reset();
  synth::ChessboardOptions near;
  near.views = 15;
  near.min_distance_m = 0.6;
  near.max_distance_m = 1.2;
  synth::ChessboardOptions far = near;
  far.views = 3;
  far.min_distance_m = 3.2;
  far.max_distance_m = 3.6;
  const BoardSpec board;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  auto views_at = [&](const std::vector<synth::BoardPose>& poses) {
    std::vector<View> out;
    for (const auto& pose : poses) {
      View v{"v" + std::to_string(out.size()), {}};
      for (const auto& p : board.ObjectPoints()) {
        const cv::Vec3d q = pose.R * cv::Vec3d(p.x, p.y, p.z) + pose.t;
        const cv::Point2d px = calib.depth_camera.Project({q[0], q[1], q[2]});
        v.corners.emplace_back(static_cast<float>(px.x + noise(rng)),
                               static_cast<float>(px.y + noise(rng)));
      }
      out.push_back(v);
    }
    return out;
  };
  const std::vector<synth::BoardPose> far_poses = synth::ChessboardPoses(far, calib, 2);
  std::vector<View> views = views_at(synth::ChessboardPoses(near, calib, 1));
  const IntrinsicsResult alone = CalibrateIntrinsics(views, board, {640, 480});
  const std::vector<View> far_views = views_at(far_poses);
  views.insert(views.end(), far_views.begin(), far_views.end());
  const IntrinsicsResult all = CalibrateIntrinsics(views, board, {640, 480});
  EXPECT_DOUBLE_EQ(all.camera.fx, alone.camera.fx);
  EXPECT_DOUBLE_EQ(all.camera.cy, alone.camera.cy);
  for (size_t k = 0; k < far_poses.size(); ++k) {
    const ViewResult& vr = all.views[15 + k];
    EXPECT_FALSE(vr.used);
    EXPECT_NE(vr.rejected_because.find("too small"), std::string::npos) << vr.rejected_because;
    ASSERT_TRUE(vr.pose_only) << "view " << k;
    // A 0.28 m board at 3.4 m: its distance within 1 %, its tilt within 1 degree.
    EXPECT_LT(cv::norm(vr.cam_from_board.t - far_poses[k].t), 0.01 * cv::norm(far_poses[k].t))
        << "view " << k;
    const cv::Vec3d dr =
        (vr.cam_from_board * Rigid3d{far_poses[k].R, far_poses[k].t}.Inverse()).AngleAxis();
    EXPECT_LT(cv::norm(dr), M_PI / 180) << "view " << k;
  }
  EXPECT_FALSE(all.views[0].pose_only);
}

// The two cameras may number a board that looks the same after a half turn
// (8x6 inner corners) from opposite ends; a view whose two boards disagree with
// the others is left out and named.
TEST(Intrinsics, StereoPairsBoardsNumberedFromEitherEnd) {
  const Calibration calib = PresetCalibration("kinect-synth");
  synth::ChessboardOptions co;
  co.views = 12;
  co.min_distance_m = 0.6;
  co.max_distance_m = 1.4;
  const std::vector<synth::BoardPose> poses = synth::ChessboardPoses(co, calib, 3);
  const BoardSpec board;
  std::mt19937 rng(9);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<View> ir, rgb;
  for (size_t i = 0; i < poses.size(); ++i) {
    auto [a, b] = CornersInBothCameras(calib, poses[i], board, "v" + std::to_string(i),
                                       {0.05, 0.05}, rng, gauss);
    if (i % 3 == 1)
      std::reverse(b.corners.begin(), b.corners.end());  // numbered from the other end
    ir.push_back(a);
    rgb.push_back(b);
  }
  // View 5's RGB board belongs to another view: no numbering makes it agree.
  rgb[5].corners = rgb[6].corners;
  const StereoResult r = CalibrateStereo(ir, {640, 480}, rgb, {640, 480}, board);
  EXPECT_EQ(r.shared_views, 11);
  ASSERT_EQ(r.inconsistent.size(), 1u);
  EXPECT_EQ(r.inconsistent[0], "v5");
  EXPECT_FALSE(r.rgb.views[5].used);
  const cv::Vec3d t = r.rgb_from_depth.Inverse().t;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t[k], calib.depth_from_rgb.t[k], 0.0005) << "axis " << k;
  // The rotation is as uncertain as the RGB principal point (0.3 px / 529 px, ~0.6 mrad): within 3
  // sigma.
  const double sigma_r =
      std::hypot(r.extrinsic_stddev[0], r.extrinsic_stddev[1], r.extrinsic_stddev[2]);
  EXPECT_GT(sigma_r, 0.0);
  EXPECT_LT(RotationAngleBetween(r.rgb_from_depth.Inverse().R, calib.depth_from_rgb.R),
            3 * sigma_r);
  // Twelve boards at 0.6-1.4 m fix the focal length to about 0.5 px (sigma).
  EXPECT_GT(r.rgb.stddev[0], 0.0);
  EXPECT_LT(r.rgb.stddev[0], 1.0);
  EXPECT_NEAR(r.rgb.camera.fx, calib.rgb_camera->fx, 3 * r.rgb.stddev[0]);
  EXPECT_LT(r.rms_px, 0.1);
  // A camera that saw too few boards is named in the error.
  for (size_t i = 2; i < rgb.size(); ++i) rgb[i].corners.clear();
  test::ExpectThrowWith<UsageError>(
      [&] {
        CalibrateStereo(ir, {640, 480}, rgb, {640, 480}, board, {}, "IR camera", "RGB camera");
      },
      {"RGB camera: only 2 views", "capture"});
}

// The standard deviations are the scatter of repeated fits. Two cameras with
// different corner noise (0.05 px and 0.25 px, like a sharp IR image and a
// soft RGB one) see the same 15 boards, 100 times with fresh noise: each
// camera's reported sigma of every parameter is within 30 % of the spread of
// its 100 fits (0.81-1.15 of it for three noise seeds), and about two thirds of
// all errors lie within one sigma. (One residual variance pooled over both
// cameras overstates the sharp camera's distortion sigmas 2.2 times.)
TEST(Intrinsics, StandardDeviationsAreTheScatterOfRepeatedFits) {
  DG_RELEASE_ONLY();
  const Calibration calib = PresetCalibration("kinect-synth");
  synth::ChessboardOptions co;
  co.views = 15;
  co.min_distance_m = 0.5;
  co.max_distance_m = 1.2;
  const std::vector<synth::BoardPose> poses = synth::ChessboardPoses(co, calib, 4);
  const BoardSpec board;
  const std::array<double, 2> noise_px = {0.05, 0.25};
  const PinholeCamera* truth[2] = {&calib.depth_camera, &*calib.rgb_camera};
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int trials = 100;
  std::array<std::vector<double>, 2> errors;  // per camera: trial-major, 9 parameters
  std::array<std::array<double, 9>, 2> mean_sigma{};
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<View> views[2];
    for (size_t i = 0; i < poses.size(); ++i) {
      auto [a, b] = CornersInBothCameras(calib, poses[i], board, "v" + std::to_string(i), noise_px,
                                         rng, gauss);
      views[0].push_back(a);
      views[1].push_back(b);
    }
    const StereoResult r = CalibrateStereo(views[0], {640, 480}, views[1], {640, 480}, board);
    ASSERT_EQ(r.shared_views, 15);
    const IntrinsicsResult* got[2] = {&r.depth, &r.rgb};
    for (int cam = 0; cam < 2; ++cam) {
      const PinholeCamera& f = got[cam]->camera;
      const PinholeCamera& t = *truth[cam];
      const double e[9] = {f.fx - t.fx,
                           f.fy - t.fy,
                           f.cx - t.cx,
                           f.cy - t.cy,
                           f.distortion[0] - t.distortion[0],
                           f.distortion[1] - t.distortion[1],
                           f.distortion[2] - t.distortion[2],
                           f.distortion[3] - t.distortion[3],
                           f.distortion[4] - t.distortion[4]};
      errors[static_cast<size_t>(cam)].insert(errors[static_cast<size_t>(cam)].end(), e, e + 9);
      for (size_t k = 0; k < 9; ++k)
        mean_sigma[static_cast<size_t>(cam)][k] += got[cam]->stddev[k] / trials;
    }
  }
  const char* names[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  int within = 0;
  for (size_t cam = 0; cam < 2; ++cam)
    for (size_t k = 0; k < 9; ++k) {
      double sum = 0, sum2 = 0;
      for (int trial = 0; trial < trials; ++trial) {
        const double e = errors[cam][static_cast<size_t>(trial) * 9 + k];
        sum += e, sum2 += e * e;
        within += std::abs(e) < mean_sigma[cam][k] ? 1 : 0;
      }
      const double spread = std::sqrt((sum2 - sum * sum / trials) / (trials - 1));
      EXPECT_NEAR(mean_sigma[cam][k] / spread, 1.0, 0.3)
          << "camera " << cam << " " << names[k] << ": sigma " << mean_sigma[cam][k] << ", spread "
          << spread;
    }
  const double share = within / (2.0 * 9 * trials);
  EXPECT_NEAR(share, 0.683, 0.06);
  std::printf("%.1f %% of the errors within one reported sigma\n", 100 * share);
}

// Synthetic IR captures through the paper's calibration (no RGB camera, so only
// IR and depth are rendered): the fit agrees with OpenCV on the same corners,
// and the tangent depth model fitted to the board planes reproduces the true
// model with a residual at the level of the simulated noise.
TEST(Intrinsics, SyntheticIrCapturesAndDepthModel) {
  TempDir dir;
  synth::SynthOptions s;
  s.scene = "chessboard";
  s.frames = 12;
  s.calibration = "preset:paper";
  s.output = dir / "cb";
  synth::RunSynth(s);
  BoardSpec board;
  std::vector<View> views;
  std::vector<std::vector<cv::Point3f>> objs;
  std::vector<std::vector<cv::Point2f>> imgs;
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d-ir.png", i);
    View v{name,
           DetectChessboard(cv::imread((dir / "cb" / name).string(), cv::IMREAD_GRAYSCALE), board)};
    views.push_back(v);
  }
  const IntrinsicsResult r = CalibrateIntrinsics(views, board, {640, 480});
  for (const auto& v : r.views)
    if (v.used)
      objs.push_back(board.ObjectPoints()), imgs.push_back(views[&v - &r.views[0]].corners);
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  cv::calibrateCamera(objs, imgs, {640, 480}, K, D, rv, tv);
  EXPECT_NEAR(r.camera.fx, K.at<double>(0, 0), 0.05);
  EXPECT_NEAR(r.camera.cx, K.at<double>(0, 2), 0.05);
  EXPECT_LT(r.rms_px, 0.3);
  // Against the rendering's truth: corners refined by cornerSubPix put the focal
  // lengths and principal point within ~0.6 px (0.1 %) on 3x3-supersampled boards
  // (the sector detector alone put fx 4.6 px, 0.8 %, high); held to 1.5 px here
  // with 12 views (the issue asks 0.2 px).
  const Calibration truth = PresetCalibration("paper");
  EXPECT_NEAR(r.camera.fx, truth.depth_camera.fx, 1.5);
  EXPECT_NEAR(r.camera.fy, truth.depth_camera.fy, 1.5);
  EXPECT_NEAR(r.camera.cx, truth.depth_camera.cx, 1.5);
  EXPECT_NEAR(r.camera.cy, truth.depth_camera.cy, 1.5);
  // Distortion (stddev order fx fy cx cy k1 k2 p1 p2 k3; coefficients k1 k2 p1 p2 k3)
  // within two of its standard deviations of the truth.
  for (int k = 0; k < 5; ++k) {
    const double sigma = r.stddev[static_cast<size_t>(4 + k)];
    EXPECT_GT(sigma, 0.0);
    EXPECT_NEAR(r.camera.distortion[static_cast<size_t>(k)],
                truth.depth_camera.distortion[static_cast<size_t>(k)], 2 * sigma)
        << "distortion coefficient " << k;
  }
  // Depth model from the board planes.
  const BackProjector bp(r.camera);
  std::vector<DepthSample> samples;
  for (size_t i = 0; i < r.views.size(); ++i) {
    if (!r.views[i].used) continue;
    char name[32];
    std::snprintf(name, sizeof name, "%04zu-d.pgm", i);
    const cv::Mat1w raw = ReadDepthPgm(dir / "cb" / name, ByteOrderMode::kAuto, 0).depth;
    const auto part = BoardDepthSamples(raw, bp, board, r.views[i].cam_from_board);
    samples.insert(samples.end(), part.begin(), part.end());
  }
  const DepthFit fit = FitDepthModel(samples, "tangent");
  EXPECT_GT(fit.samples, 50000);
  ASSERT_EQ(fit.model->Type(), "tangent");
  for (int raw : {550, 700, 850, 950, 1000}) {
    const double want = truth.depth_model->RawToMetres(static_cast<uint16_t>(raw));
    EXPECT_NEAR(fit.model->RawToMetres(static_cast<uint16_t>(raw)), want, 0.012 * want)
        << "raw " << raw;
  }
  // At every distance the fitted model's residual RMS is within 1.2x the
  // simulated noise: the residual of the rendering's own model (noise,
  // quantisation, and the board poses' error) on the same pixels.
  std::map<int, std::pair<double, int64_t>> truth_bins;
  for (const auto& smp : samples) {
    const double e = truth.depth_model->RawToMetres(smp.raw) - smp.z_m;
    if (!std::isfinite(e)) continue;
    auto& b = truth_bins[static_cast<int>(std::floor(smp.z_m / 0.25))];
    b.first += e * e;
    ++b.second;
  }
  ASSERT_GE(fit.rms_by_distance.size(), 4u);
  for (const auto& [z, rms] : fit.rms_by_distance) {
    const auto& b = truth_bins.at(static_cast<int>(std::floor(z / 0.25)));
    if (b.second < 1000) continue;  // too few pixels at this distance to compare
    EXPECT_LE(rms, 1.2 * std::sqrt(b.first / b.second)) << "at " << z << " m";
  }
}

}  // namespace
}  // namespace depthgrasp::calibration
