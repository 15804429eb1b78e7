#include "io/png_source.h"

#include <cstring>
#include <fstream>

#include "core/error.h"
#include "core/media.h"
#include "io/pgm_source.h"

namespace fs = std::filesystem;

namespace depthgrasp {

PngDepthSource::PngDepthSource(const fs::path& folder, Options options)
    : root_(folder), options_(options) {
  if (fs::is_directory(folder)) {
    files_ = ListFiles(folder, ".png");
    if (files_.empty()) throw DataError({folder.string()}, "folder holds no .png depth files");
  } else if (fs::is_regular_file(folder)) {
    files_.push_back(folder);
  } else {
    throw DataError({folder.string()}, "no such file or folder");
  }
}

std::string PngDepthSource::Describe() const {
  return "16-bit PNG (mm) " + root_.string() + " (" + std::to_string(files_.size()) + " frames)";
}

nlohmann::json PngDepthSource::Metadata() const {
  return {{"frames", files_.size()},
          {"unit", "mm"},
          {"timestamps", "synthesised at " + std::to_string(options_.fps) + " fps"}};
}

namespace {

// The PNG signature and IHDR, checked before any decoder sees the file: a
// depth frame is a 640x480 16-bit greyscale PNG (and a huge declared size
// would otherwise be allocated by the decoder).
void CheckPngHeader(const fs::path& path, int64_t index) {
  std::ifstream f(path, std::ios::binary);
  unsigned char h[26] = {};
  f.read(reinterpret_cast<char*>(h), sizeof h);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (f.gcount() < static_cast<std::streamsize>(sizeof h) || std::memcmp(h, kSignature, 8) != 0 ||
      std::memcmp(h + 12, "IHDR", 4) != 0)
    throw DataError({path.string(), index, 0}, "not a PNG file (no PNG signature and IHDR)");
  auto be32 = [&](int at) {
    return uint32_t(h[at]) << 24 | uint32_t(h[at + 1]) << 16 | uint32_t(h[at + 2]) << 8 |
           uint32_t(h[at + 3]);
  };
  const uint32_t w = be32(16), hgt = be32(20);
  if (w != kDepthWidth || hgt != kDepthHeight)
    throw DataError({path.string(), index, 16}, "image is " + std::to_string(w) + "x" +
                                                    std::to_string(hgt) + ", expected 640x480");
  if (h[24] != 16 || h[25] != 0)
    throw DataError({path.string(), index, 24},
                    "PNG is not 16-bit single-channel depth in millimetres (bit depth " +
                        std::to_string(h[24]) + ", colour type " + std::to_string(h[25]) + ")");
}

}  // namespace

RawFrame PngDepthSource::ReadChecked(int64_t index) const {
  const fs::path& path = files_[static_cast<size_t>(index)];
  CheckPngHeader(path, index);
  cv::Mat img = media::ReadImage(path, media::ImageMode::kGrayAnyDepth);
  if (img.empty())
    throw DataError({path.string(), index}, "cannot decode PNG (missing, truncated or corrupt)");
  if (img.type() != CV_16UC1)
    throw DataError({path.string(), index},
                    "PNG is not 16-bit single-channel depth in millimetres");
  if (img.cols != kDepthWidth || img.rows != kDepthHeight)
    throw DataError({path.string(), index}, "image is " + std::to_string(img.cols) + "x" +
                                                std::to_string(img.rows) + ", expected 640x480");
  RawFrame f;
  f.index = index;
  f.encoding = DepthEncoding::kMillimetres;
  f.depth = img;
  f.depth_file = path.string();
  SynthesiseTimestamps(index, options_.fps, &f);
  return f;
}

void WriteDepthPngMm(const fs::path& path, const cv::Mat1w& depth_mm) {
  if (!media::WriteImage(path, depth_mm)) throw IoError(path.string() + ": cannot write PNG");
}

}  // namespace depthgrasp
