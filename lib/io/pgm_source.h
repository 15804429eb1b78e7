// Single 16-bit PGM depth files, or folders of them in name order (as in the
// Herrera calibration captures). PGMs carry no timestamps: frames are given
// host times index / fps and device times at the Kinect's ~60 MHz clock.
#pragma once

#include <filesystem>
#include <vector>

#include "io/frame_source.h"
#include "io/pnm.h"

namespace depthgrasp {

// Timestamps for sources that have none: frame i at i / fps seconds.
void SynthesiseTimestamps(int64_t index, double fps, RawFrame* frame);

class PgmSource : public IndexedFrameSource {
 public:
  struct Options {
    ByteOrderMode byte_order = ByteOrderMode::kAuto;
    double fps = 30.0;  // for synthesised timestamps
  };
  // `path` is one .pgm file or a folder; throws DataError for an empty folder.
  PgmSource(const std::filesystem::path& path, Options options);

  std::string Describe() const override;
  std::string Format() const override { return "pgm"; }
  nlohmann::json Metadata() const override;
  const std::vector<std::filesystem::path>& files() const { return files_; }

 protected:
  int64_t Count() const override { return static_cast<int64_t>(files_.size()); }
  RawFrame ReadChecked(int64_t index) const override;

 private:
  std::filesystem::path root_;
  Options options_;
  std::vector<std::filesystem::path> files_;
};

// Files in `folder` whose extension is `ext` (with dot, case-insensitive), sorted by name.
std::vector<std::filesystem::path> ListFiles(const std::filesystem::path& folder,
                                             const std::string& ext);

}  // namespace depthgrasp
