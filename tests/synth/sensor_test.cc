#include "synth/sensor.h"

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "io/fakenect.h"
#include "io/pnm.h"
#include "quantisation_util.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp::synth {
namespace {

using test::TempDir;

Scene Wall(double z) {
  Scene s;
  s.shapes.push_back(Shape::Plane({0, 0, z}, {0, 0, -1}));
  return s;
}

// Maximum-likelihood (mu, sigma) of a Gaussian seen through the sensor's
// quantiser: code k holds the depths nearer to its value than to its neighbours'.
void FitQuantisedGaussian(const std::map<uint16_t, int>& counts, const DepthTable& table,
                          double* mu, double* sigma) {
  auto loglik = [&](double m, double s) {
    double ll = 0;
    for (const auto& [code, n] : counts) {
      const double z = table[code];
      const double lo = 0.5 * (z + table[static_cast<uint16_t>(code - 1)]);
      const double hi = 0.5 * (z + table[static_cast<uint16_t>(code + 1)]);
      const double p =
          0.5 * (std::erf((hi - m) / (s * M_SQRT2)) - std::erf((lo - m) / (s * M_SQRT2)));
      ll += n * std::log(std::max(p, 1e-300));
    }
    return ll;
  };
  double m = 0, total = 0;
  for (const auto& [code, n] : counts) m += n * table[code], total += n;
  m /= total;
  double s = 0.005;
  // Coordinate ascent on a shrinking grid.
  for (double step_s = 0.004, step_m = 0.004; step_s > 1e-7; step_s *= 0.5, step_m *= 0.5) {
    for (int it = 0; it < 4; ++it) {
      double best = loglik(m, s), bm = m, bs = s;
      for (int dm = -2; dm <= 2; ++dm)
        for (int ds = -2; ds <= 2; ++ds) {
          const double cm = m + dm * step_m, cs = s + ds * step_s;
          if (cs <= 1e-5) continue;
          const double l = loglik(cm, cs);
          if (l > best) best = l, bm = cm, bs = cs;
        }
      m = bm;
      s = bs;
    }
  }
  *mu = m;
  *sigma = s;
}

TEST(Sensor, FlatWallNoiseQuantisationAndMeanMatchTheModel) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const KinectSensor sensor(calib, {});
  const double fb = calib.depth_camera.fx * 0.075;
  for (double z : {0.7, 1.0, 2.0, 3.0}) {
    const DepthRender r = sensor.RenderDepth(Wall(z), 17);
    // Central pixels: near-normal incidence.
    std::map<uint16_t, int> counts;
    double sum = 0;
    int n = 0;
    for (int v = 180; v < 300; ++v)
      for (int u = 260; u < 380; ++u) {
        const uint16_t code = r.raw(v, u);
        ASSERT_NE(code, kRawNoDepth) << z;
        ++counts[code];
        sum += sensor.table()[code];
        ++n;
      }
    // Quantisation: one raw code is 1/8 px of disparity, dz = z^2 / (8 f b).
    const double step_model = z * z / (8 * fb);
    EXPECT_NEAR(test::QuantisationStep(sensor.table(), z), step_model, 0.10 * step_model) << z;
    // The steps between the depth levels actually seen.
    std::vector<double> levels;
    for (const auto& [code, count] : counts)
      if (count > n / 200) levels.push_back(sensor.table()[code]);
    ASSERT_GE(levels.size(), 2u) << z;
    for (size_t i = 1; i < levels.size(); ++i)
      EXPECT_NEAR(levels[i] - levels[i - 1], step_model, 0.10 * step_model) << z;
    // Noise: Nguyen's sigma, seen through the quantiser.
    double mu, sigma;
    FitQuantisedGaussian(counts, sensor.table(), &mu, &sigma);
    EXPECT_NEAR(sigma, AxialNoiseSigma(z), 0.10 * AxialNoiseSigma(z)) << z;
    EXPECT_NEAR(sum / n, z, step_model) << z;
  }
}

// Rendered through a disparity distortion, a flat wall's codes bend with D;
// read back through the same calibration they are flat again, to within the
// quantisation, everywhere in the image.
TEST(Sensor, DisparityDistortionIsRenderedAndUndoneByTheCalibration) {
  Calibration calib = PresetCalibration("kinect-synth");
  calib.disparity_distortion =
      std::make_shared<DisparityDistortion>(HerreraLikeDistortion({640, 480}, 6.0));
  SensorOptions quiet;
  quiet.noise = false;
  const KinectSensor sensor(calib, quiet);
  const DepthTable corrected = MakeDepthTable(calib);
  for (double z : {0.8, 1.5}) {
    const DepthRender r = sensor.RenderDepth(Wall(z), 3);
    const double step = test::QuantisationStep(sensor.table(), z);
    for (const cv::Point p : {cv::Point(20, 20), cv::Point(320, 240), cv::Point(600, 450)}) {
      const uint16_t code = r.raw(p.y, p.x);
      ASSERT_NE(code, kRawNoDepth);
      EXPECT_NEAR(corrected.At(p.x, p.y, code), r.ideal_z(p.y, p.x), 0.6 * step) << z << p;
    }
    // Uncorrected, the corners are several codes off the wall.
    EXPECT_GT(std::abs(sensor.table()[r.raw(20, 20)] - r.ideal_z(20, 20)), 2.5 * step) << z;
  }
}

TEST(Sensor, ShadowLiesAwayFromTheProjectorWithTheGeometricWidth) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const double z_box = 1.0, z_wall = 2.0, b = 0.075;
  Scene s = Wall(z_wall);
  s.shapes.push_back(Shape::Box({0.0, 0.0, z_box + 0.1}, cv::Matx33d::eye(), {0.15, 0.15, 0.1}));
  const double expected_px = calib.depth_camera.fx * b * (1 / z_box - 1 / z_wall);  // 22.3 px
  for (bool noise : {false, true}) {
    SensorOptions o;
    o.noise = noise;
    const KinectSensor sensor(calib, o);
    const DepthRender r = sensor.RenderDepth(s, 5);
    std::vector<int> left_widths, right_widths;
    for (int v = 200; v < 280; v += 4) {
      // The box's image columns on this row.
      int first = -1, last = -1;
      for (int u = 0; u < 640; ++u)
        if (std::abs(r.ideal_z(v, u) - z_box) < 0.01) {
          if (first < 0) first = u;
          last = u;
        }
      ASSERT_GT(first, 0);
      int left = 0, right = 0;
      for (int u = first - 1; u >= 0 && r.raw(v, u) == kRawNoDepth; --u) ++left;
      for (int u = last + 1; u < 640 && r.raw(v, u) == kRawNoDepth; ++u) ++right;
      left_widths.push_back(left);
      right_widths.push_back(right);
    }
    std::sort(left_widths.begin(), left_widths.end());
    std::sort(right_widths.begin(), right_widths.end());
    // Projector at +x: the band is on the left (-u) side only.
    EXPECT_NEAR(left_widths[left_widths.size() / 2], expected_px, 2.0) << "noise " << noise;
    EXPECT_LE(right_widths[right_widths.size() / 2], 1) << "noise " << noise;
  }
}

// The correlated noise of block matching: each pixel's sigma is still
// Nguyen's, but neighbours share most of their error (independent pixels
// share none).
TEST(Sensor, CorrelatedNoiseKeepsItsSigmaAndNeighboursShareIt) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const double z = 1.0;
  for (double corr : {0.0, 3.0}) {
    SensorOptions o;
    o.noise_correlation_px = corr;
    const KinectSensor sensor(calib, o);
    const DepthRender r = sensor.RenderDepth(Wall(z), 23);
    std::map<uint16_t, int> counts;
    double sxy = 0, sxx = 0, syy = 0, sx = 0, sy = 0;
    int n = 0;
    for (int v = 180; v < 300; ++v)
      for (int u = 260; u < 380; ++u) {
        ASSERT_NE(r.raw(v, u), kRawNoDepth);
        ++counts[r.raw(v, u)];
        const double a = sensor.table()[r.raw(v, u)], b = sensor.table()[r.raw(v, u + 1)];
        sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b, ++n;
      }
    double mu, sigma;
    FitQuantisedGaussian(counts, sensor.table(), &mu, &sigma);
    EXPECT_NEAR(sigma, AxialNoiseSigma(z), 0.15 * AxialNoiseSigma(z)) << corr;
    const double cov = sxy / n - sx / n * sy / n;
    const double rho = cov / std::sqrt((sxx / n - sx / n * sx / n) * (syy / n - sy / n * sy / n));
    if (corr > 0)
      EXPECT_GT(rho, 0.7);
    else
      EXPECT_LT(std::abs(rho), 0.1);
  }
}

// Block matching carries a nearer surface's disparity over its edge: with
// edge_dilation_px = 2 a box is 2 px wider on either side, over the wall
// beside it and over its shadow.
TEST(Sensor, EdgeDilationWidensTheNearerSurface) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const double z_box = 1.0;
  Scene s = Wall(2.0);
  s.shapes.push_back(Shape::Box({0.0, 0.0, z_box + 0.1}, cv::Matx33d::eye(), {0.15, 0.15, 0.1}));
  std::vector<int> widths[2];
  for (int dilation : {0, 2}) {
    SensorOptions o;
    o.noise = false;
    o.edge_dilation_px = dilation;
    const KinectSensor sensor(calib, o);
    const DepthRender r = sensor.RenderDepth(s, 5);
    for (int v = 200; v < 280; v += 4) {
      int w = 0;
      for (int u = 0; u < 640; ++u)
        w += r.raw(v, u) != kRawNoDepth && std::abs(sensor.table()[r.raw(v, u)] - z_box) < 0.05;
      widths[dilation / 2].push_back(w);
    }
  }
  for (size_t i = 0; i < widths[0].size(); ++i) {
    EXPECT_GT(widths[0][i], 100);
    EXPECT_EQ(widths[1][i], widths[0][i] + 4) << "row " << i;
  }
}

TEST(Sensor, RangeAndGrazingDropouts) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const KinectSensor sensor(calib, {});
  EXPECT_EQ(cv::countNonZero(sensor.RenderDepth(Wall(0.45), 1).raw != kRawNoDepth), 0);  // too near
  const int far = cv::countNonZero(sensor.RenderDepth(Wall(5.5), 1).raw != kRawNoDepth);
  EXPECT_EQ(far, 0);
  const double mid =
      cv::countNonZero(sensor.RenderDepth(Wall(4.5), 1).raw != kRawNoDepth) / (640.0 * 480.0);
  EXPECT_NEAR(mid, 0.5, 0.1);  // halfway along the 4-5 m ramp
  // A floor seen at ever flatter angles: measured near, lost at grazing incidence.
  Scene floor;
  floor.shapes.push_back(Shape::Plane({0, 0.3, 0}, {0, -1, 0}));
  const DepthRender r = sensor.RenderDepth(floor, 2);
  int near_valid = 0, far_valid = 0;
  for (int u = 200; u < 440; ++u) {
    near_valid += r.raw(470, u) != kRawNoDepth;  // ~60 deg incidence
    far_valid += r.raw(262, u) != kRawNoDepth;   // ~88 deg
  }
  EXPECT_GT(near_valid, 230);
  EXPECT_LT(far_valid, 10);
}

TEST(Sensor, GroundTruthFingertipsSitOnTheRenderedHand) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const KinectSensor sensor(calib, {});
  for (const char* name : {"open-hand", "pinch", "distance-sweep"}) {
    const auto seq = MakeSequence(name);
    const int64_t n = seq->NaturalFrames();
    int visible = 0, total = 0;
    for (int64_t i = 0; i < n; i += 10) {
      const SequenceFrame f = seq->Frame(i, n);
      ASSERT_TRUE(f.hand.has_value());
      const DepthRender r = sensor.RenderDepth(f.scene, static_cast<uint64_t>(i));
      int f_index = 0;
      for (const char* tip : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"}) {
        const int finger = f_index++;
        ++total;
        if (!PointVisible(tip, *f.hand, f.scene, r, calib.depth_camera)) continue;
        ++visible;
        const cv::Vec3d p = f.hand->points.at(tip);
        const double radius = f.hand->tip_radius_m[finger];
        const cv::Vec3d s = p - radius * cv::normalize(p);
        const cv::Point2d px = calib.depth_camera.Project({s[0], s[1], s[2]});
        const int u = static_cast<int>(std::lround(px.x)), v = static_cast<int>(std::lround(px.y));
        const int part = f.scene.shapes[static_cast<size_t>(r.shape(v, u))].part;
        EXPECT_EQ(part, FingerPart(finger, 2)) << name << " frame " << i << " " << tip;
        const double z_raw = sensor.table()[r.raw(v, u)];
        const double z_surface = r.ideal_z(v, u);
        EXPECT_NEAR(
            z_raw, z_surface,
            4 * AxialNoiseSigma(z_surface, 1.2) + test::QuantisationStep(sensor.table(), z_surface))
            << name << " frame " << i << " " << tip;
        EXPECT_NEAR(z_surface, p[2], radius + 0.004) << name << " frame " << i << " " << tip;
      }
    }
    EXPECT_GT(visible, total / 3) << name
                                  << ": too few visible tips for the check to mean anything";
  }
}

TEST(Sensor, PinchScriptLiftsAndCarriesTheCube) {
  const auto seq = MakeSequence("pinch");
  const int64_t n = seq->NaturalFrames();
  const SequenceFrame rest = seq->Frame(0, n), lifted = seq->Frame(n * 2 / 5, n),
                      carried = seq->Frame(n * 3 / 5, n), end = seq->Frame(n - 1, n);
  ASSERT_TRUE(rest.object_centre_m && lifted.object_centre_m && end.object_centre_m);
  EXPECT_NEAR((*rest.object_centre_m - *lifted.object_centre_m)[1], 0.12, 0.01);  // up is -y
  EXPECT_NEAR((*end.object_centre_m - *rest.object_centre_m)[0], 0.20, 0.01);
  EXPECT_NEAR((*end.object_centre_m - *rest.object_centre_m)[1], 0.0, 1e-9);
  // While grasped, the pads press the squeeze depth into the cube on both sides.
  const HandModel& h = *carried.hand;
  const double gap = cv::norm(h.points.at("thumb_tip") - h.points.at("index_tip")) -
                     h.tip_radius_m[kThumb] - h.tip_radius_m[kIndex];
  EXPECT_NEAR(gap, kCubeEdgeM - 2 * kPinchSqueezeM, 1e-3);
  const cv::Vec3d mid = 0.5 * (h.points.at("thumb_tip") + h.points.at("index_tip"));
  EXPECT_LT(cv::norm(mid - *carried.object_centre_m), 1e-6);
  EXPECT_NEAR(rest.object_centre_m->val[2], 0.70, 0.05);  // the paper works at about 70 cm
}

// A scaled hand: every distance between its points relative to the wrist
// scales with it (the wrist is where the script puts it), and the pinch still
// squeezes the cube by the same depth; a hand that cannot span the cube is a
// usage error.
TEST(Sensor, HandScaleScalesTheHandAndKeepsTheScript) {
  for (const char* name : {"open-hand", "wave", "pinch"}) {
    const auto unit = MakeSequence(name), big = MakeSequence(name, 1, {1.1});
    EXPECT_DOUBLE_EQ(big->hand_scale(), 1.1);
    const int64_t n = unit->NaturalFrames();
    for (int64_t i : {int64_t{0}, n / 2}) {
      const HandModel a = *unit->Frame(i, n).hand, b = *big->Frame(i, n).hand;
      for (const char* tip : {"thumb_tip", "index_tip", "pinky_tip"}) {
        const double da = cv::norm(a.points.at(tip) - a.points.at("palm_center")),
                     db = cv::norm(b.points.at(tip) - b.points.at("palm_center"));
        if (std::string(name) != "pinch") {
          EXPECT_NEAR(db / da, 1.1, 1e-9) << name << " " << tip;
        }
      }
      EXPECT_NEAR(b.tip_radius_m[kIndex] / a.tip_radius_m[kIndex], 1.1, 1e-12);
    }
  }
  const auto pinch = MakeSequence("pinch", 1, {0.8});
  const SequenceFrame carried =
      pinch->Frame(pinch->NaturalFrames() * 3 / 5, pinch->NaturalFrames());
  const HandModel& h = *carried.hand;
  const double gap = cv::norm(h.points.at("thumb_tip") - h.points.at("index_tip")) -
                     h.tip_radius_m[kThumb] - h.tip_radius_m[kIndex];
  EXPECT_NEAR(gap, kCubeEdgeM - 2 * kPinchSqueezeM, 1e-3);
  EXPECT_THROW(MakeSequence("pinch", 1, {0.7}), UsageError);
  // The gesture scene's seed picks the size unless it is given; the script stays the same.
  const auto g = MakeSequence("gestures", 3), g9 = MakeSequence("gestures", 3, {0.9});
  EXPECT_GE(g->hand_scale(), 0.85);
  EXPECT_LE(g->hand_scale(), 1.15);
  EXPECT_DOUBLE_EQ(g9->hand_scale(), 0.9);
  EXPECT_EQ(g->NaturalFrames(), g9->NaturalFrames());
}

// The random hands stay within their stated ranges, differ between seeds,
// and seed 0 is the default hand.
TEST(Sensor, RandomHandsVaryWithinTheirRanges) {
  const HandDimensions d;
  const HandDimensions zero = RandomHand(0);
  EXPECT_EQ(zero.scale, d.scale);
  EXPECT_EQ(zero.segment_m, d.segment_m);
  double min_scale = 2, max_scale = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const HandDimensions r = RandomHand(seed);
    min_scale = std::min(min_scale, r.scale), max_scale = std::max(max_scale, r.scale);
    EXPECT_GE(r.scale, 0.8);
    EXPECT_LE(r.scale, 1.2);
    for (int f = kThumb; f <= kPinky; ++f) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(r.segment_m[f][k] / d.segment_m[f][k], 0.85 * 0.97 - 1e-12);
        EXPECT_LE(r.segment_m[f][k] / d.segment_m[f][k], 1.15 * 1.03 + 1e-12);
      }
      EXPECT_NEAR(r.radius_m[f] / d.radius_m[f], 1.0, 0.15 + 1e-12);
    }
    EXPECT_LE(std::abs(r.thumb_angle_rad), 0.2);
    EXPECT_NE(r.segment_m, RandomHand(seed + 1).segment_m);
  }
  EXPECT_LT(min_scale, 0.9);  // the range is used
  EXPECT_GT(max_scale, 1.1);
}

// A left hand is the right hand's scene mirrored: every truth point at -x,
// the thumb on the other side of the index, a clockwise circle labelled
// counter-clockwise.
// The fast wave is as fast as it says: at rest for the first and last second,
// the tips passing at 0.8-2 m/s in between; the seed changes the wave.
TEST(Sensor, TheFastWaveWavesAtItsStatedSpeeds) {
  std::vector<double> peaks;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const auto seq = MakeSequence("wave-fast", seed);
    const int64_t n = seq->NaturalFrames();
    ASSERT_EQ(n, 150);
    double peak = 0, at_rest = 0;
    for (int64_t i = 1; i < n; ++i) {
      const double t = 5.0 * static_cast<double>(i) / (n - 1);
      const cv::Vec3d a = seq->Frame(i - 1, n).hand->points.at("index_tip");
      const cv::Vec3d b = seq->Frame(i, n).hand->points.at("index_tip");
      const double speed = cv::norm(b - a) * (n - 1) / 5.0;
      if (t < 1.0 || t > 4.0 + 5.0 / (n - 1)) at_rest = std::max(at_rest, speed);
      peak = std::max(peak, speed);
    }
    EXPECT_LT(at_rest, 1e-9) << seed;
    EXPECT_GT(peak, 0.8) << seed;
    EXPECT_LT(peak, 2.2) << seed;
    peaks.push_back(peak);
  }
  EXPECT_GT(
      *std::max_element(peaks.begin(), peaks.end()) - *std::min_element(peaks.begin(), peaks.end()),
      0.2);
}

// The commands scene: the five commands once each, every one with 0.3-0.6 s
// of rest before it and after it (0.6-1.2 s between two).
TEST(Sensor, GestureCommandsRestBeforeAndAfterEachCommand) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const auto seq = MakeSequence("gesture-commands", seed);
    const int64_t n = seq->NaturalFrames();
    const auto labels = seq->GestureLabels(n);
    ASSERT_EQ(labels.size(), 5u) << seed;
    std::set<std::string> commands;
    for (const auto& l : labels) commands.insert(l.command);
    EXPECT_EQ(commands,
              (std::set<std::string>{"forward", "backward", "rotate_cw", "rotate_ccw", "stop"}));
    EXPECT_GE(labels.front().start_frame, 9) << seed;   // 0.3 s at 30 fps
    EXPECT_LE(labels.front().start_frame, 19) << seed;  // 0.6 s
    for (size_t k = 1; k < labels.size(); ++k) {
      const int64_t gap = labels[k].start_frame - labels[k - 1].end_frame;
      EXPECT_GE(gap, 17) << seed << " " << k;  // 0.6 s, less a frame each side for rounding
      EXPECT_LE(gap, 38) << seed << " " << k;  // 1.2 s, plus one
    }
    EXPECT_GE(n - 1 - labels.back().end_frame, 8) << seed;
  }
}

TEST(Sensor, LeftHandIsTheMirroredScene) {
  for (const char* name : {"open-hand", "pinch", "poses"}) {
    const auto right = MakeSequence(name), left = MakeSequence(name, 1, {0, 0, true});
    const int64_t n = right->NaturalFrames();
    for (int64_t i : {int64_t{0}, n / 3, n - 1}) {
      const SequenceFrame r = right->Frame(i, n), l = left->Frame(i, n);
      for (const auto& [point, p] : r.hand->points) {
        EXPECT_NEAR(l.hand->points.at(point)[0], -p[0], 1e-12) << name << " " << point;
        EXPECT_NEAR(l.hand->points.at(point)[1], p[1], 1e-12) << name << " " << point;
        EXPECT_NEAR(l.hand->points.at(point)[2], p[2], 1e-12) << name << " " << point;
      }
      // Rendered: the left hand's depth image is the right's mirrored about the optical axis.
      ASSERT_EQ(r.scene.shapes.size(), l.scene.shapes.size());
      Hit hr, hl;
      const cv::Vec3d ray = cv::normalize(r.hand->points.at("index_tip"));
      ASSERT_TRUE(r.scene.IntersectAll({0, 0, 0}, ray, 1e-6, 10, &hr));
      ASSERT_TRUE(
          l.scene.IntersectAll({0, 0, 0}, cv::Vec3d(-ray[0], ray[1], ray[2]), 1e-6, 10, &hl));
      EXPECT_NEAR(hr.t, hl.t, 1e-9) << name;
    }
  }
  const auto g = MakeSequence("gestures", 3), gl = MakeSequence("gestures", 3, {0, 0, true});
  const auto a = g->GestureLabels(g->NaturalFrames()), b = gl->GestureLabels(g->NaturalFrames());
  ASSERT_EQ(a.size(), b.size());
  int rotations = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].start_frame, b[k].start_frame);
    const std::string& c = a[k].command;
    if (c.rfind("rotate", 0) == 0) {
      EXPECT_EQ(b[k].command, c == "rotate_cw" ? "rotate_ccw" : "rotate_cw");
      ++rotations;
    } else {
      EXPECT_EQ(b[k].command, c);
    }
  }
  EXPECT_EQ(rotations, 4);
}

// A hand held the other way round: the palm centre where it was, the thumb
// across the hand's long axis on the other side, the palm's normal reversed.
TEST(Sensor, TurnedHandShowsItsBack) {
  HandPose pose;
  pose.wrist_m = {0, 0.1, 0.7};
  pose.camera_from_hand = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);  // palm to the camera
  HandDimensions turned;
  turned.turned = true;
  const HandModel a = BuildHand(pose), b = BuildHand(pose, turned);
  EXPECT_LT(cv::norm(a.points.at("palm_center") - b.points.at("palm_center")), 1e-12);
  const cv::Vec3d w = pose.wrist_m;
  EXPECT_GT(a.points.at("thumb_tip")[0] - w[0], 0.02);
  EXPECT_NEAR(b.points.at("thumb_tip")[0] - w[0], -(a.points.at("thumb_tip")[0] - w[0]), 1e-12);
  // The thumb rests out of the palm (volar): towards the camera, then away from it.
  EXPECT_LT(a.points.at("thumb_tip")[2], w[2]);
  EXPECT_GT(b.points.at("thumb_tip")[2], w[2]);
}

// A mirrored recording (as OpenNI writes): every image flipped left to right
// and the truth where the flipped image shows it, at the same depth.
TEST(Sensor, MirroredFramesMoveTheTruthWithTheImage) {
  const Calibration calib = PresetCalibration("kinect-synth");
  const KinectSensor sensor(calib, {});
  const auto seq = MakeSequence("open-hand");
  SequenceFrame f = seq->Frame(10, seq->NaturalFrames());
  DepthRender r = sensor.RenderDepth(f.scene, 3);
  const SequenceFrame before = f;
  const DepthRender r0{r.raw.clone(), r.ideal_z.clone(), r.shadow.clone(), r.shape.clone()};
  MirrorFrame(calib.depth_camera, &f, &r, nullptr);
  const PinholeCamera& cam = calib.depth_camera;
  for (const auto& [name, p] : before.hand->points) {
    const cv::Point2d a = cam.Project({p[0], p[1], p[2]});
    const cv::Vec3d q = f.hand->points.at(name);
    const cv::Point2d b = cam.Project({q[0], q[1], q[2]});
    EXPECT_NEAR(b.x, cam.width - 1 - a.x, 1e-6) << name;
    EXPECT_NEAR(b.y, a.y, 1e-6) << name;
    EXPECT_DOUBLE_EQ(q[2], p[2]);
  }
  for (int v : {100, 240, 400})
    for (int u : {0, 200, 639}) EXPECT_EQ(r.raw(v, cam.width - 1 - u), r0.raw(v, u));
}

TEST(Sensor, ChessboardCornersFoundWhereTheTruthProjectsThem) {
  const Calibration calib = PresetCalibration("kinect-synth");
  ChessboardOptions o;
  o.views = 4;
  const auto poses = ChessboardPoses(o, calib, 3);
  ASSERT_EQ(poses.size(), 4u);
  SensorOptions so;
  const KinectSensor sensor(calib, so);
  // The inner corners on the board's plane, row by row from its origin.
  std::vector<cv::Point3f> object;
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c)
      object.emplace_back(static_cast<float>(c * o.square_m), static_cast<float>(r * o.square_m),
                          0.f);
  for (size_t i = 0; i < poses.size(); ++i) {
    const Scene scene = ChessboardScene(o, poses[i]);
    const cv::Mat1b ir = sensor.RenderIr(scene, i);
    std::vector<cv::Point2f> found;
    ASSERT_TRUE(cv::findChessboardCornersSB(ir, {o.cols, o.rows}, found,
                                            cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY))
        << "view " << i;
    std::vector<cv::Point2f> truth;
    for (const auto& p : object) {
      const cv::Vec3d c = poses[i].t + poses[i].R * cv::Vec3d(p.x, p.y, p.z);
      const cv::Point2d px = calib.depth_camera.Project({c[0], c[1], c[2]});
      truth.emplace_back(static_cast<float>(px.x), static_cast<float>(px.y));
    }
    // OpenCV may start from either end of the board.
    double err_fwd = 0, err_rev = 0;
    for (size_t k = 0; k < truth.size(); ++k) {
      err_fwd = std::max(err_fwd, static_cast<double>(cv::norm(found[k] - truth[k])));
      err_rev =
          std::max(err_rev, static_cast<double>(cv::norm(found[truth.size() - 1 - k] - truth[k])));
    }
    EXPECT_LT(std::min(err_fwd, err_rev), 0.35) << "view " << i;
  }
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Synth, SameSeedIsByteIdenticalDifferentSeedDiffers) {
  TempDir dir;
  SynthOptions o;
  o.scene = "open-hand";
  o.frames = 3;
  o.seed = 11;
  o.output = dir / "a";
  RunSynth(o);
  o.output = dir / "b";
  o.jobs = 1;  // a different thread count must not change a byte
  RunSynth(o);
  o.seed = 12;
  o.output = dir / "c";
  RunSynth(o);
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir / "a"))
    names.push_back(e.path().filename().string());
  ASSERT_GE(names.size(), 9u);
  bool any_diff = false;
  for (const auto& n : names) {
    EXPECT_EQ(ReadAll(dir / "a" / n), ReadAll(dir / "b" / n)) << n;
    if (n[0] == 'd') any_diff |= ReadAll(dir / "a" / n) != ReadAll(dir / "c" / n);
  }
  EXPECT_TRUE(any_diff);
  EXPECT_EQ(FakenectSource(dir / "a").FrameCount(), 3);
}

TEST(Synth, GroundTruthCsvHasTheDocumentedColumns) {
  TempDir dir;
  SynthOptions o;
  o.scene = "pinch";
  o.frames = 5;
  o.output = dir / "p";
  RunSynth(o);
  std::ifstream in(dir / "p" / "groundtruth.csv");
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("frame,device_ts,host_s,thumb_tip_x,thumb_tip_y,thumb_tip_z,thumb_tip_"
                         "visible,index_tip_x",
                         0),
            0u);
  EXPECT_NE(header.find("wrist_ulnar_visible,object_x,object_y,object_z"), std::string::npos);
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    EXPECT_EQ(std::count(row.begin(), row.end(), ','),
              std::count(header.begin(), header.end(), ','));
  }
  EXPECT_EQ(rows, 5);
  // Frames and times agree with the recording.
  FakenectSource src(dir / "p");
  EXPECT_EQ(src.FrameCount(), 5);
}

TEST(Synth, ChessboardCaptureSetHasImagesDepthAndTruth) {
  TempDir dir;
  SynthOptions o;
  o.scene = "chessboard";
  o.frames = 2;
  o.output = dir / "cb";
  RunSynth(o);
  for (const char* f : {"0000-d.pgm", "0000-ir.png", "0000-c1.png", "0001-d.pgm", "truth.yaml",
                        "calibration.yaml", "synth.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / "cb" / f)) << f;
  const DepthPgm d = ReadDepthPgm(dir / "cb" / "0000-d.pgm", ByteOrderMode::kAuto, 0);
  EXPECT_EQ(d.order, ByteOrder::kBig);  // as in the Herrera captures
  cv::FileStorage fs((dir / "cb" / "truth.yaml").string(), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(fs["board"]["cols"]), 8);
  EXPECT_EQ(fs["views"].size(), 2u);
  const cv::Mat rgb = cv::imread((dir / "cb" / "0000-c1.png").string());
  EXPECT_EQ(rgb.size(), cv::Size(640, 480));
}

}  // namespace
}  // namespace depthgrasp::synth
