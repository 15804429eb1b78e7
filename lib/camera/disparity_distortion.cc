#include "camera/disparity_distortion.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace depthgrasp {

DisparityDistortion DisparityDistortion::Zero(cv::Size image_size, cv::Size grid) {
  DisparityDistortion d;
  d.image_size = image_size;
  d.grid = grid;
  d.nodes = cv::Mat1d(grid.height, grid.width, 0.0);
  return d;
}

DisparityDistortion::Weights DisparityDistortion::WeightsAt(double u, double v) const {
  // Nodes at 0 and the last pixel of each axis, evenly spaced between.
  const double gx = (grid.width - 1) * u / std::max(1, image_size.width - 1);
  const double gy = (grid.height - 1) * v / std::max(1, image_size.height - 1);
  Weights w;
  w.j = std::clamp(static_cast<int>(std::floor(gx)), 0, grid.width - 2);
  w.i = std::clamp(static_cast<int>(std::floor(gy)), 0, grid.height - 2);
  const double fx = std::clamp(gx - w.j, 0.0, 1.0), fy = std::clamp(gy - w.i, 0.0, 1.0);
  w.w00 = (1 - fx) * (1 - fy), w.w01 = fx * (1 - fy), w.w10 = (1 - fx) * fy, w.w11 = fx * fy;
  return w;
}

double DisparityDistortion::At(double u, double v) const {
  const Weights w = WeightsAt(u, v);
  return w.w00 * nodes(w.i, w.j) + w.w01 * nodes(w.i, w.j + 1) + w.w10 * nodes(w.i + 1, w.j) +
         w.w11 * nodes(w.i + 1, w.j + 1);
}

cv::Mat1f DisparityDistortion::Map() const {
  cv::Mat1f m(image_size);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) m(v, u) = static_cast<float>(At(u, v));
  return m;
}

double DisparityDistortion::Decay(double raw) const { return std::exp(alpha0 - alpha1 * raw); }

bool DisparityDistortion::Check(std::string* error) const {
  auto fail = [&](const std::string& field, const std::string& why) {
    if (error) *error = "disparity_distortion." + field + ": " + why;
    return false;
  };
  if (image_size.width < 2 || image_size.height < 2 || image_size.width > 4096 ||
      image_size.height > 4096)
    return fail("image_size", "expected 2 x 2 up to 4096 x 4096 pixels");
  if (grid.width < 2 || grid.height < 2 || grid.width > std::min(image_size.width, 1024) ||
      grid.height > std::min(image_size.height, 1024))
    return fail("grid", "expected 2 x 2 up to one node per pixel (at most 1024 x 1024)");
  if (nodes.rows != grid.height || nodes.cols != grid.width)
    return fail("nodes", "expected a " + std::to_string(grid.height) + " x " +
                             std::to_string(grid.width) + " matrix (grid rows x columns)");
  for (double x : nodes)
    if (!std::isfinite(x) || std::abs(x) > 2047) return fail("nodes", "not finite raw codes");
  if (!std::isfinite(alpha0) || std::abs(alpha0) > 50) return fail("alpha0", "not finite");
  if (!std::isfinite(alpha1) || std::abs(alpha1) > 1) return fail("alpha1", "not finite");
  return true;
}

void WriteDisparityDistortion(cv::FileStorage& fs, const DisparityDistortion& d) {
  fs << "{";
  fs << "image_size" << std::vector<int>{d.image_size.width, d.image_size.height};
  fs << "grid" << std::vector<int>{d.grid.width, d.grid.height};
  fs << "alpha0" << d.alpha0 << "alpha1" << d.alpha1;
  fs << "nodes" << cv::Mat(d.nodes);
  fs << "}";
}

DisparityDistortion ReadDisparityDistortion(const cv::FileNode& node, const std::string& file) {
  const std::string p = "disparity_distortion.";
  if (!node.isMap()) throw DataError({file}, "disparity_distortion: expected a map");
  auto pair = [&](const char* name) {
    const cv::FileNode n = node[name];
    if (!n.isSeq() || n.size() != 2 || !n[0].isInt() || !n[1].isInt())
      throw DataError({file}, p + name + ": expected [width, height]");
    return cv::Size(static_cast<int>(n[0]), static_cast<int>(n[1]));
  };
  auto real = [&](const char* name) {
    const cv::FileNode n = node[name];
    if (!n.isReal() && !n.isInt()) throw DataError({file}, p + name + ": missing or not a number");
    return static_cast<double>(n);
  };
  DisparityDistortion d;
  d.image_size = pair("image_size");
  d.grid = pair("grid");
  d.alpha0 = real("alpha0");
  d.alpha1 = real("alpha1");
  std::string why;
  if (d.grid.width < 2 || d.grid.height < 2 || d.grid.width > 1024 || d.grid.height > 1024)
    throw DataError({file}, p + "grid: expected 2 x 2 up to 1024 x 1024 nodes");
  // The declared shape first: OpenCV would allocate whatever rows x cols says.
  const cv::FileNode n = node["nodes"];
  if (!n.isMap() || !n["rows"].isInt() || !n["cols"].isInt() ||
      static_cast<int>(n["rows"]) != d.grid.height || static_cast<int>(n["cols"]) != d.grid.width)
    throw DataError({file}, p + "nodes: expected a " + std::to_string(d.grid.height) + " x " +
                                std::to_string(d.grid.width) +
                                " !!opencv-matrix (grid rows x columns)");
  cv::Mat m;
  try {
    n >> m;
  } catch (const cv::Exception&) {
    throw DataError({file}, p + "nodes: not a matrix");
  }
  if (m.empty() || m.channels() != 1) throw DataError({file}, p + "nodes: missing or not a matrix");
  m.convertTo(d.nodes, CV_64F);
  if (!d.Check(&why)) throw DataError({file}, why);
  return d;
}

DisparityDistortion HerreraLikeDistortion(cv::Size image_size, double corner_codes,
                                          double reference_code, double half_codes) {
  DisparityDistortion d = DisparityDistortion::Zero(image_size, {17, 13});
  const double cx = 0.5 * (image_size.width - 1), cy = 0.5 * (image_size.height - 1);
  const double r2c = cx * cx + cy * cy;
  // A radial bowl, zero on average over the image: (r^2 - mean r^2) scaled so
  // that the corners read corner_codes.
  const double mean_r2 = (cx * cx + cy * cy) / 3.0;  // mean of x^2 + y^2 over the rectangle
  for (int i = 0; i < d.grid.height; ++i)
    for (int j = 0; j < d.grid.width; ++j) {
      const double u = j * (image_size.width - 1.0) / (d.grid.width - 1);
      const double v = i * (image_size.height - 1.0) / (d.grid.height - 1);
      const double r2 = (u - cx) * (u - cx) + (v - cy) * (v - cy);
      d.nodes(i, j) = corner_codes * (r2 - mean_r2) / (r2c - mean_r2);
    }
  d.alpha1 = std::log(2.0) / half_codes;
  d.alpha0 = d.alpha1 * reference_code;
  return d;
}

}  // namespace depthgrasp
