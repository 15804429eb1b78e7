// convert over the published layouts: a real fakenect recording written again as
// TUM RGB-D (by convert itself) and as a ROS bag (by rosbag), each read back to
// the depth every pixel had.
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <gtest/gtest.h>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "core/error.h"
#include "exr_util.h"
#include "io/cloud_writers.h"
#include "io/fakenect.h"
#include "io/open_recording.h"
#include "pipeline/convert.h"
#include "ros_test_util.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

namespace fs = std::filesystem;
using test::ReadExrChannel;
using test::TempDir;

ConvertOptions Exr(const fs::path& in, const std::string& calibration, const fs::path& out) {
  ConvertOptions o;
  o.input = in;
  o.calibration = calibration;
  o.output = out;
  o.format = CloudFormat::kExr;
  o.organized = true;
  return o;
}

// Largest |z_a - z_b| over pixels where both have depth; counts pixels where one has.
double WorstZ(const fs::path& a, const fs::path& b, int64_t* one_sided) {
  const cv::Mat1f za = ReadExrChannel(a, "Z"), zb = ReadExrChannel(b, "Z");
  EXPECT_EQ(za.size(), zb.size());
  double worst = 0;
  *one_sided = 0;
  for (int i = 0; i < za.rows * za.cols; ++i) {
    const bool ha = std::isfinite(za(i)), hb = std::isfinite(zb(i));
    if (ha != hb) ++*one_sided;
    if (ha && hb) worst = std::max(worst, std::abs(static_cast<double>(za(i)) - zb(i)));
  }
  return worst;
}

TEST(ConvertFormats, FakenectThroughTumGivesTheSameDepthWithinItsQuantisation) {
  DG_REQUIRE_DATASET(rec, "fakenect-office-short");
  TempDir dir;
  RunConvert(Exr(rec, "preset:rgbdemo", dir / "direct"));
  ConvertOptions tum = Exr(rec, "preset:rgbdemo", dir / "tum");
  tum.organized = false;
  tum.tum = true;
  tum.tum_register = false;
  RunConvert(tum);
  // Read back without a calibration: the folder's dataset.yaml names its camera.
  RunConvert(Exr(dir / "tum", "", dir / "back"));
  FakenectSource src(rec);
  auto back = OpenRecording(dir / "tum");
  ASSERT_EQ(back->FrameCount(), src.FrameCount());
  for (int64_t i = 0; i < *src.FrameCount(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.exr", static_cast<long long>(i));
    int64_t one_sided = 0;
    // 5000 per metre: half a unit is 0.1 mm, and float's own rounding at 4 m.
    EXPECT_LE(WorstZ(dir / "direct" / name, dir / "back" / name, &one_sided), 1e-4 + 1e-6);
    EXPECT_EQ(one_sided, 0);
    EXPECT_DOUBLE_EQ(back->Read(i).host_s, src.Read(i).host_s);
  }
}

TEST(ConvertFormats, RegisteredTumDepthLiesOnTheSameSurfaces) {
  DG_REQUIRE_DATASET(rec, "fakenect-office-short");
  TempDir dir;
  ConvertOptions tum = Exr(rec, "preset:rgbdemo", dir / "tum");
  tum.organized = false;
  tum.tum = true;
  tum.end_frame = 1;
  RunConvert(tum);
  // The registered image, back-projected through the RGB camera and taken to the
  // depth camera, must land on the depth camera's own pixels at their depth.
  const Calibration calib = PresetCalibration("rgbdemo");
  auto back = OpenRecording(dir / "tum");
  ASSERT_TRUE(back->Intrinsics()->registered_to_rgb);
  const RawFrame f = back->Read(0);
  const RawFrame raw = FakenectSource(rec).Read(0);
  cv::Mat1f z_depth;
  BackProjector::RawToDepth(raw.depth, MakeDepthTable(calib), &z_depth);
  int64_t checked = 0, close = 0;
  for (int v = 0; v < 480; v += 3)
    for (int u = 0; u < 640; u += 3) {
      if (f.depth(v, u) == 0) continue;
      const double z = f.depth(v, u) * f.metres_per_unit;
      const cv::Point2d n = calib.rgb_camera->Unproject({double(u), double(v)});
      const cv::Vec3d p =
          calib.depth_from_rgb.R * cv::Vec3d(n.x * z, n.y * z, z) + calib.depth_from_rgb.t;
      const cv::Point2d px = calib.depth_camera.Project({p[0], p[1], p[2]});
      const int du = static_cast<int>(std::lround(px.x)), dv = static_cast<int>(std::lround(px.y));
      if (du < 0 || dv < 0 || du >= 640 || dv >= 480 || !std::isfinite(z_depth(dv, du))) continue;
      ++checked;
      // Within a pixel's slope at a depth edge is not asked; on surfaces, 1 % of z.
      if (std::abs(z_depth(dv, du) - p[2]) < 0.01 * p[2]) ++close;
    }
  ASSERT_GT(checked, 10000);
  EXPECT_GT(static_cast<double>(close) / checked, 0.97);
}

TEST(ConvertFormats, RealRecordingAsRosBagReadsBackEveryPixelAndItsClock) {
  DG_REQUIRE_DATASET(rec, "fakenect-office-short");
  TempDir dir;
  const Calibration calib = PresetCalibration("rgbdemo");
  FakenectSource src(rec);
  const fs::path bag_path = dir / "office.bag";
  std::vector<cv::Mat1f> truth;
  {
    rosbag::Bag bag(bag_path.string(), rosbag::bagmode::Write);
    sensor_msgs::CameraInfo info;
    info.width = 640, info.height = 480;
    const auto& c = calib.depth_camera;
    info.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
    info.D.assign(c.distortion.begin(), c.distortion.end());
    info.distortion_model = "plumb_bob";
    for (int64_t i = 0; i < *src.FrameCount(); ++i) {
      const RawFrame f = src.Read(i);
      cv::Mat1f z;
      BackProjector::RawToDepth(f.depth, MakeDepthTable(calib), &z);
      truth.push_back(z);
      cv::Mat1w mm(480, 640);
      for (int k = 0; k < 640 * 480; ++k)
        mm(k) = std::isfinite(z(k)) ? static_cast<uint16_t>(std::lround(z(k) * 1e3)) : 0;
      const ros::Time t(f.host_s);
      bag.write("/camera/depth/image", t, test::ImageMsg(z, "32FC1", f.host_s));
      bag.write("/camera/depth/image_raw", t, test::ImageMsg(mm, "16UC1", f.host_s));
      info.header.stamp = t;
      bag.write("/camera/depth/camera_info", t, info);
    }
  }
  for (const std::string topic : {"/camera/depth/image", "/camera/depth/image_raw"}) {
    ConvertOptions o = Exr(bag_path, "", dir / ("out" + std::to_string(topic.size())));
    o.recording.topic = topic;
    EXPECT_EQ(RunConvert(o).frames_written, *src.FrameCount());
    const double tol = topic == "/camera/depth/image" ? 0.0 : 0.5e-3 + 1e-6;
    for (size_t i = 0; i < truth.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.exr", i);
      const cv::Mat1f z = ReadExrChannel(o.output / name, "Z");
      double worst = 0;
      int64_t mismatched = 0;
      for (int k = 0; k < 640 * 480; ++k) {
        if (std::isfinite(z(k)) != std::isfinite(truth[i](k))) ++mismatched;
        if (std::isfinite(z(k)) && std::isfinite(truth[i](k)))
          worst = std::max(worst, std::abs(static_cast<double>(z(k)) - truth[i](k)));
      }
      EXPECT_LE(worst, tol) << topic << " frame " << i;
      EXPECT_EQ(mismatched, 0) << topic << " frame " << i;
    }
  }
  // The bag's clock is the recording's: the same duration.
  RecordingOptions ro;
  auto bag = OpenRecording(bag_path, ro);
  EXPECT_NEAR(bag->Read(*bag->FrameCount() - 1).host_s - bag->Read(0).host_s,
              src.Read(*src.FrameCount() - 1).host_s - src.Read(0).host_s, 1e-6);
}

}  // namespace
}  // namespace depthgrasp
