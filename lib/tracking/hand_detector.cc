#include "tracking/hand_detector.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "tracking/background.h"
#include "tracking/circle_fit.h"

namespace depthgrasp {

const char* ToString(TrackStatus s) {
  switch (s) {
    case TrackStatus::kTracked:
      return "tracked";
    case TrackStatus::kCoasting:
      return "coasting";
    case TrackStatus::kLost:
      return "lost";
    case TrackStatus::kNoHand:
      return "no_hand";
  }
  return "?";
}

bool HandDetectorOptions::Check(std::string* error) const {
  return OptionCheck("tracking", error)
      .Gt("near_m", near_m, 0.0)
      .That(far_m > near_m, "far_m", far_m, "must be > near_m")
      .Gt("band_m", band_m, 0.0)
      .Ge("min_blob_px", min_blob_px, 1)
      .Ge("morphology_px", morphology_px, 0)
      .Gt("min_defect_depth_m", min_defect_depth_m, 0.0)
      .That(min_notch_depth_m > 0 && min_notch_depth_m <= min_defect_depth_m, "min_notch_depth_m",
            min_notch_depth_m, "must be > 0 and <= min_defect_depth_m")
      .Ge("identity_margin_m", identity_margin_m, 0.0)
      .Ge("finger_radius_m", finger_radius_m, 0.0)
      .Ge("thumb_radius_m", thumb_radius_m, 0.0)
      .Gt("depth_window_m", depth_window_m, 0.0)
      .Gt("min_hand_area_m2", min_hand_area_m2, 0.0)
      .That(max_hand_area_m2 > min_hand_area_m2, "max_hand_area_m2", max_hand_area_m2,
            "must be > min_hand_area_m2")
      .That(max_end_on_area_m2 > min_hand_area_m2, "max_end_on_area_m2", max_end_on_area_m2,
            "must be > min_hand_area_m2")
      .Gt("min_finger_width_m", min_finger_width_m, 0.0)
      .That(max_tip_width_m > min_finger_width_m, "max_tip_width_m", max_tip_width_m,
            "must be > min_finger_width_m")
      .Ge("min_tip_reach_m", min_tip_reach_m, 0.0)
      .Gt("max_cut_step_m", max_cut_step_m, 0.0)
      .Gt("curl_reach_m", curl_reach_m, 0.0)
      .Gt("curl_edge_step_m", curl_edge_step_m, 0.0)
      .Ge("max_blobs", max_blobs, 1)
      .Gt("max_band_cut_share", max_band_cut_share, 0.0)
      .Gt("max_background_cut_share", max_background_cut_share, 0.0)
      .Gt("support_plane_tol_m", support_plane_tol_m, 0.0)
      .Gt("support_fit_tol_m", support_fit_tol_m, 0.0)
      .Gt("min_support_area_m2", min_support_area_m2, 0.0)
      .ok();
}

HandDetector::HandDetector(const PinholeCamera& camera, const HandDetectorOptions& options)
    : camera_(camera), projector_(camera), options_(options) {}

cv::Vec3d HandDetector::BackProject(cv::Point2f pixel, double z) const {
  // The precomputed undistorted rays, interpolated: iterating the distortion
  // model per point would cost more than the rest of the frame.
  const cv::Mat2f& rays = projector_.rays();
  const float x = std::clamp(pixel.x, 0.0f, static_cast<float>(rays.cols - 1));
  const float y = std::clamp(pixel.y, 0.0f, static_cast<float>(rays.rows - 1));
  const int u0 = std::min(static_cast<int>(x), rays.cols - 2),
            v0 = std::min(static_cast<int>(y), rays.rows - 2);
  const float a = x - u0, b = y - v0;
  const cv::Vec2f r = (1 - a) * (1 - b) * rays(v0, u0) + a * (1 - b) * rays(v0, u0 + 1) +
                      (1 - a) * b * rays(v0 + 1, u0) + a * b * rays(v0 + 1, u0 + 1);
  return {r[0] * z, r[1] * z, z};
}

int HandDetector::DepthWindow(double px_per_m) const {
  return std::max(1, static_cast<int>(0.5 * options_.depth_window_m * px_per_m));
}

double HandDetector::SampleDepth(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f p, int half,
                                 double quantile) {
  for (int grow = 0; grow < 3; ++grow, half *= 2) {
    std::vector<float> values;
    const int u0 = std::max(0, static_cast<int>(p.x) - half),
              u1 = std::min(z.cols - 1, static_cast<int>(p.x) + half);
    const int v0 = std::max(0, static_cast<int>(p.y) - half),
              v1 = std::min(z.rows - 1, static_cast<int>(p.y) + half);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u)
        if (mask(v, u) && std::isfinite(z(v, u))) values.push_back(z(v, u));
    if (values.size() >= 3) {
      auto mid = values.begin() + static_cast<std::ptrdiff_t>(quantile * (values.size() - 1) + 0.5);
      std::nth_element(values.begin(), mid, values.end());
      return *mid;
    }
  }
  return NAN;
}

namespace {

double Dist(cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); }

// The mask's run (pixels) along the line through `q` across the unit direction
// `axis`: from q out to one side (q included), then from q's neighbour out to
// the other, each up to `limit` pixels, each ending at the first pixel off the
// mask.
float WidthAcross(const cv::Mat1b& mask, cv::Point2f q, cv::Point2f axis, double limit) {
  const cv::Point2f across(-axis.y, axis.x);
  float width = 0;
  for (float sign : {1.0f, -1.0f})
    for (float t = sign > 0 ? 0.0f : 1.0f; t < limit; t += 1.0f) {
      const cv::Point2f r = q + across * (sign * t);
      const int u = static_cast<int>(std::lround(r.x)), v = static_cast<int>(std::lround(r.y));
      if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !mask(v, u)) break;
      width += 1.0f;
    }
  return width;
}

// The mask's width (m) 2 cm in from a tip, across the direction to the palm;
// at most 10 cm is measured (the pixel on the line counted on both sides).
double WidthBehindTip(const cv::Mat1b& mask, cv::Point2f tip, cv::Point2f palm, double px_per_m) {
  cv::Point2f in = palm - tip;
  in *= 1.0f / std::max(1e-3f, std::hypot(in.x, in.y));
  const cv::Point2f q = tip + in * static_cast<float>(0.02 * px_per_m);
  const int u = static_cast<int>(std::lround(q.x)), v = static_cast<int>(std::lround(q.y));
  if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !mask(v, u)) return 0;
  return (WidthAcross(mask, q, in, 0.1 * px_per_m) + 1.0f) / px_per_m;
}

// A finger stays about as wide as its round end (`diameter` pixels, ending at
// `apex`, centred at `centre`) a diameter behind it, two fingers side by side
// twice that; a wedge (a table's corner) widens at once. Told apart where the
// cap is resolved: 12 pixels across or more (nearer than about 0.9 m for an
// index); an unresolved cap counts as a finger.
bool StaysFingerWide(const cv::Mat1b& mask, cv::Point2f apex, cv::Point2f centre, float diameter) {
  cv::Point2f axis = centre - apex;
  const float al = std::hypot(axis.x, axis.y);
  if (diameter < 12.0f || al <= 0.1f) return true;
  axis *= 1.0f / al;
  const float w = WidthAcross(mask, apex + axis * diameter, axis, 4 * diameter);
  return w > 0 && w <= 2.2f * diameter + 4.0f;
}

// A fingertip's round end on the hand's outline: the circle fitted to the
// whole end, and the centre of the end sphere's image.
struct TipCap {
  Circle end;
  cv::Point2f centre;
};

// The fingertip cap at outline index `end`, `r_px` being the finger's radius
// in pixels. The cap is the outline walked both ways from the end until it is
// 1.4 radii away (a semicircle's ends are sqrt(2) radii from its apex), so a
// neighbouring finger's edge stays out where the end lies on the finger's
// axis. Where it does not, or the cap meets a finger pressed to it, part of
// the walk is a finger's side or a notch, which pulls the fit of the whole
// end off the cap's circle: the sphere's centre is that of the circle most of
// the walk lies on. The whole end's fit is what the hand check reads (its
// width; two fingers' ends side by side are one wide end). Nothing when the
// outline there is no round cap of about that radius.
std::optional<TipCap> TipCapAt(const std::vector<cv::Point>& outline, int end, float r_px) {
  const int n = static_cast<int>(outline.size());
  const cv::Point2f apex = outline[static_cast<size_t>(end)];
  std::vector<cv::Point2f> cap{apex};
  for (int dir : {-1, 1})
    for (int k = 1; k < n / 2; ++k) {
      const cv::Point2f q = outline[static_cast<size_t>(((end + dir * k) % n + n) % n)];
      if (Dist(q, apex) > 1.4f * r_px) break;
      cap.push_back(q);
    }
  const auto round_cap = [&](const Circle& c) {
    return c.radius >= 0.5f * r_px && c.radius <= 2.0f * r_px && Dist(c.centre, apex) <= 2.0 * r_px;
  };
  const std::optional<Circle> whole = FitCircle(cap);
  if (!whole || !round_cap(*whole)) return std::nullopt;
  const std::optional<Circle> most = FitCircleRobust(cap, round_cap);
  return TipCap{*whole, most ? most->centre : whole->centre};
}

// The end of the finger an outline point lies on: walking the outline both
// ways from it, up to `reach` pixels away, the point furthest from the palm
// centre. A walk stops where the outline turns back towards the palm by more
// than `descent` pixels (into the valley before the next finger). Hull points
// bracketing a valley sit anywhere on the finger's end or side. Nor does a
// walk cross a `notch` (the bottom of a shallower valley: a shorter finger's
// end beside a longer one, the fingers closed).
int FingerEnd(const std::vector<cv::Point>& outline, int start, cv::Point2f palm, double reach,
              double descent, const std::vector<int>& notches) {
  const int n = static_cast<int>(outline.size());
  const cv::Point2f s = outline[static_cast<size_t>(start)];
  int best = start;
  double best_d = Dist(s, palm);
  for (int dir : {-1, 1}) {
    double walk_best = best_d;
    for (int k = 1; k < n / 2; ++k) {
      const int i = ((start + dir * k) % n + n) % n;
      const cv::Point2f q = outline[static_cast<size_t>(i)];
      if (Dist(q, s) > reach) break;
      if (std::find(notches.begin(), notches.end(), i) != notches.end()) break;
      const double d = Dist(q, palm);
      if (d < walk_best - descent) break;
      walk_best = std::max(walk_best, d);
      if (d > best_d) best_d = d, best = i;
    }
  }
  return best;
}

// Where the outline from a valley's bottom (`far`) to the hull point beyond it
// (`end`, walked in direction `dir`) passes the end of a shorter finger first:
// closed fingers side by side, the hull running over the shorter one's end to
// the longer one's. That finger's end is the hull point of the walk before
// its first notch (a dip of `min_px` to `max_px` below the walk's own hull, its
// bottom beyond `beyond` pixels from the palm centre); the notch's bottom is
// added to `notches`. Nothing when the walk passes no such notch.
std::optional<int> ShorterFingerEnd(const std::vector<cv::Point>& outline, int far, int end,
                                    int dir, cv::Point2f palm, double beyond, double min_px,
                                    double max_px, std::vector<int>* notches) {
  const int n = static_cast<int>(outline.size());
  thread_local std::vector<cv::Point> walk;
  thread_local std::vector<int> walk_index, hull;
  walk.clear();
  walk_index.clear();
  for (int k = 0, i = far; k < n; ++k, i = ((i + dir) % n + n) % n) {
    walk.push_back(outline[static_cast<size_t>(i)]);
    walk_index.push_back(i);
    if (i == end) break;
  }
  if (walk.size() < 8 || walk_index.back() != end) return std::nullopt;
  // The walk's hull points in the walk's order; the dip between two
  // neighbours is the walk's furthest point from the line joining them.
  // (cv::convexityDefects refuses most walks: closed by the line from their
  // end back to the valley, they cross themselves, and its hull indices are
  // then not monotonous.)
  cv::convexHull(walk, hull, false, false);
  std::sort(hull.begin(), hull.end());
  std::optional<std::pair<int, int>> first;  // the hull point before the dip, its bottom
  for (size_t h = 1; h < hull.size() && !first; ++h) {
    const int i0 = hull[h - 1], i1 = hull[h];
    if (i0 == 0 || i1 - i0 < 2) continue;  // the valley's own side; no dip
    const cv::Point2f p0 = walk[static_cast<size_t>(i0)], p1 = walk[static_cast<size_t>(i1)];
    const cv::Point2f chord = p1 - p0;
    const float len = std::hypot(chord.x, chord.y);
    if (len < 1) continue;
    double depth = 0;
    int bottom = i0;
    for (int k = i0 + 1; k < i1; ++k) {
      const cv::Point2f q = cv::Point2f(walk[static_cast<size_t>(k)]) - p0;
      const double dist = std::abs(chord.x * q.y - chord.y * q.x) / len;
      if (dist > depth) depth = dist, bottom = k;
    }
    if (depth < min_px || depth >= max_px) continue;
    if (Dist(walk[static_cast<size_t>(bottom)], palm) <= beyond || Dist(p0, palm) <= beyond)
      continue;
    first = std::make_pair(i0, bottom);
  }
  if (!first) return std::nullopt;
  notches->push_back(walk_index[static_cast<size_t>(first->second)]);
  return walk_index[static_cast<size_t>(first->first)];
}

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

// Whether the surface goes on beyond an end of the mask at `p` (depth `zp`),
// away from `palm`: three quarters of the pixels off the mask beyond it, over
// a finger's width (`width_px`, the first two left out: the mask's cleaning
// takes a pixel or two off a finger's end), have depth within `max_step` of
// zp. A finger's end is a step in depth to what lies behind it, or the
// sensor's shadow; a finger's end the cleaning took off (thin, next to the
// shadow) goes on for less than its width.
bool SurfaceGoesOn(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f p, cv::Point2f palm,
                   double zp, double max_step, double width_px) {
  const cv::Point2f d = (p - palm) / std::max(1e-3, Dist(p, palm));
  const int n = std::max(6, cvRound(width_px));
  int off = 0, near = 0;
  for (int k = 1; k <= 3 * n && off < n + 2; ++k) {
    const cv::Point q(cvRound(p.x + k * d.x), cvRound(p.y + k * d.y));
    if (q.x < 0 || q.y < 0 || q.x >= z.cols || q.y >= z.rows) return false;
    if (mask(q)) continue;
    if (++off > 2) near += std::abs(z(q) - zp) < max_step;  // NaN: no
  }
  return 4 * near >= 3 * n;
}

// Votes for a fingertip's centre (each `r` pixels inside an edge pixel): their
// clusters (at least kMinVotes within 0.6 r), densest first, and of those the
// one furthest from `palm` (the others: the ends and sides of the fingers
// curled beside it). Nothing without a cluster.
std::optional<cv::Point2f> FurthestVoteCluster(const std::vector<cv::Point2f>& votes, double r,
                                               cv::Point2f palm) {
  constexpr int kMinVotes = 4;
  const float near = static_cast<float>(0.6 * r), apart = static_cast<float>(1.2 * r);
  std::vector<int> count(votes.size(), 0);
  for (size_t i = 0; i < votes.size(); ++i)
    for (size_t j = 0; j < votes.size(); ++j) count[i] += Dist(votes[i], votes[j]) < near;
  std::vector<size_t> order(votes.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return count[a] > count[b]; });
  std::vector<uchar> used(votes.size(), 0);
  std::optional<cv::Point2f> best;
  double best_palm = -1;
  for (const size_t i : order) {
    if (used[i] || count[i] < kMinVotes) continue;
    cv::Point2f sum(0, 0);
    int n = 0;
    for (size_t j = 0; j < votes.size(); ++j) {
      const float d = Dist(votes[i], votes[j]);
      if (d < near && !used[j]) sum += votes[j], ++n;
      if (d < apart) used[j] = 1;
    }
    const cv::Point2f centre = sum / std::max(1, n);
    if (Dist(centre, palm) > best_palm) best_palm = Dist(centre, palm), best = centre;
  }
  return best;
}

// A tip's depth window may also hold the finger's middle segment or the palm
// behind it (a finger bent towards the camera): its depth is the front
// surface, a low quantile.
constexpr double kTipQuantile = 0.2;
// What lies this far in front of the palm's plane is not the palm (a finger).
constexpr double kPalmFrontTrimM = 0.012;
// A row's run without depth between two of the band's pixels is the hand's
// when no wider than this many times the shadow their depths cast, plus the
// sensor's dropouts along an edge (this many pixels).
constexpr double kShadowSlack = 1.5;
constexpr double kShadowEdgePx = 3.0;

// The centroid of the mask's pixels within `radius` of p whose depth is in
// [z_lo, z_hi], if there are a few.
std::optional<cv::Point2f> SurfaceCentre(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f p,
                                         float radius, double z_lo, double z_hi) {
  cv::Point2f sum(0, 0);
  int n = 0;
  const int r = static_cast<int>(std::ceil(radius));
  for (int v = std::max(0, cvRound(p.y) - r); v <= std::min(z.rows - 1, cvRound(p.y) + r); ++v)
    for (int u = std::max(0, cvRound(p.x) - r); u <= std::min(z.cols - 1, cvRound(p.x) + r); ++u) {
      const float du = static_cast<float>(u) - p.x, dv = static_cast<float>(v) - p.y;
      if (du * du + dv * dv > radius * radius || !mask(v, u) || !(z(v, u) >= z_lo) ||
          !(z(v, u) <= z_hi))
        continue;
      sum += cv::Point2f(static_cast<float>(u), static_cast<float>(v));
      ++n;
    }
  if (n < 5) return std::nullopt;
  return sum / n;
}

// The index on the outline of a point of its simplified polygon.
int OutlineIndex(const std::vector<cv::Point>& outline, cv::Point p) {
  int best = 0;
  int best_d = INT_MAX;
  for (size_t i = 0; i < outline.size(); ++i) {
    const cv::Point d = outline[i] - p;
    const int d2 = d.x * d.x + d.y * d.y;
    if (d2 < best_d) best_d = d2, best = static_cast<int>(i);
    if (d2 == 0) break;
  }
  return best;
}

}  // namespace

// The depth image the detector reads: metric `z`, or 11-bit `raw` codes
// converted through `table` where they are read (then `z` is the buffer they
// are converted into). `foreground`, with a learned background: the pixels
// that can be a hand (z holds the whole frame).
struct HandDetector::DepthInput {
  const cv::Mat1f& z;
  const cv::Mat1w* raw;
  const DepthTable* table;
  const cv::Mat1b* foreground = nullptr;
};

HandObservation HandDetector::Detect(const cv::Mat1f& z,
                                     const std::optional<IdentityHint>& hint) const {
  return DetectImpl({z, nullptr, nullptr}, hint);
}

HandObservation HandDetector::Detect(const cv::Mat1f& z, const cv::Mat1b& foreground,
                                     const std::optional<IdentityHint>& hint) const {
  DG_CHECK(foreground.size() == z.size());
  return DetectImpl({z, nullptr, nullptr, &foreground}, hint);
}

HandObservation HandDetector::Detect(const cv::Mat1w& raw, const DepthTable& table,
                                     const std::optional<IdentityHint>& hint) const {
  buffers_.z.create(raw.size());
  return DetectImpl({buffers_.z, &raw, &table}, hint);
}

void HandDetector::HalfResolutionValid(const DepthInput& in) const {
  const HandDetectorOptions& o = options_;
  const cv::Mat1f& z = in.z;
  // Working images live in the detector (allocated once: fresh 300 KB buffers
  // every frame cost page faults).
  Buffers& w = buffers_;
  w.zh.create(z.rows / 2, z.cols / 2);
  w.valid.create(w.zh.size());
  cv::Mat1f& zh = w.zh;
  cv::Mat1b& valid = w.valid;
  const bool exclude = !w.excluded.empty() && w.excluded.size() == zh.size();
  for (int v = 0; v < zh.rows; ++v) {
    float* h = zh.ptr<float>(v);
    uchar* m = valid.ptr<uchar>(v);
    const uchar* x = exclude ? w.excluded.ptr<uchar>(v) : nullptr;
    if (in.raw) {
      const uint16_t* rr = in.raw->ptr<uint16_t>(2 * v);
      for (int u = 0; u < zh.cols; ++u)
        h[u] = in.table->At(2 * u, 2 * v, rr[2 * u]);  // codes >= 2047 read as no depth
    } else {
      const float* zr = z.ptr<float>(2 * v);
      for (int u = 0; u < zh.cols; ++u) h[u] = zr[2 * u];
    }
    for (int u = 0; u < zh.cols; ++u)
      m[u] = (h[u] >= o.near_m && h[u] <= o.far_m) ? 255 : 0;  // NaN fails both
    if (in.foreground) {
      const uchar* fg = in.foreground->ptr<uchar>(2 * v);
      for (int u = 0; u < zh.cols; ++u) m[u] &= fg[2 * u];
    }
    if (x)
      for (int u = 0; u < zh.cols; ++u) m[u] &= static_cast<uchar>(~x[u]);
    if (!w.planes.empty()) {
      const cv::Vec2f* ray = projector_.rays().ptr<cv::Vec2f>(2 * v);
      for (int u = 0; u < zh.cols; ++u)
        if (m[u] && OnSupportPlane({ray[2 * u][0] * h[u], ray[2 * u][1] * h[u], h[u]})) m[u] = 0;
    }
  }
}

std::optional<HandDetector::NearestBlob> HandDetector::FindNearestBlob(const DepthInput& in,
                                                                       double band_m,
                                                                       HandFeatures* f) const {
  const HandDetectorOptions& o = options_;
  const cv::Mat1f& z = in.z;
  // Half resolution (a hand is still hundreds of pixels there): valid depth
  // within the limits, speckle removed, the front of the nearest significant
  // blob, its band and the component holding most of the nearest surface.
  HalfResolutionValid(in);
  Buffers& w = buffers_;
  const cv::Mat1f& zh = w.zh;
  cv::Mat1b& valid = w.valid;
  constexpr double kBin = 0.002;  // depth histogram bin
  std::vector<int> hist(static_cast<size_t>((o.far_m - o.near_m) / kBin) + 2, 0);
  const int min_blob_half = std::max(1, o.min_blob_px / 4);
  if (o.morphology_px > 0) {
    const int r = std::max(1, o.morphology_px / 2);
    cv::morphologyEx(valid, valid, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  }
  int64_t total = 0;
  for (int v = 0; v < zh.rows; ++v) {
    const float* h = zh.ptr<float>(v);
    const uchar* m = valid.ptr<uchar>(v);
    for (int u = 0; u < zh.cols; ++u)
      if (m[u]) ++hist[static_cast<size_t>((h[u] - o.near_m) / kBin)], ++total;
  }
  if (total < min_blob_half) return std::nullopt;
  // A small quantile of the depths, not the single nearest pixel.
  const int64_t k = std::max(1, min_blob_half / 4);
  int64_t cum = 0;
  size_t bin = 0;
  while (bin + 1 < hist.size() && cum + hist[bin] <= k) cum += hist[bin++];
  const double front = o.near_m + (bin + 0.5) * kBin;
  const double back = front + band_m;
  f->band_near_m = front;
  f->band_far_m = back;
  w.band.create(zh.size());
  cv::Mat1b& band = w.band;
  for (int v = 0; v < zh.rows; ++v) {
    const float* h = zh.ptr<float>(v);
    const uchar* m = valid.ptr<uchar>(v);
    uchar* b = band.ptr<uchar>(v);
    for (int u = 0; u < zh.cols; ++u) b[u] = (m[u] && h[u] <= back) ? 255 : 0;
  }
  // Labels only (OpenCV's statistics pass costs more than the labelling); each
  // blob's area, bounding box and nearest-surface count in one pass here.
  cv::Mat& labels = w.labels;
  const int n = cv::connectedComponents(band, labels, 8, CV_32S);
  struct Blob {
    int area = 0, near = 0, u0 = INT_MAX, v0 = INT_MAX, u1 = -1, v1 = -1;
  };
  std::vector<Blob> blobs(static_cast<size_t>(n));
  const float near_limit = static_cast<float>(front + 0.03);
  for (int v = 0; v < zh.rows; ++v) {
    const int* l = labels.ptr<int>(v);
    const float* h = zh.ptr<float>(v);
    for (int u = 0; u < zh.cols; ++u) {
      if (l[u] <= 0) continue;
      Blob& b = blobs[static_cast<size_t>(l[u])];
      ++b.area;
      b.near += h[u] <= near_limit;
      b.u0 = std::min(b.u0, u), b.u1 = std::max(b.u1, u);
      b.v0 = std::min(b.v0, v), b.v1 = std::max(b.v1, v);
    }
  }
  int best = -1;
  for (int l = 1; l < n; ++l)
    if (blobs[static_cast<size_t>(l)].area >= min_blob_half &&
        (best < 0 || blobs[static_cast<size_t>(l)].near > blobs[static_cast<size_t>(best)].near))
      best = l;
  if (best < 0) return std::nullopt;
  // The blob's bounding box at full resolution, with a margin.
  const Blob& blob = blobs[static_cast<size_t>(best)];
  const cv::Rect roi = cv::Rect(2 * blob.u0 - 6, 2 * blob.v0 - 6, 2 * (blob.u1 - blob.u0 + 1) + 12,
                                2 * (blob.v1 - blob.v0 + 1) + 12) &
                       cv::Rect(0, 0, z.cols, z.rows);
  return NearestBlob{best, back, roi};
}

bool HandDetector::ExtractHandMask(const DepthInput& in, const NearestBlob& blob) const {
  const HandDetectorOptions& o = options_;
  const cv::Mat1f& z = in.z;
  const cv::Rect& roi = blob.roi;
  Buffers& w = buffers_;
  // Full resolution from here, inside the blob's bounding box: the band's
  // pixels connected to the half-resolution blob.
  if (in.raw) {
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
      const uint16_t* rr = in.raw->ptr<uint16_t>(v);
      float* zr = w.z.ptr<float>(v);  // `z` is w.z on this path
      for (int u = roi.x; u < roi.x + roi.width; ++u) zr[u] = in.table->At(u, v, rr[u]);
    }
  }
  // Zero where the last frame's hand was (the rest of the mask is still zero).
  if (w.mask.size() != z.size()) {
    w.mask.create(z.size());
    w.mask.setTo(0);
  } else {
    w.mask(w.mask_roi).setTo(0);
  }
  w.mask_roi = roi;
  cv::Mat1b& mask = w.mask;
  cv::Mat1b sub(roi.size());
  for (int v = 0; v < roi.height; ++v) {
    const float* zr = z.ptr<float>(roi.y + v) + roi.x;
    uchar* m = sub.ptr<uchar>(v);
    for (int u = 0; u < roi.width; ++u)
      m[u] = (zr[u] >= o.near_m && zr[u] <= blob.back_m) ? 255 : 0;
    if (in.foreground) {
      const uchar* fg = in.foreground->ptr<uchar>(roi.y + v) + roi.x;
      for (int u = 0; u < roi.width; ++u) m[u] &= fg[u];
    }
    if (!w.planes.empty()) {
      const cv::Vec2f* ray = projector_.rays().ptr<cv::Vec2f>(roi.y + v) + roi.x;
      for (int u = 0; u < roi.width; ++u)
        if (m[u] && OnSupportPlane({ray[u][0] * zr[u], ray[u][1] * zr[u], zr[u]})) m[u] = 0;
    }
  }
  // The band before the opening, kept for the palm's (PalmCentre).
  sub.copyTo(w.band_roi);
  if (o.morphology_px > 0) {
    // The opening removes speckle and cuts thin bridges; the closing after it,
    // inside the band, restores the short necks it cut within the hand: a
    // fingertip pointing at the camera joins its finger across the sensor's
    // shadow by a neck a few pixels wide.
    const cv::Mat1b& band = w.band_roi;
    const cv::Mat disc = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, {2 * o.morphology_px + 1, 2 * o.morphology_px + 1});
    cv::morphologyEx(sub, sub, cv::MORPH_OPEN, disc);
    cv::morphologyEx(sub, sub, cv::MORPH_CLOSE, disc);
    cv::bitwise_and(sub, band, sub);
  }
  // Keep the full-resolution component that overlaps the chosen blob most.
  const cv::Mat& labels = w.labels;
  cv::Mat& sub_labels = w.sub_labels;
  const int sn = cv::connectedComponents(sub, sub_labels, 8, CV_32S);
  std::vector<int> overlap(static_cast<size_t>(sn), 0);
  for (int v = 0; v < roi.height; ++v) {
    const int* sl = sub_labels.ptr<int>(v);
    const int hv = (roi.y + v) / 2;
    if (hv >= labels.rows) continue;
    const int* hl = labels.ptr<int>(hv);
    for (int u = 0; u < roi.width; ++u) {
      const int hu = (roi.x + u) / 2;
      if (sl[u] > 0 && hu < labels.cols && hl[hu] == blob.label)
        ++overlap[static_cast<size_t>(sl[u])];
    }
  }
  const int keep =
      static_cast<int>(std::max_element(overlap.begin(), overlap.end()) - overlap.begin());
  if (keep <= 0) return false;
  cv::Mat1b dst = mask(roi);
  for (int v = 0; v < roi.height; ++v) {
    const int* sl = sub_labels.ptr<int>(v);
    uchar* m = dst.ptr<uchar>(v);
    for (int u = 0; u < roi.width; ++u) m[u] = sl[u] == keep ? 255 : 0;
  }
  cv::morphologyEx(dst, dst, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  return true;
}

void HandDetector::FillShadows(const cv::Mat1f& z, const cv::Rect& roi, cv::Mat1b* band) const {
  const double shadow_px_per_inverse_m = camera_.fx * kKinectBaselineM;
  for (int v = 0; v < roi.height; ++v) {
    const float* zr = z.ptr<float>(roi.y + v) + roi.x;
    uchar* m = band->ptr<uchar>(v);
    int last = -1;  // the row's last band pixel
    for (int u = 0; u < roi.width; ++u) {
      if (!m[u]) continue;
      const int gap = u - last - 1;
      if (last >= 0 && gap > 0) {
        bool no_depth = true;
        for (int k = last + 1; k < u && no_depth; ++k) no_depth = !std::isfinite(zr[k]);
        const double shadow_px = shadow_px_per_inverse_m * std::abs(1.0 / zr[u] - 1.0 / zr[last]);
        if (no_depth && gap <= kShadowSlack * shadow_px + kShadowEdgePx)
          std::fill(m + last + 1, m + u, uchar(255));
      }
      last = u;
    }
  }
}

HandDetector::CutShares HandDetector::CutShare(const DepthInput& in, const cv::Mat1b& mask,
                                               const NearestBlob& blob) const {
  // Outline pixels with a neighbour outside the mask where the surface goes
  // on: just beyond the band's far end (the blob ends because the band does),
  // or background at the outline's own depth (because the foreground does).
  const cv::Mat1f& z = in.z;
  const std::vector<cv::Point>& outline = buffers_.outline;
  if (outline.empty()) return {};
  const float lo = static_cast<float>(blob.back_m - 0.01),
              hi = static_cast<float>(blob.back_m + 0.03);
  const float step = static_cast<float>(options_.max_cut_step_m);
  const cv::Rect inside(1, 1, z.cols - 2, z.rows - 2);
  size_t band = 0, background = 0;
  for (const cv::Point& p : outline) {
    if (!inside.contains(p)) continue;
    const float zp = z(p.y, p.x);
    // The blob's own surface reaches the band's end there, and goes on beyond it.
    const bool at_band_end = zp >= lo - 0.01f;
    if (!at_band_end && !in.foreground) continue;
    bool band_cut = false, background_cut = false;
    for (int dv = -1; dv <= 1 && !band_cut; ++dv)
      for (int du = -1; du <= 1 && !band_cut; ++du) {
        const int u = p.x + du, v = p.y + dv;
        if (mask(v, u) || !blob.roi.contains({u, v})) continue;
        const float d = z(v, u);
        band_cut = at_band_end && d >= lo && d <= hi;
        background_cut =
            background_cut || (in.foreground && !(*in.foreground)(v, u) && std::abs(d - zp) < step);
      }
    band += band_cut;
    background += !band_cut && background_cut;
  }
  const double n = static_cast<double>(outline.size());
  return {static_cast<double>(band) / n, static_cast<double>(band + background) / n};
}

double HandDetector::HandArea(const cv::Mat1f& z, const cv::Mat1b& mask,
                              const cv::Rect& roi) const {
  // Each pixel's footprint at depth z is (z / fx)(z / fy); every second pixel
  // in both directions stands for four.
  double sum = 0;
  for (int v = roi.y; v < roi.y + roi.height; v += 2) {
    const uchar* m = mask.ptr<uchar>(v);
    const float* zr = z.ptr<float>(v);
    for (int u = roi.x; u < roi.x + roi.width; u += 2)
      if (m[u] && std::isfinite(zr[u])) sum += static_cast<double>(zr[u]) * zr[u];
  }
  return 4.0 * sum / (camera_.fx * camera_.fy);
}

void HandDetector::HandBox(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                           HandFeatures* f) const {
  // Every second pixel is plenty.
  cv::Vec3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
  const cv::Mat2f& rays = projector_.rays();
  for (int v = roi.y; v < roi.y + roi.height; v += 2)
    for (int u = roi.x; u < roi.x + roi.width; u += 2) {
      if (!mask(v, u) || !std::isfinite(z(v, u))) continue;
      const cv::Vec3d p(rays(v, u)[0] * z(v, u), rays(v, u)[1] * z(v, u), z(v, u));
      for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
    }
  f->box_min_m = lo;
  f->box_max_m = hi;
}

bool HandDetector::ContourFeatures(const cv::Mat1b& mask, const cv::Rect& roi, HandFeatures* f,
                                   std::vector<cv::Point>* outline) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask(roi).clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, roi.tl());
  if (contours.empty()) return false;
  const auto largest = std::max_element(
      contours.begin(), contours.end(),
      [](const auto& a, const auto& b) { return cv::contourArea(a) < cv::contourArea(b); });
  cv::approxPolyDP(*largest, f->contour, 1.5, true);
  outline->swap(*largest);
  if (f->contour.size() < 5) return false;
  f->bounding_box = cv::boundingRect(f->contour);
  cv::minEnclosingCircle(f->contour, f->circle_centre, f->circle_radius);
  f->oriented_box = cv::minAreaRect(f->contour);
  std::vector<int> hull_idx;
  cv::convexHull(f->contour, hull_idx, false, false);
  for (int i : hull_idx) f->hull.push_back(f->contour[static_cast<size_t>(i)]);
  if (hull_idx.size() >= 3) {
    try {
      cv::convexityDefects(f->contour, hull_idx, f->defects);
    } catch (const cv::Exception&) {
      f->defects.clear();  // self-intersecting contour: no defects this frame
    }
  }
  return true;
}

void HandDetector::FindPalm(const cv::Mat1b& mask, const cv::Mat1b& palm, const cv::Rect& roi,
                            HandFeatures* f, bool ridge) {
  // The distance transform of `palm` at half resolution (a palm is ~60 px
  // across there), refined at full resolution around its maximum, which must
  // be in the hand's mask (`palm` may hold other surfaces of the band).
  cv::Mat1b half, half_mask;
  const cv::Size hs((roi.width + 1) / 2, (roi.height + 1) / 2);
  cv::resize(palm, half, hs, 0, 0, cv::INTER_NEAREST);
  cv::resize(mask(roi), half_mask, hs, 0, 0, cv::INTER_NEAREST);
  cv::Mat1f dist;
  cv::distanceTransform(half, dist, cv::DIST_L2, 3);  // 3x3 mask: ample for a palm centre
  double max_dist;
  cv::Point max_loc;
  cv::minMaxLoc(dist, nullptr, &max_dist, nullptr, &max_loc, half_mask);
  if (max_loc.x < 0) {  // too small to show at half resolution: no palm
    f->palm_pixel = cv::Point2f(roi.x + roi.width / 2.0f, roi.y + roi.height / 2.0f);
    f->palm_radius_px = 0;
    return;
  }
  const cv::Rect around =
      cv::Rect(roi.x + 2 * max_loc.x - 6, roi.y + 2 * max_loc.y - 6, 13, 13) & roi;
  const int r = static_cast<int>(2 * max_dist) + 8;
  const cv::Rect support =
      cv::Rect(around.x - r, around.y - r, around.width + 2 * r, around.height + 2 * r) & roi;
  cv::Mat1f fine;
  cv::distanceTransform(palm(support - roi.tl()), fine, cv::DIST_L2,
                        ridge ? cv::DIST_MASK_PRECISE : cv::DIST_MASK_3);
  double fine_max = -1;
  cv::Point fine_loc;
  cv::minMaxLoc(fine(around - support.tl()), nullptr, &fine_max, nullptr, &fine_loc, mask(around));
  f->palm_pixel = fine_loc + around.tl();
  f->palm_radius_px = static_cast<float>(fine_max);
  if (!ridge || fine_loc.x < 0) return;
  // A palm is longer than it is wide: its largest inscribed circle can slide
  // along it, and the single largest distance lands anywhere on that ridge
  // from frame to frame (a centimetre apart on a pinching hand). The ridge's
  // middle does not: the centroid of the connected centres within half a
  // pixel of the largest.
  cv::Mat1b top = (fine >= fine_max - 0.5) & mask(support);
  cv::Rect ridge_box;
  cv::floodFill(top, fine_loc + around.tl() - support.tl(), 128, &ridge_box, 0, 0, 8);
  const cv::Moments m = cv::moments(top(ridge_box) == 128, true);
  f->palm_pixel = cv::Point2f(static_cast<float>(m.m10 / m.m00 + ridge_box.x + support.x),
                              static_cast<float>(m.m01 / m.m00 + ridge_box.y + support.y));
}

double HandDetector::PalmDepth(const cv::Mat1f& z, const cv::Mat1b& mask, const HandFeatures& f) {
  // The palm's plane over its inscribed disc (0.8 of its radius, about 200
  // samples), evaluated at its centre, not a small window there: in a pinch
  // the curled fingers cross in front of the palm's centre, 4 cm nearer than
  // its surface. The plane is refitted to the samples less than 12 mm in front
  // of it (not the fingers), three times.
  const float r = 0.8f * f.palm_radius_px;
  const int step = std::max(1, static_cast<int>(r / 8));
  std::vector<cv::Vec3f> samples;  // offset from the centre (px) and depth
  const cv::Point2f c = f.palm_pixel;
  for (int v = std::max(0, static_cast<int>(c.y - r)); v <= std::min(z.rows - 1.0f, c.y + r);
       v += step)
    for (int u = std::max(0, static_cast<int>(c.x - r)); u <= std::min(z.cols - 1.0f, c.x + r);
         u += step) {
      const float du = static_cast<float>(u) - c.x, dv = static_cast<float>(v) - c.y;
      if (du * du + dv * dv <= r * r && mask(v, u) && std::isfinite(z(v, u)))
        samples.push_back({du, dv, z(v, u)});
    }
  if (samples.size() < 10) return SampleDepth(z, mask, c, 3);
  std::vector<float> depths(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) depths[i] = samples[i][2];
  std::sort(depths.begin(), depths.end());
  double at_centre = depths[depths.size() / 2];
  // The first plane through the far half: the palm's own samples while the
  // fingers cover less than half the disc (and the palm's plane exactly, from
  // any part of it, however it is tilted).
  std::vector<char> keep(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) keep[i] = samples[i][2] >= at_centre;
  for (int pass = 0; pass < 4; ++pass) {
    cv::Matx33d A = cv::Matx33d::zeros();
    cv::Vec3d b(0, 0, 0);
    int n = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
      if (!keep[i]) continue;
      const cv::Vec3d x(samples[i][0], samples[i][1], 1.0);
      A += x * x.t();
      b += x * static_cast<double>(samples[i][2]);
      ++n;
    }
    cv::Vec3d plane;
    if (n < 10 || !cv::solve(A, b, plane, cv::DECOMP_CHOLESKY)) break;
    at_centre = plane[2];
    for (size_t i = 0; i < samples.size(); ++i)
      keep[i] = samples[i][2] >=
                plane[0] * samples[i][0] + plane[1] * samples[i][1] + plane[2] - kPalmFrontTrimM;
  }
  // Within the disc's own depths: never extrapolated past them.
  return std::clamp(at_centre, static_cast<double>(depths[depths.size() / 20]),
                    static_cast<double>(depths[depths.size() - 1 - depths.size() / 20]));
}

std::optional<HandDetector::Palm> HandDetector::MeasurePalm(const cv::Mat1f& z,
                                                            const cv::Mat1b& mask,
                                                            const HandFeatures& f,
                                                            bool* hand_shaped, bool* narrow) const {
  const HandDetectorOptions& o = options_;
  const double palm_z = PalmDepth(z, mask, f);
  if (!std::isfinite(palm_z)) return std::nullopt;
  Palm palm;
  palm.px_per_m = camera_.fx / palm_z;
  const double palm_radius_m = f.palm_radius_px / palm.px_per_m;
  if (palm_radius_m < o.min_palm_radius_m || palm_radius_m > o.max_palm_radius_m) {
    *hand_shaped = false;  // something in the band, but not shaped like a hand
    *narrow = palm_radius_m < o.min_palm_radius_m;
    return std::nullopt;
  }
  palm.window = DepthWindow(palm.px_per_m);
  palm.skin_m = BackProject(f.palm_pixel, palm_z);
  return palm;
}

PointObservation HandDetector::PalmCentre(const cv::Mat1f& z, const cv::Mat1b& mask,
                                          const cv::Rect& roi, const HandFeatures& f,
                                          const Palm& palm) const {
  const double half = options_.palm_half_thickness_m;
  PointObservation out{f.palm_pixel, palm.skin_m + half * cv::normalize(palm.skin_m)};
  // The palm is measured on the band with its shadows filled, before the
  // opening could widen what they cut into it: the mask, and of the filled
  // band what lies within 3 pixels of it (the shadows in it, the strips the
  // opening cut off), not another surface it touches.
  Buffers& w = buffers_;
  w.band_roi.copyTo(w.palm_band);
  FillShadows(z, roi, &w.palm_band);
  cv::dilate(mask(roi), w.near_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  cv::bitwise_and(w.palm_band, w.near_mask, w.palm_band);
  cv::bitwise_or(w.palm_band, mask(roi), w.palm_band);
  // Its circle centred on its ridge (FindPalm).
  HandFeatures filled;
  FindPalm(mask, w.palm_band, roi, &filled, true);
  const auto at = [&](const HandFeatures& c) -> std::optional<PointObservation> {
    const double palm_z = PalmDepth(z, mask, c);
    if (!std::isfinite(palm_z)) return std::nullopt;
    const cv::Vec3d skin = BackProject(c.palm_pixel, palm_z);
    return PointObservation{c.palm_pixel, skin + half * cv::normalize(skin)};
  };
  // That band holds the mask: its circle is at least the mask's. One centred
  // outside the mask's circle is another region's (fingers and the shadows
  // between them, a hand seen edge-on); then the mask's own circle, centred
  // on its ridge alike, is the palm's.
  if (filled.palm_radius_px > f.palm_radius_px &&
      Dist(filled.palm_pixel, f.palm_pixel) <= f.palm_radius_px)
    if (const auto p = at(filled)) return *p;
  HandFeatures own;
  FindPalm(mask, mask(roi), roi, &own, true);
  if (own.palm_radius_px > 0)
    if (const auto p = at(own)) return *p;
  return out;
}

HandDetector::Fingertips HandDetector::FingertipCandidates(const cv::Mat1f& z,
                                                           const cv::Mat1b& mask,
                                                           const HandFeatures& f,
                                                           const Palm& palm) const {
  const HandDetectorOptions& o = options_;
  const double px_per_m = palm.px_per_m;
  Fingertips out;
  std::vector<TipCandidate>& cands = out.candidates;
  const float R = f.palm_radius_px;
  const std::vector<cv::Point>& outline = buffers_.outline;
  // The bottoms of valleys too shallow to count between fingers, beyond the
  // palm: where two closed fingers' ends meet. At least 3 pixels deep, above
  // the steps of the outline's pixels (and the sensor's edge noise).
  const double notch_px = std::max(3.0, o.min_notch_depth_m * px_per_m);
  std::vector<int> notches;
  for (const cv::Vec4i& d : f.defects) {
    const double depth_m = d[3] / 256.0 / px_per_m;
    const cv::Point far = f.contour[static_cast<size_t>(d[2])];
    if (d[3] / 256.0 >= notch_px && depth_m < o.min_defect_depth_m &&
        Dist(far, f.palm_pixel) > 1.3 * R)
      notches.push_back(OutlineIndex(outline, far));
  }
  auto add_candidate = [&](int start, double valley) {
    const int end = FingerEnd(outline, start, f.palm_pixel, o.tip_merge_m * px_per_m,
                              o.finger_radius_m * px_per_m, notches);
    const cv::Point2f p = outline[static_cast<size_t>(end)];
    if (Dist(p, f.palm_pixel) < 1.3 * R) return -1;  // not beyond the palm: no finger
    // Where the blob is cut by the image border it is not a fingertip.
    if (p.x <= 2 || p.y <= 2 || p.x >= z.cols - 3 || p.y >= z.rows - 3) return -1;
    // Out of a finger's reach of the palm (the forearm's end, a second person's hand).
    const double zp = SampleDepth(z, mask, p, palm.window);
    if (!std::isfinite(zp) || cv::norm(BackProject(p, zp) - palm.skin_m) > o.max_finger_reach_m)
      return -1;
    // A finger: 2 cm in from the tip, the mask is at most a finger wide.
    if (WidthBehindTip(mask, p, f.palm_pixel, px_per_m) > o.max_finger_width_m) return -1;
    // Where the mask ends but the surface goes on (cut by the band, or where it
    // meets a surface set aside: a forearm on a table) it is not a fingertip.
    if (SurfaceGoesOn(z, mask, p, f.palm_pixel, zp, o.max_cut_step_m,
                      2 * o.finger_radius_m * px_per_m))
      return -1;
    for (size_t i = 0; i < cands.size(); ++i)
      if (Dist(cands[i].p, p) < o.tip_merge_m * px_per_m) {
        cands[i].valley = std::max(cands[i].valley, valley);
        return static_cast<int>(i);
      }
    cands.push_back({p, valley, end});
    return static_cast<int>(cands.size() - 1);
  };
  for (const cv::Vec4i& d : f.defects) {
    const double depth_m = d[3] / 256.0 / px_per_m;
    const cv::Point2f far = f.contour[static_cast<size_t>(d[2])];
    if (depth_m < o.min_defect_depth_m) continue;
    if (Dist(far, f.palm_pixel) > 2.5 * R)
      continue;  // a valley far from the palm is not between fingers
    // Each side's finger: the hull point, or a shorter finger's end the
    // outline passes on its way there.
    const int far_i = OutlineIndex(outline, f.contour[static_cast<size_t>(d[2])]);
    int side[2];
    for (int k = 0; k < 2; ++k) {
      const int hull_i = OutlineIndex(outline, f.contour[static_cast<size_t>(d[k])]);
      side[k] = ShorterFingerEnd(outline, far_i, hull_i, k == 0 ? -1 : 1, f.palm_pixel, 1.3 * R,
                                 notch_px, o.min_defect_depth_m * px_per_m, &notches)
                    .value_or(hull_i);
    }
    const int a = add_candidate(side[0], depth_m);
    const int b = add_candidate(side[1], depth_m);
    if (a >= 0 && b >= 0 && a != b) out.valleys.push_back({a, b, depth_m, far});
  }
  return out;
}

HandDetector::WebChoice HandDetector::ChooseWeb(const Fingertips& tips,
                                                const std::optional<IdentityHint>& hint,
                                                double px_per_m) const {
  const std::vector<TipCandidate>& cands = tips.candidates;
  const std::vector<Valley>& valleys = tips.valleys;
  auto valley_size = [&](const Valley& v) {
    return v.depth_m * Dist(cands[static_cast<size_t>(v.a)].p, cands[static_cast<size_t>(v.b)].p);
  };
  WebChoice c;
  for (size_t i = 1; i < valleys.size(); ++i)
    if (valley_size(valleys[i]) > valley_size(valleys[c.valley])) c.valley = i;
  if (hint) {
    double best_cost = 4 * options_.tip_merge_m * px_per_m;
    for (size_t i = 0; i < valleys.size(); ++i) {
      const cv::Point2f va = cands[static_cast<size_t>(valleys[i].a)].p,
                        vb = cands[static_cast<size_t>(valleys[i].b)].p;
      const double keep = Dist(va, hint->thumb) + Dist(vb, hint->index),
                   swap = Dist(vb, hint->thumb) + Dist(va, hint->index);
      if (std::min(keep, swap) < best_cost) {
        best_cost = std::min(keep, swap);
        c.valley = i;
        c.hinted_a_is_thumb = keep <= swap;
        c.hint = &*hint;
      }
    }
    if (!c.hint) FollowOneEnd(tips, *hint, px_per_m, &c);
  }
  return c;
}

void HandDetector::FollowOneEnd(const Fingertips& tips, const IdentityHint& hint, double px_per_m,
                                WebChoice* c) const {
  const std::vector<TipCandidate>& cands = tips.candidates;
  // An end within half the pair's reach (ChooseWeb) of last frame's thumb or
  // index, and nearer it than half the other end's distance.
  const double reach = 2 * options_.tip_merge_m * px_per_m;
  const auto holds = [&](cv::Point2f e, cv::Point2f other, cv::Point2f at) {
    return Dist(e, at) < reach && Dist(e, at) < 0.5 * Dist(other, at);
  };
  double best_sum = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < tips.valleys.size(); ++i) {
    const cv::Point2f va = cands[static_cast<size_t>(tips.valleys[i].a)].p,
                      vb = cands[static_cast<size_t>(tips.valleys[i].b)].p;
    for (const bool a_is_thumb : {true, false}) {
      const cv::Point2f t = a_is_thumb ? va : vb, x = a_is_thumb ? vb : va;
      if (!holds(t, x, hint.thumb) && !holds(x, t, hint.index)) continue;
      // Of several (the index's end also bounds the valley beside the middle
      // finger), the one whose ends are nearer last frame's.
      const double sum = Dist(t, hint.thumb) + Dist(x, hint.index);
      if (sum < best_sum) {
        best_sum = sum;
        c->valley = i;
        c->hint = &hint;
        c->hinted_a_is_thumb = a_is_thumb;
        c->one_end = true;
      }
    }
  }
}

std::optional<PointObservation> HandDetector::LocateTip(const cv::Mat1f& z, const cv::Mat1b& mask,
                                                        const HandFeatures& f,
                                                        const TipCandidate& tip, int window,
                                                        double* width_m) const {
  // The end sphere's centre lies one radius inside the silhouette and one
  // radius behind the skin (TipAt).
  const cv::Point2f inward = f.palm_pixel - tip.p;
  const float len = std::max(1e-3f, std::hypot(inward.x, inward.y));
  const double zs0 = SampleDepth(z, mask, tip.p, window, kTipQuantile);
  if (!std::isfinite(zs0)) return std::nullopt;
  const float shift = static_cast<float>(options_.finger_radius_m * camera_.fx / zs0);
  // The centre of the silhouette's round end where it has one; else a radius
  // in from the end, towards the palm.
  cv::Point2f c = tip.p + inward * (shift / len);
  if (width_m) *width_m = NAN;
  // A cap's centre lies inside the silhouette, behind its end: a circle fitted
  // to an end that is no round cap (two fingers' ends side by side, a notch)
  // can have its centre outside.
  auto inside = [&](cv::Point2f q) {
    const cv::Point qi(cvRound(q.x), cvRound(q.y));
    return qi.x >= 0 && qi.y >= 0 && qi.x < mask.cols && qi.y < mask.rows && mask(qi) != 0 &&
           (q - tip.p).dot(inward) > 0;
  };
  bool capped = false;
  if (tip.outline_index >= 0)
    if (const auto cap = TipCapAt(buffers_.outline, tip.outline_index, shift);
        cap && inside(cap->end.centre)) {
      c = inside(cap->centre) ? cap->centre : cap->end.centre;
      capped = true;
      const bool elongated = StaysFingerWide(mask, tip.p, cap->end.centre, 2 * cap->end.radius);
      if (width_m && elongated) *width_m = 2.0 * cap->end.radius * zs0 / camera_.fx;
    }
  // A bent finger's end need not face the palm: the step towards the palm can
  // leave the silhouette, or land on the hand behind the finger (more than a
  // finger's width behind the end). Then the centre is that of the end's own
  // surface within two radii of it.
  const double finger_m = 2 * options_.finger_radius_m;
  if ((!capped && !inside(c)) || SampleDepth(z, mask, c, window, kTipQuantile) - zs0 > finger_m)
    c = SurfaceCentre(z, mask, tip.p, 2 * shift, zs0 - finger_m / 2, zs0 + finger_m).value_or(c);
  return TipAt(z, mask, c, window);
}

std::optional<PointObservation> HandDetector::TipAt(const cv::Mat1f& z, const cv::Mat1b& mask,
                                                    cv::Point2f c, int window) const {
  const double zs = SampleDepth(z, mask, c, window, kTipQuantile);
  if (!std::isfinite(zs)) return std::nullopt;
  const cv::Vec3d skin = BackProject(c, zs);
  return PointObservation{c, skin + options_.finger_radius_m * cv::normalize(skin)};
}

std::optional<cv::Point2f> HandDetector::CurledTip(const cv::Mat1f& z, const cv::Mat1b& mask,
                                                   cv::Point2f end, cv::Point2f palm,
                                                   int window) const {
  const HandDetectorOptions& o = options_;
  const double z_end = SampleDepth(z, mask, end, window);
  if (!std::isfinite(z_end)) return std::nullopt;
  const double px_per_m = camera_.fx / z_end;
  const double r = o.finger_radius_m * px_per_m;
  const int reach = std::max(4, cvRound(o.curl_reach_m * px_per_m));
  const cv::Point c0(cvRound(end.x), cvRound(end.y));
  const cv::Rect box = cv::Rect(c0.x - reach, c0.y - reach, 2 * reach + 1, 2 * reach + 1) &
                       cv::Rect(0, 0, z.cols, z.rows);
  if (!box.contains(c0) || !mask(c0) || !std::isfinite(z(c0))) return std::nullopt;
  // The surface that goes on from the end without a step (4-neighbours within
  // kStep of each other), within `reach` of it: the finger, and what it
  // touches.
  constexpr float kStep = 0.006f;
  std::vector<uchar>& in = curl_region_;
  in.assign(static_cast<size_t>(box.area()), 0);
  std::vector<cv::Point>& todo = curl_todo_;
  todo.assign(1, c0);
  in[static_cast<size_t>((c0.y - box.y) * box.width + c0.x - box.x)] = 1;
  std::vector<float>& depths = curl_depths_;
  depths.clear();
  const int reach2 = reach * reach;
  for (size_t k = 0; k < todo.size(); ++k) {
    const cv::Point p = todo[k];
    const float zp = z(p);
    depths.push_back(zp);
    for (const cv::Point d :
         {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
      const cv::Point q = p + d;
      if (!box.contains(q) || (q - c0).dot(q - c0) > reach2) continue;
      uchar& seen = in[static_cast<size_t>((q.y - box.y) * box.width + q.x - box.x)];
      if (seen || !mask(q) || !(std::abs(z(q) - zp) <= kStep)) continue;
      seen = 1;
      todo.push_back(q);
    }
  }
  // Curled: the silhouette's end lies behind the finger's front (a bent
  // joint) by more than a finger's width.
  const size_t k2 = depths.size() / 50;
  std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(k2), depths.end());
  if (z_end - depths[k2] <= 2 * o.finger_radius_m) return std::nullopt;
  // Its tip's edge: where that surface steps back to the hand behind it, more
  // than a finger's radius from the end and towards the palm. Each edge pixel
  // votes for the tip's centre one radius inside, away from the step.
  std::vector<cv::Point2f>& votes = curl_votes_;
  votes.clear();
  const cv::Point2f to_palm = palm - end;
  for (const cv::Point p : todo) {
    const cv::Point2f pf(static_cast<float>(p.x), static_cast<float>(p.y));
    if (Dist(pf, end) <= 2 * r || (pf - end).dot(to_palm) <= 0) continue;
    // The edge's normal: towards the neighbours (of 8) it steps back to.
    cv::Point2f n(0, 0);
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const cv::Point q(p.x + du, p.y + dv);
        if ((du == 0 && dv == 0) || q.x < 0 || q.y < 0 || q.x >= z.cols || q.y >= z.rows ||
            !mask(q) || !(z(q) - z(p) > o.curl_edge_step_m))
          continue;
        n += cv::Point2f(static_cast<float>(du), static_cast<float>(dv)) /
             std::hypot(static_cast<float>(du), static_cast<float>(dv));
      }
    const float len = std::hypot(n.x, n.y);
    // A tip's edge faces away from the silhouette's end.
    if (len < 0.5f || (pf - end).dot(n) <= 0) continue;
    votes.push_back(pf - static_cast<float>(r) * n / len);
  }
  const std::optional<cv::Point2f> best = FurthestVoteCluster(votes, r, palm);
  // A curled finger's tip folds back to about its joint's depth: within a
  // finger's width of its front (an edge further back is another finger's).
  if (!best || !(SampleDepth(z, mask, *best, 2, 0.2) - depths[k2] <= 2 * o.finger_radius_m))
    return std::nullopt;
  return best;
}

bool HandDetector::AssignThumbAndIndex(const cv::Mat1f& z, const cv::Mat1b& mask,
                                       const HandFeatures& f, const Fingertips& tips,
                                       const WebChoice& web, int window, HandObservation* obs,
                                       std::pair<double, double>* widths,
                                       bool* index_curled) const {
  const Valley& valley = tips.valleys[web.valley];
  double wa = NAN, wb = NAN;
  const auto a3 =
      LocateTip(z, mask, f, tips.candidates[static_cast<size_t>(valley.a)], window, &wa);
  const auto b3 =
      LocateTip(z, mask, f, tips.candidates[static_cast<size_t>(valley.b)], window, &wb);
  if (!a3 || !b3) return false;
  *widths = {wa, wb};
  // The thumb rises from the web between thumb and index, the index from a knuckle
  // 4-5 cm beyond it: the thumb's tip is the nearer one to the web.
  const double zw = SampleDepth(z, mask, valley.bottom, window);
  bool a_is_thumb = true;
  double margin_m = 0;  // how much nearer the web the thumb is
  if (std::isfinite(zw)) {
    const cv::Vec3d web3 = BackProject(valley.bottom, zw);
    const double da = cv::norm(a3->position_m - web3), db = cv::norm(b3->position_m - web3);
    a_is_thumb = da < db;
    margin_m = std::abs(da - db);
  }
  // Identities are kept from the last frame, unless the shape has clearly said
  // the other way round for kIdentityFrames frames in a row; those first taken
  // where the shape was unclear, and never clearly said since, give way to the
  // first frame that clearly says otherwise, and so do those kept by one end
  // alone (FollowOneEnd), which says less that this is the same pair. There
  // the shape speaks clearly only when both ends are fingertips, each with a
  // round cap: an end that slipped down its finger has none, and its distance
  // from the web says nothing.
  constexpr int kIdentityFrames = 3;
  const bool clear = margin_m > options_.identity_margin_m &&
                     (!web.one_end || (std::isfinite(wa) && std::isfinite(wb)));
  int contradicted = 0;
  bool borne_out = clear;
  if (web.hint) {
    if (web.hinted_a_is_thumb != a_is_thumb && clear)
      contradicted =
          web.hint->borne_out && !web.one_end ? web.hint->contradicted + 1 : kIdentityFrames;
    borne_out = web.hint->borne_out || clear;
    if (contradicted < kIdentityFrames)
      a_is_thumb = web.hinted_a_is_thumb;
    else
      contradicted = 0;
  }
  // Named by the silhouette's ends; then a finger curled towards the camera
  // is located at its tip.
  const auto uncurled = [&](const PointObservation& p, bool* curled) {
    if (const auto c = CurledTip(z, mask, p.pixel, f.palm_pixel, window))
      if (const auto t = TipAt(z, mask, *c, window)) {
        if (curled) *curled = true;
        return *t;
      }
    return p;
  };
  *index_curled = false;
  obs->points["thumb_tip"] = uncurled(a_is_thumb ? *a3 : *b3, nullptr);
  obs->points["index_tip"] = uncurled(a_is_thumb ? *b3 : *a3, index_curled);
  const cv::Point2f pa = tips.candidates[static_cast<size_t>(valley.a)].p,
                    pb = tips.candidates[static_cast<size_t>(valley.b)].p;
  if (!a_is_thumb) std::swap(widths->first, widths->second);
  // The thumb is thicker than the fingers: its centre lies further behind the skin.
  cv::Vec3d& thumb = obs->points["thumb_tip"].position_m;
  thumb += (options_.thumb_radius_m - options_.finger_radius_m) * cv::normalize(thumb);
  obs->identity = a_is_thumb ? IdentityHint{pa, pb, contradicted, borne_out, thumb[2]}
                             : IdentityHint{pb, pa, contradicted, borne_out, thumb[2]};
  return true;
}

void HandDetector::EndOnTips(const cv::Mat1f& z, const cv::Mat1b& mask, const NearestBlob& blob,
                             const cv::Rect& search, int margin_px) const {
  // The depth is read `margin_px` around the search, for the rays from its caps.
  const cv::Rect roi = search.empty()
                           ? blob.roi
                           : cv::Rect(search.x - margin_px, search.y - margin_px,
                                      search.width + 2 * margin_px, search.height + 2 * margin_px) &
                                 blob.roi;
  const cv::Rect caps = search.empty() ? roi : search & roi;
  Buffers& w = buffers_;
  std::vector<EndOnTip>& tips = w.end_on;
  tips.clear();
  constexpr float kNone = std::numeric_limits<float>::infinity();
  // The mask's depth in the band (its closing adds pixels without), smoothed
  // over 5x5 pixels of it (the sensor's noise on a flat face is some
  // millimetres from pixel to pixel).
  for (cv::Mat1f* m : {&w.end_on_z, &w.end_on_weight, &w.end_on_min})
    if (m->size() != z.size()) m->create(z.size());
  // Views of frame-sized images kept between frames; the filters treat the
  // view's border as the image's (BORDER_ISOLATED).
  cv::Mat1f zr = w.end_on_z(roi), weight = w.end_on_weight(roi), zmin = w.end_on_min(roi);
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const float d = z(v + roi.y, u + roi.x);
      const bool in = mask(v + roi.y, u + roi.x) && d >= options_.near_m && d <= blob.back_m;
      zr(v, u) = in ? d : 0.f;
      weight(v, u) = in ? 1.f : 0.f;
    }
  constexpr int kIsolated = cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED;
  cv::blur(zr, zr, cv::Size(5, 5), cv::Point(-1, -1), kIsolated);
  cv::blur(weight, weight, cv::Size(5, 5), cv::Point(-1, -1), kIsolated);
  float nearest = kNone;
  for (int v = 0; v < roi.height; ++v)
    for (int u = 0; u < roi.width; ++u) {
      const bool in = mask(v + roi.y, u + roi.x) && weight(v, u) > 0.3f;
      zr(v, u) = in ? zr(v, u) / weight(v, u) : kNone;
      nearest = std::min(nearest, zr(v, u));
    }
  if (!std::isfinite(nearest)) return;
  const double radius_m = options_.finger_radius_m;
  // A finger's radius at the nearest depth: the largest a cap is seen.
  const int r = std::max(1, cvRound(radius_m * camera_.fx / nearest));
  cv::erode(zr, zmin, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)),
            cv::Point(-1, -1), 1, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED,
            cv::morphologyDefaultBorderValue());
  constexpr int kRays = 16;
  // Whether the surface steps back, or ends, in every direction; `out`: the
  // directions in which the mask ends.
  const auto steps_back = [&](int u, int v, float z0, int* out) {
    *out = 0;
    const double reach = 2 * radius_m * camera_.fx / z0;
    for (int k = 0; k < kRays; ++k) {
      const double a = 2 * M_PI * k / kRays, du = std::cos(a), dv = std::sin(a);
      bool back = false;
      for (int s = 1; s <= reach && !back; ++s) {
        const int qu = u + cvRound(s * du), qv = v + cvRound(s * dv);
        // Out of the mask, or stepping back (a pixel without depth inside it
        // is neither).
        if (qu < 0 || qv < 0 || qu >= roi.width || qv >= roi.height ||
            !mask(qv + roi.y, qu + roi.x)) {
          back = true;
          ++*out;
        } else {
          const float zq = zr(qv, qu);
          back = std::isfinite(zq) && zq - z0 > 0.5 * radius_m;
        }
      }
      if (!back) return false;
    }
    return true;
  };
  for (int v = caps.y - roi.y; v < caps.y - roi.y + caps.height; ++v)
    for (int u = caps.x - roi.x; u < caps.x - roi.x + caps.width; ++u) {
      const float z0 = zr(v, u);
      int out = 0;
      if (std::isfinite(z0) && z0 <= zmin(v, u) && steps_back(u, v, z0, &out))
        tips.push_back({cv::Point2f(static_cast<float>(u + roi.x), static_cast<float>(v + roi.y)),
                        z0,
                        out,
                        {}});
    }
  // One per cap: the nearest, others within 1.5 radii of it set aside.
  std::stable_sort(tips.begin(), tips.end(),
                   [](const EndOnTip& a, const EndOnTip& b) { return a.z < b.z; });
  size_t kept = 0;
  for (size_t i = 0; i < tips.size(); ++i) {
    const double merge = 1.5 * radius_m * camera_.fx / tips[i].z;
    bool near_kept = false;
    for (size_t j = 0; j < kept && !near_kept; ++j) near_kept = Dist(tips[i].p, tips[j].p) < merge;
    if (!near_kept) tips[kept++] = tips[i];
  }
  tips.resize(kept);
  for (EndOnTip& t : tips) t.p_m = BackProject(t.p, t.z);
}

bool HandDetector::EndOnThumbAndIndex(const cv::Mat1f& z, const cv::Mat1b& mask,
                                      const NearestBlob& blob, const IdentityHint& hint,
                                      HandObservation* obs) const {
  EndOnTips(z, mask, blob);
  const std::vector<EndOnTip>& tips = buffers_.end_on;
  // The thumb: the tip nearest last frame's, within the reach ChooseWeb allows
  // a hinted tip, in the image and in depth.
  const double reach_m = 2 * options_.tip_merge_m;
  std::optional<size_t> thumb;
  double best = std::numeric_limits<double>::infinity();
  for (size_t t = 0; t < tips.size(); ++t) {
    const double d = Dist(tips[t].p, hint.thumb);
    if (d < best && d < reach_m * camera_.fx / tips[t].z &&
        !(std::abs(tips[t].z - hint.thumb_depth_m) > reach_m)) {
      best = d;
      thumb = t;
    }
  }
  // Else the tip standing apart from the others, the fingers side by side (a
  // finger's width from each other): more than two fingers' widths from any,
  // and within a finger's reach of last frame's thumb (the same hand).
  const bool hinted = thumb.has_value();
  if (!thumb && tips.size() >= 3) {
    double apart = 2 * options_.max_tip_width_m;
    const cv::Vec3d last = BackProject(hint.thumb, hint.thumb_depth_m);
    for (size_t t = 0; t < tips.size(); ++t) {
      if (cv::norm(tips[t].p_m - last) > options_.max_finger_reach_m) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < tips.size(); ++i)
        if (i != t) nearest = std::min(nearest, cv::norm(tips[i].p_m - tips[t].p_m));
      if (nearest > apart) {
        apart = nearest;
        thumb = t;
      }
    }
  }
  if (!thumb) return false;
  // The index: the finger beside the thumb, the tip nearest it.
  std::optional<size_t> index;
  best = options_.max_finger_reach_m;
  for (size_t i = 0; i < tips.size(); ++i) {
    const double d = cv::norm(tips[i].p_m - tips[*thumb].p_m);
    if (i != *thumb && d < best) {
      best = d;
      index = i;
    }
  }
  if (!index) return false;
  // Where the thumb is last frame's, so is the index: within a tip's merge
  // distance of last frame's (an in-plane index is no end-on tip, and the
  // finger beside it is not the index).
  if (hinted &&
      Dist(tips[*index].p, hint.index) > options_.tip_merge_m * camera_.fx / tips[*index].z)
    return false;
  const int window = DepthWindow(camera_.fx / tips[*thumb].z);
  const auto t3 = TipAt(z, mask, tips[*thumb].p, window),
             i3 = TipAt(z, mask, tips[*index].p, window);
  if (!t3 || !i3) return false;
  obs->points["thumb_tip"] = *t3;
  obs->points["index_tip"] = *i3;
  cv::Vec3d& t = obs->points["thumb_tip"].position_m;
  t += (options_.thumb_radius_m - options_.finger_radius_m) * cv::normalize(t);
  obs->identity =
      IdentityHint{tips[*thumb].p, tips[*index].p, hint.contradicted, hint.borne_out, t[2]};
  obs->hand_found = true;
  obs->rejected.clear();
  return true;
}

std::optional<PointObservation> HandDetector::UncoverIndex(
    const cv::Mat1f& z, const cv::Mat1b& mask, const NearestBlob& blob, const HandFeatures& f,
    cv::Point2f web, const Palm& palm, HandObservation* obs) const {
  const IdentityHint& ends = *obs->identity;
  const double px_per_m = palm.px_per_m;
  const double merge_px = options_.tip_merge_m * px_per_m;
  const double finger_px = 2 * options_.finger_radius_m * px_per_m;
  // Only within two fingers' widths of the index's end; the depth a finger's
  // width (twice that, the finger nearer than the palm) further for the rays.
  const int reach = cvCeil(2 * finger_px);
  EndOnTips(z, mask, blob,
            cv::Rect(cvFloor(ends.index.x) - reach, cvFloor(ends.index.y) - reach, 2 * reach + 2,
                     2 * reach + 2),
            cvCeil(2 * finger_px) + 3);
  // The index's end's finger, from the palm centre.
  const cv::Point2f along = ends.index - f.palm_pixel;
  const double along_len = std::max(1e-3, static_cast<double>(std::hypot(along.x, along.y)));
  const double z_end = SampleDepth(z, mask, ends.index, palm.window);
  std::optional<cv::Point2f> best;
  double best_d = std::numeric_limits<double>::infinity();
  for (const EndOnTip& t : buffers_.end_on) {
    const cv::Point2f p = t.p;
    const double to_index = Dist(p, ends.index);
    // Within two fingers' widths of the index's end: another finger's, a
    // finger's width to its side, or the index's own front, a finger's
    // radius nearer (the finger bending towards the camera); between that
    // end and the thumb (nearer the thumb and the web than it, nearer it
    // than the thumb), not the thumb; on the silhouette's edge (the mask
    // ends in 3 of its 16 directions), not a curled finger's in front of the palm.
    const cv::Point2f d = p - ends.index;
    const double aside = std::abs(d.x * along.y - d.y * along.x) / along_len;
    const double to_thumb = Dist(p, ends.thumb);
    const bool in_front = t.z < z_end - options_.finger_radius_m;
    if (to_index <= merge_px || to_index > 2 * finger_px || (aside < finger_px && !in_front) ||
        to_index >= to_thumb || to_thumb <= merge_px || to_thumb >= Dist(ends.index, ends.thumb) ||
        Dist(p, web) >= Dist(ends.index, web) || t.open_rays < 3)
      continue;
    if (to_index < best_d) {
      best_d = to_index;
      best = p;
    }
  }
  if (!best) return std::nullopt;
  const std::optional<PointObservation> tip = TipAt(z, mask, *best, palm.window);
  if (!tip) return std::nullopt;
  // The valley's end is the middle finger's.
  const PointObservation middle = obs->points["index_tip"];
  obs->points["index_tip"] = *tip;
  obs->identity->index = *best;
  return middle;
}

void HandDetector::NameOtherFingers(const cv::Mat1f& z, const cv::Mat1b& mask,
                                    const HandFeatures& f, const Fingertips& tips,
                                    const WebChoice& web, int window,
                                    const std::optional<PointObservation>& middle,
                                    HandObservation* obs) const {
  // In order around the palm away from the index.
  const cv::Point2f thumb_px = obs->points["thumb_tip"].pixel,
                    index_px = obs->points["index_tip"].pixel;
  const Valley& valley = tips.valleys[web.valley];
  const auto angle = [&](cv::Point2f p) {
    return std::atan2(p.y - f.palm_pixel.y, p.x - f.palm_pixel.x);
  };
  const double a_thumb = angle(thumb_px), a_index = angle(index_px);
  const double dir = std::remainder(a_index - a_thumb, 2 * M_PI) > 0 ? 1.0 : -1.0;
  std::vector<std::pair<double, TipCandidate>> rest;
  for (size_t i = 0; i < tips.candidates.size(); ++i) {
    if (static_cast<int>(i) == valley.a || static_cast<int>(i) == valley.b) continue;
    double rel = dir * std::remainder(angle(tips.candidates[i].p) - a_index, 2 * M_PI);
    if (rel <= 0) continue;  // on the thumb's side of the index: not a finger we can name
    rest.emplace_back(rel, tips.candidates[i]);
  }
  std::sort(rest.begin(), rest.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  const char* others[3] = {"middle_tip", "ring_tip", "pinky_tip"};
  size_t named = 0;
  if (middle) obs->points[others[named++]] = *middle;
  for (size_t i = 0; i < rest.size() && named < 3; ++i, ++named)
    if (const auto p = LocateTip(z, mask, f, rest[i].second, window, nullptr))
      obs->points[others[named]] = *p;
}

void HandDetector::FindWrist(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                             const HandFeatures& f, int window, HandObservation* obs) const {
  // Across the arm, 1.25 palm radii from the palm centre towards the forearm
  // (the mask's mass beyond the palm, opposite the fingers).
  const float R = f.palm_radius_px;
  const cv::Point2f thumb_px = obs->points["thumb_tip"].pixel;
  cv::Point2f tips_mean(0, 0);
  int tips_n = 0;
  for (const char* name : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"})
    if (const auto it = obs->points.find(name); it != obs->points.end())
      tips_mean += it->second.pixel, ++tips_n;
  tips_mean *= 1.0f / static_cast<float>(tips_n);
  cv::Point2f away = f.palm_pixel - tips_mean;
  const float al = std::hypot(away.x, away.y);
  cv::Point2f arm_sum(0, 0);
  int arm_n = 0;
  if (al > 1e-3f) {
    away *= 1.0f / al;
    for (int v = roi.y; v < roi.y + roi.height; v += 2)
      for (int u = roi.x; u < roi.x + roi.width; u += 2) {
        if (!mask(v, u)) continue;
        const cv::Point2f q(static_cast<float>(u) - f.palm_pixel.x,
                            static_cast<float>(v) - f.palm_pixel.y);
        if (q.dot(away) > 1.2f * R) arm_sum += q, ++arm_n;
      }
  }
  if (arm_n == 0) return;
  cv::Point2f arm = arm_sum * (1.0f / static_cast<float>(arm_n));
  arm *= 1.0f / std::max(1e-3f, std::hypot(arm.x, arm.y));
  const cv::Point2f w = f.palm_pixel + arm * (1.25f * R);
  const cv::Point2f across(-arm.y, arm.x);
  auto edge = [&](float sign) -> std::optional<cv::Point2f> {
    cv::Point2f last(-1, -1);
    for (float s = 0; s < 4 * R; s += 1.0f) {
      const cv::Point2f q = w + across * (sign * s);
      const int u = static_cast<int>(std::lround(q.x)), v = static_cast<int>(std::lround(q.y));
      if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !mask(v, u)) break;
      last = q;
    }
    if (last.x < 0) return std::nullopt;
    return last;
  };
  const auto e1 = edge(1.0f), e2 = edge(-1.0f);
  if (!e1 || !e2) return;
  // The radial point is on the thumb's side.
  const bool first_radial =
      (*e1 - w).dot(thumb_px - f.palm_pixel) > (*e2 - w).dot(thumb_px - f.palm_pixel);
  for (int i = 0; i < 2; ++i) {
    const cv::Point2f e = i == 0 ? *e1 : *e2;
    const double ze = SampleDepth(z, mask, e, window);
    if (!std::isfinite(ze)) continue;
    const bool radial = (i == 0) == first_radial;
    obs->points[radial ? "wrist_radial" : "wrist_ulnar"] = {e, BackProject(e, ze)};
  }
}

// The source paper's pipeline, step by step: the nearest blob and its depth
// band, the hand's mask, contour features, the palm, fingertip candidates at
// the valleys, thumb and index around the web, the other fingers, the wrist.
// A blob that is no hand (an occluder in front, a table edge) is set aside and
// the next nearest one tried.
HandObservation HandDetector::DetectImpl(const DepthInput& in,
                                         const std::optional<IdentityHint>& hint) const {
  Buffers& w = buffers_;
  w.excluded.release();
  w.planes.clear();
  // If no blob is a hand: the nearest one that may be (a palm without fingers
  // this frame), else the nearest blob's result.
  std::optional<HandObservation> nearest, maybe;
  double band_m = options_.band_m;
  int planes = 0;
  for (int attempt = 0; attempt < options_.max_blobs;) {
    HandObservation obs;
    const std::optional<NearestBlob> blob = FindNearestBlob(in, band_m, &obs.features);
    if (!blob || !ExtractHandMask(in, *blob)) {
      obs.rejected = "nothing in the depth range";
      if (!nearest) nearest = obs;
      break;
    }
    const BlobVerdict verdict = DetectInBlob(in, *blob, hint, &obs);
    if (verdict == BlobVerdict::kHand) return obs;
    if (verdict == BlobVerdict::kMaybeHand && !maybe) maybe = obs;
    if (!nearest) nearest = obs;
    if (verdict == BlobVerdict::kNotHand) break;
    // A hand held over a surface is seen once the surface is set aside (the
    // blob too wide for a hand, or a palm whose fingers the surface joins).
    // Up to two planes for a surface (a table's top and front) or a blob the
    // image's border cuts, one for a palm without fingers. A clipped blob
    // that holds no plane is set aside like an occluder.
    if (planes < (verdict == BlobVerdict::kSurface || verdict == BlobVerdict::kClipped ? 2
                  : verdict == BlobVerdict::kMaybeHand                                 ? 1
                                                                                       : 0) &&
        ExcludeSupportPlane(*blob)) {
      ++planes;
      continue;
    }
    if (verdict == BlobVerdict::kSurface) {
      // A hand reaching away from the camera, deeper than the band.
      if (band_m > options_.band_m) break;
      band_m = 2 * options_.band_m;
      continue;
    }
    ExcludeBlob(*blob);
    ++attempt;
  }
  return maybe ? *maybe : *nearest;
}

bool HandDetector::OnSupportPlane(const cv::Vec3f& p) const {
  for (const cv::Vec4f& q : buffers_.planes)
    if (q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] < options_.support_plane_tol_m) return true;
  return false;
}

bool HandDetector::ExcludeSupportPlane(const NearestBlob& blob) const {
  Buffers& w = buffers_;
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
  const cv::Mat2f& rays = projector_.rays();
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
    return sum * 4.0 * step / (camera_.fx * camera_.fy);
  };
  if (area_of(*cloud) < options_.min_support_area_m2) return false;
  // Fitted to the sensor's noise (three sigmas at the blob's median depth, at
  // least support_fit_tol_m): a looser fit tilts towards the noisier far part
  // of a surface seen at a grazing angle, and into a hand held over it.
  std::vector<float> zs(cloud->size());
  for (size_t i = 0; i < zs.size(); ++i) zs[i] = (*cloud)[i].z;
  std::nth_element(zs.begin(), zs.begin() + static_cast<std::ptrdiff_t>(zs.size() / 2), zs.end());
  const double fit_tol =
      std::max(options_.support_fit_tol_m, 3 * KinectDepthSigmaM(zs[zs.size() / 2]));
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
  if (area_of(pcl::PointCloud<pcl::PointXYZ>(*cloud, inliers)) < options_.min_support_area_m2)
    return false;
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
  w.planes.push_back({sign * c[0], sign * c[1], sign * c[2], sign * c[3]});
  return true;
}

void HandDetector::ExcludeBlob(const NearestBlob& blob) const {
  Buffers& w = buffers_;
  if (w.excluded.empty()) w.excluded = cv::Mat1b::zeros(w.labels.size());
  for (int v = 0; v < w.labels.rows; ++v) {
    const int* l = w.labels.ptr<int>(v);
    uchar* x = w.excluded.ptr<uchar>(v);
    for (int u = 0; u < w.labels.cols; ++u)
      if (l[u] == blob.label) x[u] = 255;
  }
}

HandDetector::BlobVerdict HandDetector::DetectInBlob(const DepthInput& in, const NearestBlob& blob,
                                                     const std::optional<IdentityHint>& hint,
                                                     HandObservation* out) const {
  const HandDetectorOptions& o = options_;
  HandObservation& obs = *out;
  HandFeatures& f = obs.features;
  // Not a hand: the next blob may be one.
  // `behind`: the blob may hide part of a hand behind it (something smaller or
  // narrower than a hand in front of it): the next blob is searched. A surface
  // wider than a hand, or a blob with no fingers, is what the scene shows there.
  const auto not_a_hand = [&](const char* why, bool behind = false) {
    obs.rejected = why;
    obs.hand_found = false;
    obs.points.clear();
    obs.identity.reset();
    return behind ? BlobVerdict::kOccluder : BlobVerdict::kNotHand;
  };
  const auto surface = [&](const char* why) {
    not_a_hand(why);
    return BlobVerdict::kSurface;
  };
  // A palm whose fingers cannot be found this frame: a hand unless a blob
  // behind it is a better one.
  const auto rejected = [&](const char* why) {
    obs.rejected = why;
    return BlobVerdict::kMaybeHand;
  };
  const cv::Mat1f& z = in.z;
  const cv::Mat1b& mask = buffers_.mask;
  HandBox(z, mask, blob.roi, &f);
  if (!ContourFeatures(mask, blob.roi, &f, &buffers_.outline)) return not_a_hand("no outline");
  const CutShares cut = CutShare(in, mask, blob);
  if (cut.band > o.max_band_cut_share) return surface("a surface cut by the depth band");
  if (cut.band_or_background > o.max_background_cut_share)
    return surface("a surface the background cuts");
  const double area = HandArea(z, mask, blob.roi);
  if (area < o.min_hand_area_m2) return not_a_hand("smaller than a hand", true);
  if (area > o.max_hand_area_m2) return surface("larger than a hand and forearm");
  obs.hand_found = true;
  FindPalm(mask, mask(blob.roi), blob.roi, &f);
  bool narrow = false;
  const std::optional<Palm> palm = MeasurePalm(z, mask, f, &obs.hand_found, &narrow);
  // Fingers pointing at the camera: no valley between them, the palm behind
  // them edge-on.
  const auto end_on = [&]() {
    return hint && area <= o.max_end_on_area_m2 && EndOnThumbAndIndex(z, mask, blob, *hint, &obs);
  };
  if (!palm) {
    if (end_on()) return BlobVerdict::kHand;
    if (!obs.hand_found) return not_a_hand("no palm-sized region", narrow);
    return rejected("no depth at the palm");
  }
  // A palm the image's border cuts may be any size: the largest circle inside
  // the blob runs out of the image (a head or a shoulder at the image's edge).
  const float R = f.palm_radius_px;
  if (f.palm_pixel.x < R || f.palm_pixel.y < R || f.palm_pixel.x > z.cols - 1 - R ||
      f.palm_pixel.y > z.rows - 1 - R) {
    not_a_hand("palm cut by the image border");
    return BlobVerdict::kClipped;
  }
  obs.points["palm_center"] = PalmCentre(z, mask, blob.roi, f, *palm);
  const Fingertips tips = FingertipCandidates(z, mask, f, *palm);
  if (tips.valleys.empty())
    return end_on() ? BlobVerdict::kHand : rejected("no valley between fingers");
  const WebChoice web = ChooseWeb(tips, hint, palm->px_per_m);
  std::pair<double, double> widths;
  bool index_curled = false;
  if (!AssignThumbAndIndex(z, mask, f, tips, web, palm->window, &obs, &widths, &index_curled))
    return rejected("no depth at a fingertip");
  // Thumb and index must be fingers: at least one of their outlines ends in a
  // finger-wide round cap, and neither in one wider than two fingers (fingers
  // touching at their tips read as one). The sensor widens an outline by about
  // a pixel on either side.
  int finger_wide = 0;
  for (const double cap : {widths.first, widths.second}) {
    if (!std::isfinite(cap)) continue;
    const double width = cap - 2.0 * palm->skin_m[2] / camera_.fx;
    if (width > 2 * o.max_tip_width_m) return not_a_hand("no finger-wide thumb and index");
    finger_wide += width >= o.min_finger_width_m && width <= o.max_tip_width_m;
  }
  if (finger_wide == 0) return not_a_hand("no finger-wide thumb and index");
  for (const char* name : {"thumb_tip", "index_tip"})
    if (cv::norm(obs.points[name].position_m - palm->skin_m) < o.min_tip_reach_m)
      return not_a_hand("fingertips too near the palm centre");
  // The index shorter than the middle finger beside it and pressed to it,
  // its end inside the hull: the valley's side ends on the middle's. Or the
  // index bending towards the camera, its front nearer than its outline's
  // end. (An index located inside the silhouette, curled towards the camera,
  // is where CurledTip put it.)
  const std::optional<PointObservation> middle =
      index_curled ? std::nullopt
                   : UncoverIndex(z, mask, blob, f, tips.valleys[web.valley].bottom, *palm, &obs);
  NameOtherFingers(z, mask, f, tips, web, palm->window, middle, &obs);
  FindWrist(z, mask, blob.roi, f, palm->window, &obs);
  return BlobVerdict::kHand;
}

}  // namespace depthgrasp
