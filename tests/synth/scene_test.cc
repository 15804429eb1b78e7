#include "synth/scene.h"

#include <fstream>

#include "io/fakenect.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp::synth {
namespace {

using test::TempDir;

TEST(Synth, WallDepthIsExactWithoutNoise) {
  const Calibration calib = PresetCalibration("paper");
  const BackProjector bp(calib.depth_camera);
  Scene s;
  s.planes.push_back({{0, 0, 1.3}, {0, 0, -1}});
  const cv::Mat1f z = RenderDepth(s, bp);
  for (int i = 0; i < 640 * 480; i += 97) EXPECT_NEAR(z(i), 1.3, 1e-6);
  // Raw codes come back to the wall's depth within half a quantisation step.
  const DepthTable table(*calib.depth_model);
  const cv::Mat1w raw = RenderRaw(s, bp, table, {false, 1});
  const uint16_t code = raw(240, 320);
  const double step = table[static_cast<uint16_t>(code + 1)] - table[static_cast<uint16_t>(code - 1)];
  EXPECT_LE(std::abs(table[code] - 1.3), 0.5 * step + 1e-7);
}

TEST(Synth, SphereSilhouetteAndNearestPoint) {
  const Calibration calib = PresetCalibration("paper");
  const BackProjector bp(calib.depth_camera);
  Scene s;
  s.spheres.push_back({{0, 0, 1.0}, 0.1});
  const cv::Mat1f z = RenderDepth(s, bp);
  const int u = static_cast<int>(std::lround(calib.depth_camera.cx)), v = static_cast<int>(std::lround(calib.depth_camera.cy));
  EXPECT_NEAR(z(v, u), 0.9, 1e-3);
  // Silhouette radius: f r / sqrt(d^2 - r^2) = 594.2 * 0.1 / 0.995 = 59.7 px.
  int width = 0;
  for (int x = 0; x < 640; ++x) width += std::isfinite(z(v, x)) ? 1 : 0;
  EXPECT_NEAR(width / 2.0, 59.7, 1.5);
}

TEST(Synth, NoiseFollowsNguyenModel) {
  const Calibration calib = PresetCalibration("paper");
  const BackProjector bp(calib.depth_camera);
  const DepthTable table(*calib.depth_model);
  Scene s;
  s.planes.push_back({{0, 0, 2.0}, {0, 0, -1}});
  const cv::Mat1w raw = RenderRaw(s, bp, table, {true, 3});
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int i = 0; i < 640 * 480; ++i) {
    const double zz = table[raw(i)];
    sum += zz;
    sum2 += zz * zz;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double model = AxialNoiseSigma(2.0);  // 6.06 mm
  // Quantisation (step ~9 mm at 2 m with this model) adds variance step^2 / 12.
  const double step = table[table.MetresToRaw(2.0) + 1] - table[table.MetresToRaw(2.0)];
  EXPECT_NEAR(sd, std::sqrt(model * model + step * step / 12), 0.1 * model);
  EXPECT_NEAR(mean, 2.0, step);
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Synth, SameSeedIsByteIdenticalDifferentSeedDiffers) {
  TempDir dir;
  SynthOptions o;
  o.frames = 2;
  o.seed = 11;
  o.output = dir / "a";
  RunSynth(o);
  o.output = dir / "b";
  RunSynth(o);
  o.seed = 12;
  o.output = dir / "c";
  RunSynth(o);
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir / "a")) names.push_back(e.path().filename().string());
  ASSERT_GE(names.size(), 5u);
  bool any_diff = false;
  for (const auto& n : names) {
    EXPECT_EQ(ReadAll(dir / "a" / n), ReadAll(dir / "b" / n)) << n;
    if (n[0] == 'd') any_diff |= ReadAll(dir / "a" / n) != ReadAll(dir / "c" / n);
  }
  EXPECT_TRUE(any_diff);
  EXPECT_EQ(FakenectSource(dir / "a").FrameCount(), 2);
}

}  // namespace
}  // namespace depthgrasp::synth
