#include "camera/calibration.h"

#include <fstream>

#include "core/error.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::TempDir;

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Calibration, WriteReadRoundTripBothPresets) {
  TempDir dir;
  for (const char* name : {"paper", "rgbdemo", "kinect-synth"}) {
    const Calibration c = PresetCalibration(name);
    const auto path = dir / (std::string(name) + ".yaml");
    WriteCalibration(path, c);
    const Calibration r = ReadCalibration(path);
    EXPECT_DOUBLE_EQ(r.depth_camera.fx, c.depth_camera.fx);
    EXPECT_DOUBLE_EQ(r.depth_camera.cy, c.depth_camera.cy);
    for (int i = 0; i < 5; ++i)
      EXPECT_DOUBLE_EQ(r.depth_camera.distortion[i], c.depth_camera.distortion[i]);
    EXPECT_EQ(r.rgb_camera.has_value(), c.rgb_camera.has_value());
    EXPECT_LT(cv::norm(r.depth_from_rgb.R - c.depth_from_rgb.R), 1e-15);
    EXPECT_LT(cv::norm(r.depth_from_rgb.t - c.depth_from_rgb.t), 1e-15);
    EXPECT_EQ(r.depth_model->Type(), c.depth_model->Type());
    for (int raw = 0; raw < 2048; raw += 13) {
      const double a = r.depth_model->RawToMetres(static_cast<uint16_t>(raw)),
                   b = c.depth_model->RawToMetres(static_cast<uint16_t>(raw));
      EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << raw;
    }
    EXPECT_FALSE(r.provenance.at("source").empty());
  }
}

TEST(Calibration, PaperPresetHoldsThePrintedConstants) {
  const Calibration c = PresetCalibration("paper");
  EXPECT_NEAR(c.depth_camera.fx, 594.21434, 1e-5);
  EXPECT_NEAR(c.depth_camera.fy, 591.04054, 1e-5);
  EXPECT_NEAR(c.depth_camera.cx, 339.30781, 1e-5);
  EXPECT_NEAR(c.depth_camera.cy, 242.73914, 1e-5);
  EXPECT_EQ(c.depth_model->Type(), "tangent");
}

TEST(Calibration, RgbdemoExtrinsicsInvertRgbFromDepth) {
  const Calibration c = PresetCalibration("rgbdemo");
  // RGBDemo's T = (1.9985e-2, -7.4424e-4, -1.0917e-2) is rgb_from_depth.
  EXPECT_NEAR(c.depth_from_rgb.Inverse().t[0], 1.9985242312092553e-02, 1e-6);
  EXPECT_NEAR(c.depth_from_rgb.Inverse().t[2], -1.0916736334336222e-02, 1e-6);
  EXPECT_NEAR(c.depth_from_rgb.Inverse().R(0, 2), -1.7487233004436643e-02, 1e-6);
}

TEST(Calibration, ShippedFilesMatchPresets) {
  for (const char* name : {"paper", "rgbdemo", "kinect-synth"}) {
    const auto path = std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "calibration" /
                      (std::string(name) + ".yaml");
    const Calibration file = ReadCalibration(path);
    const Calibration preset = PresetCalibration(name);
    EXPECT_DOUBLE_EQ(file.depth_camera.fx, preset.depth_camera.fx) << name;
    EXPECT_LT(cv::norm(file.depth_from_rgb.t - preset.depth_from_rgb.t), 1e-12) << name;
    // Readable by plain cv::FileStorage, as any OpenCV user would.
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    cv::Mat K;
    fs["depth_camera"]["camera_matrix"] >> K;
    EXPECT_DOUBLE_EQ(K.at<double>(0, 0), preset.depth_camera.fx) << name;
  }
}

TEST(Calibration, RefusesBadFilesNamingTheField) {
  TempDir dir;
  WriteCalibration(dir / "good.yaml", PresetCalibration("rgbdemo"));
  const std::string good = Slurp(dir / "good.yaml");
  auto variant = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  // A missing field.
  const size_t model_at = good.find("depth_model:"), prov_at = good.find("provenance:");
  ASSERT_LT(model_at, prov_at);
  const std::string no_model = good.substr(0, model_at) + good.substr(prov_at);
  ExpectThrowWith<DataError>([&] { ReadCalibration(variant("a.yaml", no_model)); },
                             {"a.yaml", "depth_model: missing"});
  std::string no_c1 = good;
  const size_t c1_at = no_c1.find("   c1_per_m:");
  ASSERT_NE(c1_at, std::string::npos);
  no_c1.erase(c1_at, no_c1.find('\n', c1_at) + 1 - c1_at);
  ExpectThrowWith<DataError>([&] { ReadCalibration(variant("b.yaml", no_c1)); },
                             {"b.yaml", "depth_model.c1_per_m: missing"});
  // A NaN.
  std::string nan_k = good;
  const size_t k_at = nan_k.find("data: [ ", nan_k.find("camera_matrix")) + 8;
  nan_k.replace(k_at, nan_k.find(',', k_at) - k_at, ".Nan");
  ExpectThrowWith<DataError>([&] { ReadCalibration(variant("c.yaml", nan_k)); },
                             {"c.yaml", "depth_camera.camera_matrix", "not finite"});
  // A matrix that is not a rotation: its first entry doubled.
  std::string scaled = good;
  const size_t r_at = scaled.find("data: [ ", scaled.find("rotation: !!opencv-matrix")) + 8;
  scaled.replace(r_at, scaled.find(',', r_at) - r_at, "2.0");
  ExpectThrowWith<DataError>([&] { ReadCalibration(variant("d.yaml", scaled)); },
                             {"d.yaml", "depth_from_rgb.rotation", "not a rotation"});
  // A matrix declaring a huge size (OpenCV would allocate it): refused from the
  // declaration (found by the calibration fuzz target).
  std::string huge = good;
  const size_t rows_at = huge.find("rows: 3", huge.find("camera_matrix"));
  ASSERT_NE(rows_at, std::string::npos);
  huge.replace(rows_at, 7, "rows: 300000000");
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("h.yaml", huge)); },
      {"h.yaml", "depth_camera.camera_matrix", "declares 300000000x3", "expected 3x3"});
  // A section that is a list or a number where a map belongs (OpenCV throws
  // on a key looked up in it; found by the fuzz target too).
  for (const std::string& text :
       {std::string("%YAML:1.0\n---\ndepth_camera: [ 1, 2 ]\n"),
        std::string("%YAML:1.0\n---\ndepth_camera: 3\n"),
        good.substr(0, good.find("depth_model:")) + "depth_model: [ tangent ]\n"})
    ExpectThrowWith<DataError>([&] { ReadCalibration(variant("m.yaml", text)); }, {"m.yaml"});
  // Text OpenCV's YAML reader would never return from (found by the fuzz
  // target), refused by the line it is on; and control characters.
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("y1.yaml", "%YAML:1.depth_camera:\n   image_width: 640\n")); },
      {"y1.yaml", "byte 0", "line 1", "expected the directive %YAML:1.0"});
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("y2.yaml", "%YAML:1.0\n---%YAML:1.0\n")); },
      {"y2.yaml", "byte 10", "line 2", "expected key: value"});
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("y3.yaml", "%YAML:1.0\n YAML:10\n-f--\normh_D\n")); },
      {"y3.yaml", "line 2", "' YAML:10'", "expected key: value"});
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("y4.yaml", std::string("%YAML:1.0\na: \x01\n"))); },
      {"y4.yaml", "byte 13", "control character 1"});
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("y5.yaml", "%YAML:1.0\na: [ 1, 2,\n   x ]\n")); },
      {"y5.yaml", "line 3", "expected numbers continuing a [ list ]"});
  // Not a calibration at all, and absent.
  ExpectThrowWith<DataError>(
      [&] { ReadCalibration(variant("e.yaml", "%YAML:1.0\n---\nfoo: 1\n")); },
      {"e.yaml", "depth_camera: missing"});
  ExpectThrowWith<DataError>([&] { ReadCalibration(dir / "none.yaml"); },
                             {"none.yaml", "not found"});
}

TEST(Calibration, WriterRefusesInvalidCalibration) {
  TempDir dir;
  Calibration c = PresetCalibration("paper");
  c.depth_camera.fx = -3;
  EXPECT_THROW(WriteCalibration(dir / "x.yaml", c), UsageError);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.yaml"));
}

}  // namespace
}  // namespace depthgrasp
