#include "io/png_source.h"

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

RawFrame PngDepthSource::ReadChecked(int64_t index) const {
  const fs::path& path = files_[static_cast<size_t>(index)];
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
