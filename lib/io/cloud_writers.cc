#include "io/cloud_writers.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include "core/error.h"
#include "io/pcl_clouds.h"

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

CloudStats MeasureCloud(const cv::Mat3f& xyz) {
  DG_CHECK(xyz.isContinuous());
  const float* p = xyz.ptr<float>(0);
  const size_t n = xyz.total();  // out of line in OpenCV: not once per pixel
  CloudStats st;
  size_t i = 0;
#if defined(__SSE2__)
  // Four points are three vectors [x0 y0 z0 x1] [y1 z1 x2 y2] [z2 x3 y3 z3];
  // z is finite where z - z == 0 (NaN and infinities give NaN).
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 ninf = _mm_set1_ps(-std::numeric_limits<float>::infinity());
  __m128 lo = inf, hi = ninf;
  __m128i count = _mm_setzero_si128();
  for (; i + 4 <= n; i += 4, p += 12) {
    const __m128 v0 = _mm_loadu_ps(p), v1 = _mm_loadu_ps(p + 4), v2 = _mm_loadu_ps(p + 8);
    const __m128 z01 = _mm_shuffle_ps(v0, v1, _MM_SHUFFLE(1, 1, 2, 2));  // z0 z0 z1 z1
    const __m128 z23 = _mm_shuffle_ps(v2, v2, _MM_SHUFFLE(3, 3, 0, 0));  // z2 z2 z3 z3
    const __m128 z = _mm_shuffle_ps(z01, z23, _MM_SHUFFLE(2, 0, 2, 0));  // z0 z1 z2 z3
    const __m128 ok = _mm_cmpeq_ps(_mm_sub_ps(z, z), _mm_setzero_ps());
    count = _mm_sub_epi32(count, _mm_castps_si128(ok));
    lo = _mm_min_ps(lo, _mm_or_ps(_mm_and_ps(ok, z), _mm_andnot_ps(ok, inf)));
    hi = _mm_max_ps(hi, _mm_or_ps(_mm_and_ps(ok, z), _mm_andnot_ps(ok, ninf)));
  }
  alignas(16) float l[4], h[4];
  alignas(16) int32_t c[4];
  _mm_store_ps(l, lo);
  _mm_store_ps(h, hi);
  _mm_store_si128(reinterpret_cast<__m128i*>(c), count);
  for (int k = 0; k < 4; ++k) {
    st.valid += c[k];
    st.z_min = std::min(st.z_min, l[k]);
    st.z_max = std::max(st.z_max, h[k]);
  }
#endif
  for (; i < n; ++i, p += 3) {
    const float z = p[2];
    if (!std::isfinite(z)) continue;
    ++st.valid;
    st.z_min = std::min(st.z_min, z);
    st.z_max = std::max(st.z_max, z);
  }
  return st;
}

namespace {

// Writes `bytes` to `path` with one write() per block: no mmap, so no page
// faults on the output (PCL's writer maps the file and faults on every page).
void WriteBytes(const std::filesystem::path& path, const std::string& header, const char* data,
                size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path.string() + ": cannot open for writing: " + std::strerror(errno));
  auto put = [&](const char* p, size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        const std::string why = std::strerror(errno);
        ::close(fd);
        throw IoError(path.string() + ": write failed: " + why);
      }
      p += w, n -= static_cast<size_t>(w);
    }
  };
  put(header.data(), header.size());
  put(data, size);
  if (::close(fd) != 0) throw IoError(path.string() + ": write failed: " + std::strerror(errno));
}

// Binary PCD v0.7 byte for byte as PCL's PCDWriter::writeBinary writes a
// pcl::PointCloud<PointXYZ> or <PointXYZRGB> (header, then the fields packed:
// x y z floats and for colour the packed rgb, alpha 255). An organised cloud
// without colour is the depth frame's own XYZ image, written without a copy.
void WritePcdBinary(const std::filesystem::path& path, const cv::Mat3f& xyz, const cv::Mat3b& rgb,
                    bool organized, int64_t valid) {
  const size_t n = xyz.total();
  const cv::Vec3f* pts = xyz.ptr<cv::Vec3f>(0);
  const bool color = !rgb.empty();
  const size_t stride = color ? 16 : 12;
  const size_t points = organized ? n : static_cast<size_t>(valid);
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n";
  header += color ? "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                  : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  header += "WIDTH " + std::to_string(organized ? xyz.cols : points) + "\nHEIGHT " +
            std::to_string(organized ? xyz.rows : 1) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
            std::to_string(points) + "\nDATA binary\n";
  if (organized && !color) {
    WriteBytes(path, header, reinterpret_cast<const char*>(pts), n * sizeof(cv::Vec3f));
    return;
  }
  thread_local std::vector<char> buffer;
  buffer.resize(points * stride);
  char* out = buffer.data();
  const cv::Vec3b* colors = color ? rgb.ptr<cv::Vec3b>(0) : nullptr;
  for (size_t i = 0; i < n; ++i) {
    if (!organized && !std::isfinite(pts[i][2])) continue;
    std::memcpy(out, &pts[i], 12);
    if (color) {
      const uint32_t packed = 0xff000000u | (uint32_t(colors[i][0]) << 16) |
                              (uint32_t(colors[i][1]) << 8) | uint32_t(colors[i][2]);
      std::memcpy(out + 12, &packed, 4);
    }
    out += stride;
  }
  WriteBytes(path, header, buffer.data(), buffer.size());
}

// Binary little-endian PLY byte for byte as PCL's PLYWriter writes it (without
// camera): its obj_info header, the valid points (x y z floats, then red green
// blue bytes), and for an organised cloud the range grid (per pixel a count 0
// or 1 and the point's index).
void WritePlyBinary(const std::filesystem::path& path, const cv::Mat3f& xyz, const cv::Mat3b& rgb,
                    bool organized, int64_t valid) {
  const size_t n = xyz.total();
  const cv::Vec3f* pts = xyz.ptr<cv::Vec3f>(0);
  const bool color = !rgb.empty();
  const size_t stride = color ? 15 : 12;
  const int64_t cols = organized ? xyz.cols : valid, rows = organized ? xyz.rows : 1;
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment PCL generated\n";
  header += "obj_info is_cyberware_data 0\nobj_info is_mesh 0\nobj_info is_warped 0\n";
  header += "obj_info is_interlaced 0\nobj_info num_cols " + std::to_string(cols) +
            "\nobj_info num_rows " + std::to_string(rows) + "\n";
  header +=
      "obj_info echo_rgb_offset_x 0\nobj_info echo_rgb_offset_y 0\nobj_info echo_rgb_offset_z 0\n";
  header += "obj_info echo_rgb_frontfocus 0.0\nobj_info echo_rgb_backfocus 0.0\n";
  header += "obj_info echo_rgb_pixelsize 0.0\nobj_info echo_rgb_centerpixel 0\n";
  header += "obj_info echo_frames 1\nobj_info echo_lgincr 0.0\n";
  header += "element vertex " + std::to_string(valid) +
            "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "element face 0\n";
  if (organized)
    header +=
        "element range_grid " + std::to_string(n) + "\nproperty list uchar int vertex_indices\n";
  header += "end_header\n";
  // One pass fills both blocks: the vertices, then (organised) the range grid.
  thread_local std::vector<char> buffer;
  const size_t vertex_bytes = static_cast<size_t>(valid) * stride;
  buffer.resize(vertex_bytes + (organized ? n + 4 * static_cast<size_t>(valid) : 0));
  char* vertex = buffer.data();
  char* grid = buffer.data() + vertex_bytes;
  const cv::Vec3b* colors = color ? rgb.ptr<cv::Vec3b>(0) : nullptr;
  int32_t index = 0;
  for (size_t i = 0; i < n; ++i) {
    const bool ok = std::isfinite(pts[i][2]);
    if (organized) {
      *grid++ = ok ? 1 : 0;
      if (ok) std::memcpy(grid, &index, 4), grid += 4;
    }
    if (!ok) continue;
    std::memcpy(vertex, &pts[i], 12);
    if (color) std::memcpy(vertex + 12, &colors[i], 3);
    vertex += stride, ++index;
  }
  WriteBytes(path, header, buffer.data(), buffer.size());
}

void WriteExr(const std::filesystem::path& path, const cv::Mat3f& xyz, bool zip) {
  DG_CHECK(xyz.isContinuous());
  const int w = xyz.cols, h = xyz.rows;
  Imf::Header header(w, h);
  for (const char* name : {"depth", "X", "Y", "Z"})
    header.channels().insert(name, Imf::Channel(Imf::FLOAT));
  header.compression() = zip ? Imf::ZIP_COMPRESSION : Imf::NO_COMPRESSION;
  // zlib's fastest level: still ZIP for every reader, a fifth less time than
  // its default level (benchmarks/README.md).
  header.zipCompressionLevel() = 1;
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
}

}  // namespace

CloudStats WriteCloud(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                      const cv::Mat3b& rgb, const CloudWriteOptions& options) {
  const CloudStats stats = MeasureCloud(xyz);
  if (format == CloudFormat::kExr) {
    WriteExr(path, xyz, options.exr_zip);
  } else if (format == CloudFormat::kPcd && options.binary) {
    WritePcdBinary(path, xyz, rgb, options.organized, stats.valid);
  } else if (format == CloudFormat::kPly && options.binary) {
    WritePlyBinary(path, xyz, rgb, options.organized, stats.valid);
  } else {
    const int64_t valid =
        pcl_clouds::WriteAscii(path, format == CloudFormat::kPly, xyz, rgb, options.organized);
    DG_CHECK(valid == stats.valid);
  }
  return stats;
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
