#include "io/cloud_writers.h"

#include <fstream>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "core/error.h"
#include "io/png_source.h"

#include <opencv2/imgcodecs.hpp>
#include "exr_util.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ReadExrChannel;
using test::TempDir;

cv::Mat3f RandomCloud(uint32_t seed) {
  cv::Mat3f xyz(480, 640);
  cv::RNG rng(seed);
  for (int i = 0; i < xyz.rows * xyz.cols; ++i) {
    if (rng.uniform(0.0, 1.0) < 0.2) {
      xyz(i) = cv::Vec3f(NAN, NAN, NAN);
    } else {
      const float z = static_cast<float>(rng.uniform(0.5, 4.0));
      xyz(i) = cv::Vec3f(static_cast<float>(rng.uniform(-1.0, 1.0)) * z,
                         static_cast<float>(rng.uniform(-1.0, 1.0)) * z, z);
    }
  }
  return xyz;
}

template <typename PointT>
void ExpectCloudEquals(const pcl::PointCloud<PointT>& cloud, const cv::Mat3f& xyz,
                       const cv::Mat3b& rgb, bool organized) {
  if (organized) {
    ASSERT_EQ(cloud.width, 640u);
    ASSERT_EQ(cloud.height, 480u);
  } else {
    ASSERT_EQ(cloud.height, 1u);
  }
  size_t k = 0;
  for (int i = 0; i < xyz.rows * xyz.cols; ++i) {
    const cv::Vec3f& p = xyz(i);
    if (!organized && std::isnan(p[2])) continue;
    ASSERT_LT(k, cloud.size());
    const PointT& q = cloud.points[k++];
    if (std::isnan(p[2])) {
      EXPECT_TRUE(std::isnan(q.z));
      continue;
    }
    ASSERT_EQ(q.x, p[0]);
    ASSERT_EQ(q.y, p[1]);
    ASSERT_EQ(q.z, p[2]);
    if constexpr (!std::is_same_v<PointT, pcl::PointXYZ>) {
      ASSERT_EQ(q.r, rgb(i)[0]);
      ASSERT_EQ(q.g, rgb(i)[1]);
      ASSERT_EQ(q.b, rgb(i)[2]);
      ASSERT_EQ(q.a, 255);
    }
  }
  EXPECT_EQ(k, cloud.size());
}

TEST(CloudWriters, PclReadsBackPcdAndPlyPointForPoint) {
  TempDir dir;
  const cv::Mat3f xyz = RandomCloud(3);
  cv::Mat3b rgb(480, 640);
  cv::randu(rgb, 0, 255);
  for (bool organized : {false, true}) {
    for (CloudFormat format : {CloudFormat::kPcd, CloudFormat::kPly}) {
      if (format == CloudFormat::kPly && organized)
        continue;  // PLY has no organized layout in PCL's reader
      const auto path = dir / (std::string("c") + (organized ? "o" : "u") + Extension(format));
      WriteCloud(path, format, xyz, cv::Mat3b(), {organized, true});
      pcl::PointCloud<pcl::PointXYZ> cloud;
      ASSERT_EQ(format == CloudFormat::kPcd ? pcl::io::loadPCDFile(path.string(), cloud)
                                            : pcl::io::loadPLYFile(path.string(), cloud),
                0);
      ExpectCloudEquals(cloud, xyz, rgb, organized);

      const auto cpath = dir / (std::string("rgb") + (organized ? "o" : "u") + Extension(format));
      WriteCloud(cpath, format, xyz, rgb, {organized, true});
      pcl::PointCloud<pcl::PointXYZRGBA> ccloud;
      ASSERT_EQ(format == CloudFormat::kPcd ? pcl::io::loadPCDFile(cpath.string(), ccloud)
                                            : pcl::io::loadPLYFile(cpath.string(), ccloud),
                0);
      ExpectCloudEquals(ccloud, xyz, rgb, organized);
    }
  }
}

std::string FileBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The binary PCD and PLY writers are the project's own; their files are PCL's
// byte for byte, for every layout: PCL's writers on the same points are the truth.
template <typename PointT>
pcl::PointCloud<PointT> PclCloud(const cv::Mat3f& xyz, const cv::Mat3b& rgb, bool organized,
                                 const cv::Mat1b& has_color = cv::Mat1b()) {
  pcl::PointCloud<PointT> c;
  for (int i = 0; i < xyz.rows * xyz.cols; ++i) {
    if (!organized && std::isnan(xyz(i)[2])) continue;
    PointT p;
    p.x = xyz(i)[0], p.y = xyz(i)[1], p.z = xyz(i)[2];
    if constexpr (!std::is_same_v<PointT, pcl::PointXYZ>) {
      p.r = rgb(i)[0], p.g = rgb(i)[1], p.b = rgb(i)[2];
      p.a = has_color.empty() || has_color(i) ? 255 : 0;
    }
    c.push_back(p);
  }
  if (organized) c.width = xyz.cols, c.height = xyz.rows, c.is_dense = false;
  return c;
}

template <typename PointT>
int WriteWithPcl(const std::filesystem::path& path, CloudFormat format,
                 const pcl::PointCloud<PointT>& c) {
  if (format == CloudFormat::kPcd) return pcl::io::savePCDFileBinary(path.string(), c);
  pcl::PLYWriter w;
  return w.write(path.string(), c, /*binary=*/true, /*use_camera=*/false);
}

// With colour: PCD as PointXYZRGB (alpha in the packed rgb), PLY as
// PointXYZRGBA (an alpha property); points without a colour have alpha 0.
TEST(CloudWriters, BinaryPcdAndPlyArePclsByteForByte) {
  TempDir dir;
  const cv::Mat3f xyz = RandomCloud(5);
  cv::Mat3b rgb(480, 640);
  cv::randu(rgb, 0, 255);
  cv::Mat1b has_color(480, 640);
  cv::randu(has_color, 0, 2);
  has_color *= 255;
  const int64_t valid =
      std::count_if(xyz.begin(), xyz.end(), [](const cv::Vec3f& p) { return std::isfinite(p[2]); });
  for (CloudFormat format : {CloudFormat::kPcd, CloudFormat::kPly}) {
    for (bool organized : {false, true}) {
      for (bool color : {false, true}) {
        const std::string name =
            std::string(organized ? "o" : "u") + (color ? "rgb" : "xyz") + Extension(format);
        const auto ours = dir / name, pcls = dir / ("pcl-" + name);
        EXPECT_EQ(WriteCloud(ours, format, xyz, color ? rgb : cv::Mat3b(), {organized, true},
                             color ? has_color : cv::Mat1b())
                      .valid,
                  valid)
            << name;
        const int rc =
            !color ? WriteWithPcl(pcls, format, PclCloud<pcl::PointXYZ>(xyz, rgb, organized))
            : format == CloudFormat::kPcd
                ? WriteWithPcl(pcls, format,
                               PclCloud<pcl::PointXYZRGB>(xyz, rgb, organized, has_color))
                : WriteWithPcl(pcls, format,
                               PclCloud<pcl::PointXYZRGBA>(xyz, rgb, organized, has_color));
        ASSERT_EQ(rc, 0) << name;
        const std::string a = FileBytes(ours), b = FileBytes(pcls);
        ASSERT_EQ(a.size(), b.size()) << name;
        EXPECT_TRUE(a == b) << name << ": files differ";
      }
    }
  }
}

// ASCII clouds come from PCL's own writers through the plugin; PCL reads
// them back to the points within the digits it prints (six significant ones
// in PLY).
template <typename PointT>
void ExpectAsciiReadsBack(const std::filesystem::path& path, CloudFormat format,
                          const cv::Mat3f& xyz, const cv::Mat3b& rgb, const cv::Mat1b& has_color,
                          int64_t valid) {
  EXPECT_NE(FileBytes(path).find(format == CloudFormat::kPcd ? "DATA ascii" : "format ascii"),
            std::string::npos);
  pcl::PointCloud<PointT> cloud;
  ASSERT_EQ(format == CloudFormat::kPcd ? pcl::io::loadPCDFile(path.string(), cloud)
                                        : pcl::io::loadPLYFile(path.string(), cloud),
            0);
  ASSERT_EQ(static_cast<int64_t>(cloud.size()), valid);
  size_t k = 0;
  for (int i = 0; i < xyz.rows * xyz.cols; ++i) {
    if (std::isnan(xyz(i)[2])) continue;
    const PointT& q = cloud.points[k++];
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(q.data[c], xyz(i)[c], 1e-5 * std::max(1.0f, std::abs(xyz(i)[c]))) << path;
    if constexpr (!std::is_same_v<PointT, pcl::PointXYZ>) {
      ASSERT_EQ(q.r, rgb(i)[0]) << path;
      ASSERT_EQ(q.b, rgb(i)[2]) << path;
      ASSERT_EQ(q.a, has_color(i) ? 255 : 0) << path;
    }
  }
}

TEST(CloudWriters, AsciiPcdAndPlyThroughPcl) {
  TempDir dir;
  const cv::Mat3f xyz = RandomCloud(6);
  cv::Mat3b rgb(480, 640);
  cv::randu(rgb, 0, 255);
  cv::Mat1b has_color(480, 640);
  cv::randu(has_color, 0, 2);
  has_color *= 255;
  const CloudStats truth = MeasureCloud(xyz);
  for (CloudFormat format : {CloudFormat::kPcd, CloudFormat::kPly}) {
    for (bool color : {false, true}) {
      const auto path = dir / (std::string(color ? "rgb" : "xyz") + Extension(format));
      const CloudStats st = WriteCloud(path, format, xyz, color ? rgb : cv::Mat3b(),
                                       {false, /*binary=*/false}, color ? has_color : cv::Mat1b());
      EXPECT_EQ(st.valid, truth.valid);
      if (color) {
        ExpectAsciiReadsBack<pcl::PointXYZRGBA>(path, format, xyz, rgb, has_color, truth.valid);
      } else {
        ExpectAsciiReadsBack<pcl::PointXYZ>(path, format, xyz, rgb, has_color, truth.valid);
      }
    }
  }
}

// MeasureCloud's four-at-a-time pass against a plain loop, with infinities,
// NaN x or y beside a finite z, and a tail of fewer than four points.
TEST(CloudWriters, MeasureCloudCountsAndBoundsTheDepth) {
  for (int cols : {640, 7, 1}) {
    cv::Mat3f xyz = RandomCloud(7)(cv::Rect(0, 0, cols, 3)).clone();
    xyz(0, 0)[2] = std::numeric_limits<float>::infinity();
    if (cols > 2) xyz(1, 2)[2] = -std::numeric_limits<float>::infinity();
    if (cols > 3) xyz(2, 3) = cv::Vec3f(NAN, 1.0f, 9.5f);
    int64_t valid = 0;
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (const cv::Vec3f& p : cv::Mat_<cv::Vec3f>(xyz)) {
      if (!std::isfinite(p[2])) continue;
      ++valid;
      lo = std::min(lo, p[2]);
      hi = std::max(hi, p[2]);
    }
    const CloudStats st = MeasureCloud(xyz);
    EXPECT_EQ(st.valid, valid) << cols;
    EXPECT_EQ(st.z_min, lo) << cols;
    EXPECT_EQ(st.z_max, hi) << cols;
  }
  const cv::Mat3f none(2, 5, cv::Vec3f(NAN, NAN, NAN));
  EXPECT_EQ(MeasureCloud(none).valid, 0);
  EXPECT_TRUE(std::isinf(MeasureCloud(none).z_min));
}

TEST(CloudWriters, WriteFailureNamesTheFile) {
  TempDir dir;
  const auto path = dir / "missing-folder" / "c.pcd";
  test::ExpectThrowWith<IoError>(
      [&] {
        WriteCloud(path, CloudFormat::kPcd, RandomCloud(1), cv::Mat3b(), {true, true});
      },
      {path.string(), "cannot open for writing"});
}

TEST(CloudWriters, ExrChannelsReadBack) {
  for (bool zip : {true, false}) {
    TempDir dir;
    const cv::Mat3f xyz = RandomCloud(4);
    CloudWriteOptions o;
    o.exr_zip = zip;
    WriteCloud(dir / "d.exr", CloudFormat::kExr, xyz, cv::Mat3b(), o);
    // Uncompressed: three float channels and the header; compressed: smaller.
    const auto size = std::filesystem::file_size(dir / "d.exr");
    if (zip)
      EXPECT_LT(size, 3u * 4 * 640 * 480);
    else
      EXPECT_GT(size, 3u * 4 * 640 * 480);
    const cv::Mat1f X = ReadExrChannel(dir / "d.exr", "X");
    const cv::Mat1f Y = ReadExrChannel(dir / "d.exr", "Y");
    const cv::Mat1f Z = ReadExrChannel(dir / "d.exr", "Z");
    for (int i = 0; i < xyz.rows * xyz.cols; ++i) {
      const cv::Vec3f p = xyz(i);
      if (std::isnan(p[2])) {
        ASSERT_TRUE(std::isnan(Z(i)));
        continue;
      }
      ASSERT_EQ(X(i), p[0]);
      ASSERT_EQ(Y(i), p[1]);
      ASSERT_EQ(Z(i), p[2]);
    }
    EXPECT_THROW(ReadExrChannel(dir / "d.exr", "R"), DataError);
    EXPECT_THROW(ReadExrChannel(dir / "d.exr", "depth"), DataError);  // Z is the depth
  }
}

TEST(PngDepth, RoundTripAndErrors) {
  TempDir dir;
  cv::Mat1w mm(480, 640);
  cv::randu(mm, 0, 8000);
  std::filesystem::create_directories(dir / "png");
  WriteDepthPng(dir / "png" / "0001.png", mm);
  WriteDepthPng(dir / "png" / "0000.png", mm / 2);
  PngDepthSource src(dir / "png", {});
  ASSERT_EQ(src.FrameCount(), 2);
  const RawFrame f0 = src.Read(0), f1 = src.Read(1);
  EXPECT_EQ(f0.encoding, DepthEncoding::kMetric);
  EXPECT_TRUE(test::SameMat(f0.depth, cv::Mat1w(mm / 2)));
  EXPECT_TRUE(test::SameMat(f1.depth, mm));
  cv::Mat3b colour(480, 640, cv::Vec3b(1, 2, 3));
  std::filesystem::create_directories(dir / "bad");
  cv::imwrite((dir / "bad" / "a.png").string(), colour);
  test::ExpectThrowWith<DataError>([&] { PngDepthSource(dir / "bad", {}).Read(0); },
                                   {"a.png", "frame 0", "16-bit"});
  // The header is checked before any decoder runs: a PNG declaring a huge image
  // (which a decoder would allocate) and another format under a .png name.
  std::filesystem::create_directories(dir / "huge");
  const unsigned char huge[33] = {0x89, 'P',  'N', 'G', '\r', '\n', 0x1a, '\n', 0,    0, 0,
                                  13,   'I',  'H', 'D', 'R',  0,    1,    0x86, 0xa0, 0, 1,
                                  0x86, 0xa0, 16,  0,   0,    0,    0,    0,    0,    0, 0};
  std::ofstream(dir / "huge" / "0.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(huge), sizeof huge);
  test::ExpectThrowWith<DataError>([&] { PngDepthSource(dir / "huge", {}).Read(0); },
                                   {"0.png", "frame 0", "byte 16", "100000x100000", "640x480"});
  std::filesystem::create_directories(dir / "jpeg");
  cv::imwrite((dir / "jpeg" / "x.jpg").string(), colour);
  std::filesystem::rename(dir / "jpeg" / "x.jpg", dir / "jpeg" / "x.png");
  test::ExpectThrowWith<DataError>([&] { PngDepthSource(dir / "jpeg", {}).Read(0); },
                                   {"x.png", "not a PNG file"});
}

}  // namespace
}  // namespace depthgrasp
