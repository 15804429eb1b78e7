// Folders of 16-bit PNG depth images in millimetres (0 = no depth), in name order.
#pragma once

#include <filesystem>
#include <vector>

#include "io/frame_source.h"

namespace depthgrasp {

class PngDepthSource : public IndexedFrameSource {
 public:
  struct Options {
    double fps = 30.0;  // for synthesised timestamps
  };
  PngDepthSource(const std::filesystem::path& folder, Options options);

  std::string Describe() const override;
  std::string Format() const override { return "png-mm"; }
  nlohmann::json Metadata() const override;

 protected:
  int64_t Count() const override { return static_cast<int64_t>(files_.size()); }
  RawFrame ReadChecked(int64_t index) const override;

 private:
  std::filesystem::path root_;
  Options options_;
  std::vector<std::filesystem::path> files_;
};

// Writes a 16-bit PNG of millimetres.
void WriteDepthPngMm(const std::filesystem::path& path, const cv::Mat1w& depth_mm);

}  // namespace depthgrasp
