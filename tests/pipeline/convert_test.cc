#include "pipeline/convert.h"

#include <fstream>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>
#include <opencv2/rgbd.hpp>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "exr_util.h"
#include "io/fakenect.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::ReadExrChannel;
using test::TempDir;

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A small synthetic recording rendered through the paper preset (no distortion,
// so OpenCV's depthTo3d is an independent reference).
std::filesystem::path MakeRecording(const TempDir& dir, int frames = 3) {
  synth::SynthOptions o;
  o.calibration = "preset:paper";
  o.output = dir / "rec";
  o.frames = frames;
  o.seed = 7;
  synth::RunSynth(o);
  return o.output;
}

ConvertOptions Options(const std::filesystem::path& in, const std::filesystem::path& out,
                       CloudFormat format) {
  ConvertOptions o;
  o.input = in;
  o.calibration = (in / "calibration.yaml").string();
  o.output = out;
  o.format = format;
  return o;
}

TEST(Convert, PcdPointsEqualBackProjectionOfTheRecording) {
  TempDir dir;
  const auto rec = MakeRecording(dir);
  ConvertOptions o = Options(rec, dir / "pcd", CloudFormat::kPcd);
  o.organized = true;
  o.jobs = 2;
  const ConvertSummary s = RunConvert(o);
  EXPECT_EQ(s.frames_written, 3);
  // Independent path: read the frame, back-project with OpenCV's rgbd module.
  const Calibration calib = ReadCalibration(rec / "calibration.yaml");
  FakenectSource src(rec);
  const RawFrame f = src.Read(1);
  const DepthTable table(*calib.depth_model);
  cv::Mat1f z;
  BackProjector::RawToDepth(f.depth, table, &z);
  cv::Mat expect;
  cv::rgbd::depthTo3d(z, cv::Mat(calib.depth_camera.K()), expect);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile((dir / "pcd" / "frame_000001.pcd").string(), cloud), 0);
  ASSERT_EQ(cloud.width, 640u);
  ASSERT_EQ(cloud.height, 480u);
  cv::Mat3f got(480, 640);
  for (int i = 0; i < 640 * 480; ++i)
    got(i) = cv::Vec3f(cloud.points[i].x, cloud.points[i].y, cloud.points[i].z);
  test::ExpectPointsNear(got, expect, 1e-6);
  // Summary next to the outputs, with options and version.
  std::ifstream in(dir / "pcd" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["summary"]["frames_written"], 3);
  EXPECT_EQ(j["options"]["organized"], true);
  EXPECT_FALSE(j["version"].get<std::string>().empty());
  EXPECT_GT(j["summary"]["depth_max_m"].get<double>(), 2.0);
}

TEST(Convert, PlyAndExrReadBack) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 2);
  ConvertOptions o = Options(rec, dir / "ply", CloudFormat::kPly);
  o.first_frame = 1;
  o.end_frame = 2;
  EXPECT_EQ(RunConvert(o).frames_written, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "ply" / "frame_000000.ply"));
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPLYFile((dir / "ply" / "frame_000001.ply").string(), cloud), 0);
  EXPECT_GT(cloud.size(), 200000u);

  ConvertOptions e = Options(rec, dir / "exr", CloudFormat::kExr);
  RunConvert(e);
  const cv::Mat1f depth = ReadExrChannel(dir / "exr" / "frame_000000.exr", "Z");
  const Calibration calib = ReadCalibration(rec / "calibration.yaml");
  const DepthTable table(*calib.depth_model);
  const RawFrame f = FakenectSource(rec).Read(0);
  for (int i = 0; i < 640 * 480; i += 101) {
    const float want = table[f.depth(i)];
    if (std::isnan(want))
      EXPECT_TRUE(std::isnan(depth(i)));
    else
      EXPECT_EQ(depth(i), want);
  }
}

TEST(Convert, RefusesExistingOutputWithoutOverwrite) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 1);
  ConvertOptions o = Options(rec, dir / "out", CloudFormat::kPcd);
  RunConvert(o);
  const auto stamp = std::filesystem::last_write_time(dir / "out" / "frame_000000.pcd");
  ExpectThrowWith<UsageError>([&] { RunConvert(o); }, {"out", "--overwrite"});
  EXPECT_EQ(std::filesystem::last_write_time(dir / "out" / "frame_000000.pcd"), stamp);
  o.overwrite = true;
  EXPECT_EQ(RunConvert(o).frames_written, 1);
}

TEST(Convert, BadFrameFailsCleanlyOrIsSkipped) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 3);
  // Corrupt frame 1: truncate its depth file.
  std::ifstream index(rec / "INDEX.txt");
  std::string line, victim;
  int depth_seen = 0;
  while (std::getline(index, line))
    if (line[0] == 'd' && depth_seen++ == 1) victim = line;
  std::filesystem::resize_file(rec / victim, 5000);
  ConvertOptions o = Options(rec, dir / "out", CloudFormat::kPcd);
  ExpectThrowWith<DataError>([&] { RunConvert(o); }, {victim, "frame 1", "truncated"});
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  // Nothing half-written beside it either.
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".out.partial"), std::string::npos) << e.path();

  o.skip_bad_frames = true;
  const ConvertSummary s = RunConvert(o);
  EXPECT_EQ(s.frames_written, 2);
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_EQ(s.skipped[0].frame, 1);
  std::ifstream in(dir / "out" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["summary"]["skipped"][0]["frame"], 1);
}

// A truncated accelerometer file: `convert` does not use the readings, so it
// converts every frame and counts the bad file in summary.json; `track` (whose
// summary sets the grasp simulation's gravity) refuses the frame naming the
// file, or skips it with --skip-bad-frames.
TEST(Convert, TruncatedAccelerometerIsCountedWhereUnusedAndRefusedWhereUsed) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 3);
  std::ifstream index(rec / "INDEX.txt");
  std::string line, last_accel, victim;
  int depth_seen = 0;
  while (std::getline(index, line)) {
    if (line[0] == 'a') last_accel = line;
    if (line[0] == 'd' && depth_seen++ == 1) victim = last_accel;  // frame 1's reading
  }
  ASSERT_FALSE(victim.empty());
  std::filesystem::resize_file(rec / victim, 7);
  const ConvertSummary s = RunConvert(Options(rec, dir / "out", CloudFormat::kPcd));
  EXPECT_EQ(s.frames_written, 3);
  std::ifstream in(dir / "out" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["source_metadata"]["accelerometer_warnings"]["bad_files"], 1);
  EXPECT_NE(j["source_metadata"]["accelerometer_warnings"]["first"].get<std::string>().find(victim),
            std::string::npos);

  TrackOptions t;
  t.input = rec;
  t.calibration = (rec / "calibration.yaml").string();
  t.output = dir / "track";
  ExpectThrowWith<DataError>([&] { RunTrack(t); }, {victim, "frame 1", "7 bytes, expected 12"});
  EXPECT_FALSE(std::filesystem::exists(dir / "track"));
  t.skip_bad_frames = true;
  const TrackSummary ts = RunTrack(t);
  EXPECT_EQ(ts.frames, 2);
  ASSERT_EQ(ts.skipped.size(), 1u);
  EXPECT_EQ(ts.skipped[0].first, 1);
}

// A damaged accelerometer dump that no frame uses (a later reading comes before
// the next frame) is named in every summary, not passed over.
TEST(Convert, ADamagedUnusedAccelerometerFileIsNamedInEverySummary) {
  DG_REQUIRE_DATASET(real, "fakenect-office-short");
  TempDir dir;
  const auto rec = dir / "rec";
  std::filesystem::copy(real, rec);
  for (const auto& e : std::filesystem::directory_iterator(rec))
    std::filesystem::permissions(e.path(), std::filesystem::perms::owner_write,
                                 std::filesystem::perm_options::add);
  std::ifstream index(rec / "INDEX.txt");
  std::string line, first_accel;
  while (std::getline(index, line))
    if (line[0] == 'a' && first_accel.empty()) first_accel = line;
  ASSERT_FALSE(first_accel.empty());
  std::filesystem::resize_file(rec / first_accel, 5);
  ConvertOptions o;
  o.input = rec;
  o.calibration = "preset:rgbdemo";
  o.output = dir / "out";
  const ConvertSummary s = RunConvert(o);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find(first_accel), std::string::npos);
  EXPECT_NE(s.warnings[0].find("5 bytes, expected 12"), std::string::npos);
  std::ifstream in(dir / "out" / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(in)["summary"]["warnings"].size(), 1u);
  TrackOptions t;
  t.input = rec;
  t.calibration = "preset:rgbdemo";
  t.output = dir / "track";
  const TrackSummary ts = RunTrack(t);
  ASSERT_FALSE(ts.Warnings().empty());
  EXPECT_NE(ts.Warnings()[0].find(first_accel), std::string::npos);
  std::ifstream tin(dir / "track" / "summary.json");
  const auto tj = nlohmann::json::parse(tin);
  EXPECT_NE(tj["summary"]["warnings"][0].get<std::string>().find("5 bytes"), std::string::npos);
}

// Without -c, a recording that describes no camera is read through a Kinect v1's
// calibration, and the summary says so.
TEST(Convert, WithoutACalibrationAKinectsIsUsedAndNamed) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 1);
  ConvertOptions o;
  o.input = rec;
  o.output = dir / "out";
  o.format = CloudFormat::kExr;
  const ConvertSummary s = RunConvert(o);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("preset:rgbdemo"), std::string::npos);
  const RawFrame f = FakenectSource(rec).Read(0);
  const DepthTable table = MakeDepthTable(PresetCalibration("rgbdemo"));
  const cv::Mat1f z = ReadExrChannel(dir / "out" / "frame_000000.exr", "Z");
  for (int i = 0; i < 640 * 480; i += 97) {
    if (std::isfinite(table[f.depth(i)])) {
      EXPECT_EQ(z(i), table[f.depth(i)]);
    }
  }
}

TEST(Convert, InterruptLeavesNoOutput) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 2);
  ConvertOptions o = Options(rec, dir / "out", CloudFormat::kPcd);
  RequestInterruptForTesting(true);
  EXPECT_THROW(RunConvert(o), Interrupted);
  RequestInterruptForTesting(false);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(Convert, OptionChecksNameTheField) {
  ConvertOptions o;
  o.input = "x";
  o.calibration = "preset:paper";
  o.output = "y";
  o.jobs = -2;
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("jobs = -2"), std::string::npos) << why;
  int64_t a = 0, b = 0;
  ParseFrameRange("3:10", &a, &b);
  EXPECT_EQ(a, 3);
  EXPECT_EQ(b, 10);
  ParseFrameRange("5:", &a, &b);
  EXPECT_EQ(b, -1);
  EXPECT_THROW(ParseFrameRange("9:2", &a, &b), UsageError);
  EXPECT_THROW(ParseFrameRange("x:2", &a, &b), UsageError);
}

// The other commands over recordings check the frame rate as convert does;
// evaluate checks its paths before reading anything.
TEST(Track, OptionChecksNameTheField) {
  TrackOptions t;
  t.input = "x";
  t.calibration = "preset:paper";
  t.output = "y";
  for (double fps : {0.0, -30.0, std::nan(""), HUGE_VAL}) {
    t.recording.fps = fps;
    std::string why;
    EXPECT_FALSE(t.Check(&why)) << fps;
    EXPECT_EQ(why.rfind("recording.fps = ", 0), 0u) << why;
    EXPECT_THROW(RunTrack(t), UsageError);
  }
  EvaluateOptions e;
  e.track = "t";
  e.output = "e";
  std::string why;
  EXPECT_FALSE(e.Check(&why));
  EXPECT_EQ(why,
            "evaluate.groundtruth = '': expected one of groundtruth (3D truth) and labels (2D "
            "pixel labels)");
  e.input = "rec";
  e.groundtruth = "g.csv";
  EXPECT_FALSE(e.Check(&why));
  EXPECT_EQ(why, "evaluate.input = 'rec': the recording is read only with labels");
  e.input.clear();
  e.output = "t";
  EXPECT_FALSE(e.Check(&why));
  EXPECT_NE(why.find("must differ from the track folder"), std::string::npos) << why;
}

TEST(Convert, ColorRequiresAnRgbCamera) {
  TempDir dir;
  const auto rec = MakeRecording(dir, 1);
  ConvertOptions o = Options(rec, dir / "out", CloudFormat::kPcd);
  o.color = true;
  ExpectThrowWith<UsageError>([&] { RunConvert(o); }, {"color", "rgb_camera"});
}

TEST(Convert, RealRecordingWithColor) {
  DG_REQUIRE_DATASET(path, "fakenect-office-short");
  TempDir dir;
  ConvertOptions o;
  o.input = path;
  o.calibration = "preset:rgbdemo";
  o.output = dir / "out";
  o.color = true;
  const ConvertSummary s = RunConvert(o);
  EXPECT_EQ(s.frames_written, 4);
  EXPECT_EQ(s.frames_without_color, 1);  // frame 0 precedes every RGB image
  pcl::PointCloud<pcl::PointXYZRGBA> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile((dir / "out" / "frame_000001.pcd").string(), cloud), 0);
  int64_t coloured = 0, without = 0;
  for (const auto& p : cloud.points) {
    coloured += p.a == 255;
    without += p.a == 0;
    if (p.a == 0) {
      EXPECT_EQ(p.r | p.g | p.b, 0);
    }
  }
  EXPECT_GT(coloured, static_cast<int64_t>(cloud.size() / 2));
  EXPECT_GT(without, 0);  // the points outside the RGB image are told apart from black
  EXPECT_EQ(coloured + without, static_cast<int64_t>(cloud.size()));
  // One layout in the folder: frame 0, which has no RGB image, has colour fields too,
  // every point without a colour.
  const std::string head0 = Slurp(dir / "out" / "frame_000000.pcd").substr(0, 200);
  EXPECT_NE(head0.find("FIELDS x y z rgb"), std::string::npos) << head0;
  pcl::PointCloud<pcl::PointXYZRGBA> first;
  ASSERT_EQ(pcl::io::loadPCDFile((dir / "out" / "frame_000000.pcd").string(), first), 0);
  for (const auto& p : first.points) ASSERT_EQ(p.a, 0);
  EXPECT_FALSE(s.warnings.empty());
  // Office walls at 1-3 m.
  EXPECT_GT(s.depth_min_m, 0.5);
  EXPECT_LT(s.depth_max_m, 10.0);
}

}  // namespace
}  // namespace depthgrasp
