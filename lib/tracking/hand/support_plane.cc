#include "tracking/hand/support_plane.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include "core/check.h"
#include "core/stats.h"
#include "tracking/background.h"

namespace depthgrasp::hand {

namespace {

// PCL's console silenced while it lives: RANSAC reports each degenerate
// sample it draws (three points on a line) as an error, and draws another.
// Counted, as trackers in several threads may fit planes at once: the first
// silences the console, the last gives it its level back.
class QuietPcl {
 public:
  QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (users_++ == 0) {
      level_ = pcl::console::getVerbosityLevel();
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
  }
  ~QuietPcl() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (--users_ == 0) pcl::console::setVerbosityLevel(level_);
  }
  QuietPcl(const QuietPcl&) = delete;
  QuietPcl& operator=(const QuietPcl&) = delete;

 private:
  static inline std::mutex mutex_;
  static inline int users_ = 0;
  static inline pcl::console::VERBOSITY_LEVEL level_ = pcl::console::L_INFO;
};

}  // namespace

bool SupportPlaneOptions::Check(std::string* error) const {
  return OptionCheck("tracking.support_plane", error)
      .Gt("tol_m", tol_m, 0.0)
      .Gt("fit_tol_m", fit_tol_m, 0.0)
      .Gt("min_area_m2", min_area_m2, 0.0)
      .ok();
}

nlohmann::json SupportPlaneOptions::ToJson() const {
  return {{"model",
           "a blob too wide for a hand, cut by the band or by the image's border (its palm), or a "
           "palm without fingers: the plane holding most of it (RANSAC, inliers within "
           "max(fit_tol_m, 3 noise sigmas)) is set aside with what lies behind it or within tol_m "
           "in front, up to two planes; else the band is doubled once"},
          {"fit_tol_m", fit_tol_m},
          {"tol_m", tol_m},
          {"min_area_m2", min_area_m2}};
}

bool ExcludeSupportPlane(const SupportPlaneOptions& o, const Sensor& s, const NearestBlob& blob,
                         Work& w) {
  // The blob's half-resolution pixels as points, at most about 500 of them:
  // enough for a plane, and RANSAC's cost is linear in them.
  int count = 0;
  for (int v = 0; v < w.labels.rows; ++v) {
    const int* l = w.labels.ptr<int>(v);
    for (int u = 0; u < w.labels.cols; ++u) count += l[u] == blob.label;
  }
  constexpr int kMaxPoints = 500;
  const int step = std::max(1, count / kMaxPoints);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(static_cast<size_t>(count / step + 1));
  const cv::Mat2f& rays = s.rays();
  int seen = 0;
  for (int v = 0; v < w.labels.rows; ++v) {
    const int* l = w.labels.ptr<int>(v);
    const float* h = w.zh.ptr<float>(v);
    const cv::Vec2f* ray = rays.ptr<cv::Vec2f>(2 * v);
    for (int u = 0; u < w.labels.cols; ++u)
      if (l[u] == blob.label && seen++ % step == 0)
        cloud->push_back({ray[2 * u][0] * h[u], ray[2 * u][1] * h[u], h[u]});
  }
  if (cloud->size() < 3) return false;
  // Each point stands for `step` half-resolution pixels of (2 z / f)^2: a blob
  // smaller than a support plane holds none.
  const auto area_of = [&](const auto& points) {
    double sum = 0;
    for (const auto& p : points) sum += static_cast<double>(p.z) * p.z;
    return sum * 4.0 * step / (s.fx() * s.fy());
  };
  if (area_of(*cloud) < o.min_area_m2) return false;
  // Fitted to the sensor's noise (three sigmas at the blob's median depth, at
  // least support_fit_tol_m): a looser fit tilts towards the noisier far part
  // of a surface seen at a grazing angle, and into a hand held over it.
  std::vector<float> zs(cloud->size());
  for (size_t i = 0; i < zs.size(); ++i) zs[i] = (*cloud)[i].z;
  const double fit_tol = std::max(o.fit_tol_m, 3 * KinectDepthSigmaM(OrderStatistic(zs, 0.5)));
  // PCL's fixed seeds and one thread: the same frame gives the same plane.
  pcl::SampleConsensusModelPlane<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, false));
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, fit_tol);
  ransac.setMaxIterations(100);  // a plane holding 40 % of the blob: found with 99.8 % probability
  ransac.setNumberOfThreads(1);
  bool fitted = false;
  {
    const QuietPcl quiet;
    fitted = ransac.computeModel();
  }
  if (!fitted) return false;
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  if (area_of(pcl::PointCloud<pcl::PointXYZ>(*cloud, inliers)) < o.min_area_m2) return false;
  // Refitted to its inliers by least squares, twice: the plane the surface's
  // points agree on, whichever sample RANSAC drew it from.
  Eigen::VectorXf c, refined;
  ransac.getModelCoefficients(c);
  for (int pass = 0; pass < 2; ++pass) {
    model->optimizeModelCoefficients(inliers, c, refined);
    if (refined.size() != 4) break;
    c = refined;
    model->selectWithinDistance(c, fit_tol, inliers);
  }
  // Normal towards the camera: the origin on the positive side.
  const float sign = c[3] >= 0 ? 1.0f : -1.0f;
  w.planes.planes.push_back({sign * c[0], sign * c[1], sign * c[2], sign * c[3]});
  w.planes.tol_m = o.tol_m;
  return true;
}

}  // namespace depthgrasp::hand
