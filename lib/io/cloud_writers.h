// Point cloud and depth map files. Input is an organized 640x480 XYZ image in
// metres (NaN where there is no depth), optionally with RGB colours.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include <opencv2/core.hpp>

namespace depthgrasp {

enum class CloudFormat { kPcd, kPly, kExr };
const char* ToString(CloudFormat format);
const char* Extension(CloudFormat format);              // ".pcd", ".ply", ".exr"
CloudFormat ParseCloudFormat(const std::string& text);  // throws UsageError

struct CloudWriteOptions {
  bool organized = false;  // keep 640x480 with NaN points (PCD/PLY); EXR is always organized
  bool binary = true;      // binary PCD/PLY (ASCII when false)
  bool exr_zip = false;    // EXR with ZIP compression (zlib's fastest level); none when false
};

// An XYZ image's points with depth (z finite) and their depth range.
struct CloudStats {
  int64_t valid = 0;
  float z_min = std::numeric_limits<float>::infinity();   // +inf when none is valid
  float z_max = -std::numeric_limits<float>::infinity();  // -inf when none is valid
};
// One pass over a continuous XYZ image, four points at a time.
CloudStats MeasureCloud(const cv::Mat3f& xyz);

// `rgb` may be empty (XYZ only); otherwise it is the colour of each pixel (RGB order),
// and `has_color` (255 where the point has a colour; empty: every point has) its
// validity, written as the colour's alpha: 255 for a colour, 0 for none (then the
// colour is 0, 0, 0). Binary PCD and PLY are written here byte for byte as PCL
// writes them (PCD: PointXYZRGB, whose packed rgb carries the alpha byte; PLY:
// PointXYZRGBA, red green blue alpha); ASCII goes through PCL, EXR through
// OpenEXR (float channels X, Y, Z; Z is the depth, metres).
// Returns the cloud's MeasureCloud (its valid points are those an unorganized cloud holds).
CloudStats WriteCloud(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                      const cv::Mat3b& rgb, const CloudWriteOptions& options,
                      const cv::Mat1b& has_color = cv::Mat1b());

}  // namespace depthgrasp
