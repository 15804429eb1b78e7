// Point cloud and depth map files. Input is an organized 640x480 XYZ image in
// metres (NaN where there is no depth), optionally with RGB colours.
#pragma once

#include <filesystem>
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
  bool exr_zip = true;     // EXR with ZIP compression (zlib's fastest level); none when false
};

// `rgb` may be empty (XYZ only); otherwise it is the colour of each pixel (RGB order).
// Binary PCD and PLY are written here byte for byte as PCL writes them; ASCII goes through PCL,
// EXR through OpenEXR (float channels depth, X, Y, Z).
// Returns the number of points written (valid points for unorganized clouds).
int64_t WriteCloud(const std::filesystem::path& path, CloudFormat format, const cv::Mat3f& xyz,
                   const cv::Mat3b& rgb, const CloudWriteOptions& options);

// EXR reader for tests and tools: channels named `name` as a float image.
cv::Mat1f ReadExrChannel(const std::filesystem::path& path, const std::string& name);

}  // namespace depthgrasp
