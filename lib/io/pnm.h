// PGM (16-bit depth) and PPM (8-bit RGB) files as Kinect tools write them.
// Standard PGM stores 16-bit samples big-endian; libfreenect's fakenect writes
// them in host order (little-endian on every recording we know of). The byte
// order is detected from the data: the right order has every sample <= 2047.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "core/files.h"

namespace depthgrasp {

enum class ByteOrder { kBig, kLittle };
enum class ByteOrderMode { kAuto, kBig, kLittle };

const char* ToString(ByteOrder order);
// "auto", "big", "little"; throws UsageError otherwise.
ByteOrderMode ParseByteOrderMode(const std::string& text);

struct PnmHeader {
  char kind = 0;  // '5' for PGM, '6' for PPM
  int width = 0, height = 0, maxval = 0;
  int64_t data_offset = 0;  // bytes before the first sample
};

// Parses the header of an in-memory file; throws DataError naming `file` and `frame`.
PnmHeader ParsePnmHeader(const std::string& bytes, const std::string& file, int64_t frame);

struct DepthPgm {
  cv::Mat1w depth;
  ByteOrder order = ByteOrder::kBig;
  int maxval = 0;
};

// Reads a 640x480 (or any size when `expect_kinect_size` is false) 16-bit PGM of raw
// 11-bit codes. Throws DataError for a missing or truncated file, a wrong header, a
// maxval that cannot hold 11-bit codes, or samples above 2047 (naming the byte offset).
DepthPgm ReadDepthPgm(const std::filesystem::path& path, ByteOrderMode mode, int64_t frame,
                      bool expect_kinect_size = true);
// Parses an in-memory PGM the same way (used by readers that already hold the bytes).
DepthPgm ParseDepthPgm(const std::string& bytes, const std::string& file, ByteOrderMode mode,
                       int64_t frame, bool expect_kinect_size = true);

// Writes `P5 W H maxval\n` and samples in `order`.
void WriteDepthPgm(const std::filesystem::path& path, const cv::Mat1w& depth, ByteOrder order,
                   int maxval = 65535);

// 8-bit PPM (P6, maxval 255) in RGB byte order.
cv::Mat3b ReadPpm(const std::filesystem::path& path, int64_t frame);
void WritePpm(const std::filesystem::path& path, const cv::Mat3b& rgb);

}  // namespace depthgrasp
