#include "io/cloud_writers.h"

#include <cmath>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"

namespace depthgrasp {

const char* ToString(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPcd:
      return "pcd";
    case CloudFormat::kPly:
      return "ply";
    case CloudFormat::kExr:
      return "exr";
  }
  return "?";
}

const char* Extension(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPcd:
      return ".pcd";
    case CloudFormat::kPly:
      return ".ply";
    case CloudFormat::kExr:
      return ".exr";
  }
  return "";
}

CloudFormat ParseCloudFormat(const std::string& text) {
  if (text == "pcd") return CloudFormat::kPcd;
  if (text == "ply") return CloudFormat::kPly;
  if (text == "exr") return CloudFormat::kExr;
  throw UsageError("format '" + text + "': expected pcd, ply or exr");
}

namespace {

template <typename PointT>
void FillPoint(PointT* p, const cv::Vec3f& v) {
  p->x = v[0];
  p->y = v[1];
  p->z = v[2];
}

template <typename PointT>
pcl::PointCloud<PointT> MakeCloud(const cv::Mat3f& xyz, const cv::Mat3b& rgb, bool organized) {
  pcl::PointCloud<PointT> cloud;
  if (organized) {
    cloud.width = static_cast<uint32_t>(xyz.cols);
    cloud.height = static_cast<uint32_t>(xyz.rows);
    cloud.is_dense = false;
    cloud.points.resize(xyz.total());
  } else {
    cloud.points.reserve(xyz.total());
  }
  size_t k = 0;
  for (int v = 0; v < xyz.rows; ++v) {
    const cv::Vec3f* row = xyz.ptr<cv::Vec3f>(v);
    const cv::Vec3b* crow = rgb.empty() ? nullptr : rgb.ptr<cv::Vec3b>(v);
    for (int u = 0; u < xyz.cols; ++u) {
      const bool valid = std::isfinite(row[u][2]);
      if (!organized && !valid) continue;
      PointT p;
      FillPoint(&p, row[u]);
      if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) {
        p.r = crow[u][0];
        p.g = crow[u][1];
        p.b = crow[u][2];
      }
      if (organized) {
        cloud.points[k++] = p;
      } else {
        cloud.points.push_back(p);
      }
    }
  }
  if (!organized) {
    cloud.width = static_cast<uint32_t>(cloud.points.size());
    cloud.height = 1;
    cloud.is_dense = true;
  }
  return cloud;
}

template <typename PointT>
int64_t WritePcl(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                 const cv::Mat3b& rgb, const CloudWriteOptions& options) {
  const pcl::PointCloud<PointT> cloud = MakeCloud<PointT>(xyz, rgb, options.organized);
  int rc = 0;
  if (format == CloudFormat::kPcd) {
    pcl::PCDWriter writer;
    rc = writer.write(path.string(), cloud, options.binary);
  } else {
    pcl::PLYWriter writer;
    rc = writer.write(path.string(), cloud, options.binary, /*use_camera=*/false);
  }
  if (rc != 0) throw IoError(path.string() + ": PCL could not write the cloud");
  int64_t valid = 0;
  for (const auto& p : cloud.points) valid += std::isfinite(p.z) ? 1 : 0;
  return valid;
}

int64_t WriteExr(const std::filesystem::path& path, const cv::Mat3f& xyz) {
  DG_CHECK(xyz.isContinuous());
  const int w = xyz.cols, h = xyz.rows;
  Imf::Header header(w, h);
  for (const char* name : {"depth", "X", "Y", "Z"})
    header.channels().insert(name, Imf::Channel(Imf::FLOAT));
  header.compression() = Imf::ZIP_COMPRESSION;
  const char* base = reinterpret_cast<const char*>(xyz.ptr<cv::Vec3f>(0));
  const size_t xs = sizeof(cv::Vec3f), ys = xs * static_cast<size_t>(w);
  Imf::FrameBuffer fb;
  fb.insert("depth", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + 2 * sizeof(float)), xs, ys));
  fb.insert("X", Imf::Slice(Imf::FLOAT, const_cast<char*>(base), xs, ys));
  fb.insert("Y", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + sizeof(float)), xs, ys));
  fb.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + 2 * sizeof(float)), xs, ys));
  try {
    Imf::OutputFile file(path.string().c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(h);
  } catch (const std::exception& e) {
    throw IoError(path.string() + ": OpenEXR could not write: " + e.what());
  }
  int64_t valid = 0;
  for (int i = 0; i < w * h; ++i) valid += std::isfinite(xyz(i)[2]) ? 1 : 0;
  return valid;
}

}  // namespace

int64_t WriteCloud(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                   const cv::Mat3b& rgb, const CloudWriteOptions& options) {
  if (format == CloudFormat::kExr) return WriteExr(path, xyz);
  if (!rgb.empty()) return WritePcl<pcl::PointXYZRGB>(path, format, xyz, rgb, options);
  return WritePcl<pcl::PointXYZ>(path, format, xyz, rgb, options);
}

cv::Mat1f ReadExrChannel(const std::filesystem::path& path, const std::string& name) {
  try {
    Imf::InputFile file(path.string().c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    if (file.header().channels().findChannel(name) == nullptr)
      throw DataError({path.string()}, "no channel '" + name + "'");
    cv::Mat1f out(h, w);
    Imf::FrameBuffer fb;
    char* base =
        reinterpret_cast<char*>(out.ptr<float>(0)) -
        (static_cast<ptrdiff_t>(dw.min.x) + static_cast<ptrdiff_t>(dw.min.y) * w) * sizeof(float);
    fb.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return out;
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {
    throw DataError({path.string()}, std::string("OpenEXR could not read: ") + e.what());
  }
}

}  // namespace depthgrasp
