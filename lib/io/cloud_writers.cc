#include "io/cloud_writers.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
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

namespace {
#if defined(__SSE2__)
// The z of four XYZ points, from their three vectors [x0 y0 z0 x1]
// [y1 z1 x2 y2] [z2 x3 y3 z3].
inline __m128 Z4(const float* p) {
  const __m128 v0 = _mm_loadu_ps(p), v1 = _mm_loadu_ps(p + 4), v2 = _mm_loadu_ps(p + 8);
  const __m128 z01 = _mm_shuffle_ps(v0, v1, _MM_SHUFFLE(1, 1, 2, 2));  // z0 z0 z1 z1
  const __m128 z23 = _mm_shuffle_ps(v2, v2, _MM_SHUFFLE(3, 3, 0, 0));  // z2 z2 z3 z3
  return _mm_shuffle_ps(z01, z23, _MM_SHUFFLE(2, 0, 2, 0));            // z0 z1 z2 z3
}
// All ones where z is finite: z - z == 0 (NaN and infinities give NaN).
inline __m128 Finite(__m128 z) { return _mm_cmpeq_ps(_mm_sub_ps(z, z), _mm_setzero_ps()); }
#endif
// Bit k set where point k of the four at `p` has a finite z.
inline int FiniteMask4(const float* p) {
#if defined(__SSE2__)
  return _mm_movemask_ps(Finite(Z4(p)));
#else
  int m = 0;
  for (int k = 0; k < 4; ++k) m |= std::isfinite(p[3 * k + 2]) ? 1 << k : 0;
  return m;
#endif
}
}  // namespace

CloudStats MeasureCloud(const cv::Mat3f& xyz) {
  DG_CHECK(xyz.isContinuous());
  const float* p = xyz.ptr<float>(0);
  const size_t n = xyz.total();  // out of line in OpenCV: not once per pixel
  CloudStats st;
  size_t i = 0;
#if defined(__SSE2__)
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 ninf = _mm_set1_ps(-std::numeric_limits<float>::infinity());
  __m128 lo = inf, hi = ninf;
  __m128i count = _mm_setzero_si128();
  for (; i + 4 <= n; i += 4, p += 12) {
    const __m128 z = Z4(p);
    const __m128 ok = Finite(z);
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

// A file written with pwrite() from a block buffer (no mmap, so no page
// faults on the output: PCL's writer maps the file and faults on every page).
// Bytes packed point by point go through the block; a large contiguous run
// goes to the file as it is. A cloud's file costs a block of memory, not a
// frame-sized copy. A second BlockFile on the same file writes from its own
// offset on, so two parts of a file can be filled in one pass.
class BlockFile {
 public:
  static constexpr size_t kBlock = 256 * 1024;

  explicit BlockFile(const std::filesystem::path& path) : path_(path), owner_(true) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw IoError(path.string() + ": cannot open for writing: " + std::strerror(errno));
    block_ = Block(0);
  }
  // The same file from `at` bytes in, with a block of its own.
  BlockFile(const BlockFile& file, uint64_t at)
      : path_(file.path_), fd_(file.fd_), owner_(false), block_(Block(1)), offset_(at) {}
  ~BlockFile() {
    if (owner_ && fd_ >= 0) ::close(fd_);
  }
  BlockFile(const BlockFile&) = delete;
  BlockFile& operator=(const BlockFile&) = delete;

  // Room for n <= kBlock bytes at the returned pointer; Advance(n) keeps them.
  char* Room(size_t n) {
    if (used_ + n > kBlock) Flush();
    return block_ + used_;
  }
  void Advance(size_t n) { used_ += n; }
  void Append(const void* data, size_t n) {
    if (n <= kBlock - used_) {
      std::memcpy(block_ + used_, data, n);
      used_ += n;
      return;
    }
    Flush();
    Write(static_cast<const char*>(data), n);
  }
  // The write position, and a move of it (OpenEXR writes its line offsets
  // last, at the front).
  uint64_t Tell() const { return offset_ + used_; }
  void Seek(uint64_t position) {
    Flush();
    offset_ = position;
  }
  // Writes what is left; the file's owner closes it.
  void Close() {
    Flush();
    if (!owner_) return;
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
  }

 private:
  // Two blocks per thread, a file's and a second position's in it, each
  // allocated on first use and left uninitialised (pages never written are
  // never resident).
  static char* Block(int slot) {
    thread_local std::unique_ptr<char[]> blocks[2];
    if (!blocks[slot]) blocks[slot].reset(new char[kBlock]);
    return blocks[slot].get();
  }
  void Flush() {
    Write(block_, used_);
    used_ = 0;
  }
  void Write(const char* p, size_t n) {
    while (n > 0) {
      const ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(offset_));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw IoError(path_.string() + ": write failed: " + std::strerror(errno));
      p += w, n -= static_cast<size_t>(w), offset_ += static_cast<uint64_t>(w);
    }
  }

  std::filesystem::path path_;
  int fd_ = -1;
  bool owner_;
  char* block_ = nullptr;
  size_t used_ = 0;
  uint64_t offset_ = 0;  // where the block's first byte goes
};

// OpenEXR's output through a BlockFile: its ~500 writes of a scanline or a
// line block per frame become a few block-sized write()s.
class ExrBlockStream : public Imf::OStream {
 public:
  explicit ExrBlockStream(const std::filesystem::path& path)
      : Imf::OStream(path.c_str()), file_(path) {}
  void write(const char c[], int n) override { file_.Append(c, static_cast<size_t>(n)); }
  uint64_t tellp() override { return file_.Tell(); }
  void seekp(uint64_t position) override { file_.Seek(position); }
  void Close() { file_.Close(); }

 private:
  BlockFile file_;
};

// Binary PCD v0.7 byte for byte as PCL's PCDWriter::writeBinary writes a
// pcl::PointCloud<PointXYZ> or <PointXYZRGB> (header, then the fields packed:
// x y z floats and for colour the packed rgb, its alpha 255 or, without a
// colour, 0). An organised cloud without colour is the depth frame's own XYZ
// image, written without a copy.
void WritePcdBinary(const std::filesystem::path& path, const cv::Mat3f& xyz, const cv::Mat3b& rgb,
                    const cv::Mat1b& has_color, bool organized, int64_t valid) {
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
  BlockFile file(path);
  file.Append(header.data(), header.size());
  if (organized && !color) {
    file.Append(pts, n * sizeof(cv::Vec3f));
    file.Close();
    return;
  }
  const cv::Vec3b* colors = color ? rgb.ptr<cv::Vec3b>(0) : nullptr;
  const uint8_t* valid_color = has_color.empty() ? nullptr : has_color.ptr<uint8_t>(0);
  for (size_t i = 0; i < n; ++i) {
    if (!organized && !std::isfinite(pts[i][2])) continue;
    char* out = file.Room(stride);
    std::memcpy(out, &pts[i], 12);
    if (color) {
      const uint32_t alpha = !valid_color || valid_color[i] ? 0xff000000u : 0u;
      const uint32_t packed = alpha | (uint32_t(colors[i][0]) << 16) |
                              (uint32_t(colors[i][1]) << 8) | uint32_t(colors[i][2]);
      std::memcpy(out + 12, &packed, 4);
    }
    file.Advance(stride);
  }
  file.Close();
}

// Binary little-endian PLY byte for byte as PCL's PLYWriter writes it (without
// camera): its obj_info header, the valid points (x y z floats, then for
// colour red green blue alpha bytes, as for pcl::PointXYZRGBA), and for an
// organised cloud the range grid (per pixel a count 0 or 1 and the point's index).
void WritePlyBinary(const std::filesystem::path& path, const cv::Mat3f& xyz, const cv::Mat3b& rgb,
                    const cv::Mat1b& has_color, bool organized, int64_t valid) {
  const size_t n = xyz.total();
  const cv::Vec3f* pts = xyz.ptr<cv::Vec3f>(0);
  const bool color = !rgb.empty();
  const size_t stride = color ? 16 : 12;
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
  if (color)
    header +=
        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  header += "element face 0\n";
  if (organized)
    header +=
        "element range_grid " + std::to_string(n) + "\nproperty list uchar int vertex_indices\n";
  header += "end_header\n";
  // One pass: the vertices from the header on, the range grid (organised)
  // from behind the last vertex on, each through its own block.
  BlockFile file(path);
  file.Append(header.data(), header.size());
  std::optional<BlockFile> grid;
  if (organized) grid.emplace(file, header.size() + static_cast<uint64_t>(valid) * stride);
  const cv::Vec3b* colors = color ? rgb.ptr<cv::Vec3b>(0) : nullptr;
  const uint8_t* valid_color = has_color.empty() ? nullptr : has_color.ptr<uint8_t>(0);
  int32_t index = 0;
  auto one = [&](size_t i) {
    const bool ok = std::isfinite(pts[i][2]);
    if (ok) {
      char* out = file.Room(stride);
      std::memcpy(out, &pts[i], 12);
      if (color) {
        std::memcpy(out + 12, &colors[i], 3);
        out[15] = static_cast<char>(!valid_color || valid_color[i] ? 0xff : 0);
      }
      file.Advance(stride);
    }
    if (grid) {
      char* out = grid->Room(5);
      out[0] = ok ? 1 : 0;
      std::memcpy(out + 1, &index, 4);  // kept only where ok
      grid->Advance(ok ? 5 : 1);
    }
    index += ok ? 1 : 0;
  };
  // Four points at a time where all four have depth (most of a frame).
  const float* xyz_floats = reinterpret_cast<const float*>(pts);
  size_t i = 0;
  if (!color) {
    for (; i + 4 <= n; i += 4) {
      if (FiniteMask4(xyz_floats + 3 * i) != 15) {
        for (size_t k = i; k < i + 4; ++k) one(k);
        continue;
      }
      file.Append(&pts[i], 48);
      if (grid) {
        char* out = grid->Room(20);
        for (int k = 0; k < 4; ++k, ++index) {
          out[5 * k] = 1;
          std::memcpy(out + 5 * k + 1, &index, 4);
        }
        grid->Advance(20);
      }
    }
  }
  for (; i < n; ++i) one(i);
  if (grid) grid->Close();
  file.Close();
}

void WriteExr(const std::filesystem::path& path, const cv::Mat3f& xyz, bool zip) {
  DG_CHECK(xyz.isContinuous());
  const int w = xyz.cols, h = xyz.rows;
  Imf::Header header(w, h);
  // X, Y, Z: Z is the depth along the optical axis, OpenEXR's name for a
  // depth channel.
  for (const char* name : {"X", "Y", "Z"}) header.channels().insert(name, Imf::Channel(Imf::FLOAT));
  header.compression() = zip ? Imf::ZIP_COMPRESSION : Imf::NO_COMPRESSION;
  // zlib's fastest level: still ZIP for every reader, a fifth less time than
  // its default level (benchmarks/README.md).
  header.zipCompressionLevel() = 1;
  const char* base = reinterpret_cast<const char*>(xyz.ptr<cv::Vec3f>(0));
  const size_t xs = sizeof(cv::Vec3f), ys = xs * static_cast<size_t>(w);
  Imf::FrameBuffer fb;
  fb.insert("X", Imf::Slice(Imf::FLOAT, const_cast<char*>(base), xs, ys));
  fb.insert("Y", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + sizeof(float)), xs, ys));
  fb.insert("Z", Imf::Slice(Imf::FLOAT, const_cast<char*>(base + 2 * sizeof(float)), xs, ys));
  ExrBlockStream stream(path);  // throws IoError naming the file
  try {
    {
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(fb);
      file.writePixels(h);
    }  // the line offsets are written when the file is destroyed
    stream.Close();
  } catch (const IoError&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError(path.string() + ": OpenEXR could not write: " + e.what());
  }
}

}  // namespace

CloudStats WriteCloud(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                      const cv::Mat3b& rgb, const CloudWriteOptions& options,
                      const cv::Mat1b& has_color) {
  DG_CHECK(has_color.empty() || (!rgb.empty() && has_color.size() == rgb.size()));
  const CloudStats stats = MeasureCloud(xyz);
  if (format == CloudFormat::kExr) {
    WriteExr(path, xyz, options.exr_zip);
  } else if (format == CloudFormat::kPcd && options.binary) {
    WritePcdBinary(path, xyz, rgb, has_color, options.organized, stats.valid);
  } else if (format == CloudFormat::kPly && options.binary) {
    WritePlyBinary(path, xyz, rgb, has_color, options.organized, stats.valid);
  } else {
    const int64_t valid = pcl_clouds::WriteAscii(path, format == CloudFormat::kPly, xyz, rgb,
                                                 has_color, options.organized);
    DG_CHECK(valid == stats.valid);
  }
  return stats;
}

}  // namespace depthgrasp
