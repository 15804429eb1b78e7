#include "tracking/hand/segment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "tracking/background.h"

namespace depthgrasp::hand {

namespace {

// A row's run without depth between two of the band's pixels is the hand's
// when no wider than this many times the shadow their depths cast, plus the
// sensor's dropouts along an edge (this many pixels).
constexpr double kShadowSlack = 1.5;
constexpr double kShadowEdgePx = 3.0;

// w.zh, the depth at half resolution, and w.valid, its pixels within
// near_m..far_m that are neither in w.excluded nor on a plane set aside.
void HalfResolutionValid(const SegmentOptions& o, const Sensor& s, const DepthInput& in, Work& w) {
  const cv::Mat1f& z = in.z;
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
    if (!w.planes.planes.empty()) {
      const cv::Vec2f* ray = s.rays().ptr<cv::Vec2f>(2 * v);
      for (int u = 0; u < zh.cols; ++u)
        if (m[u] && w.planes.Holds({ray[2 * u][0] * h[u], ray[2 * u][1] * h[u], h[u]})) m[u] = 0;
    }
  }
}

}  // namespace

bool SegmentOptions::Check(std::string* error) const {
  return OptionCheck("tracking.segment", error)
      .Gt("near_m", near_m, 0.0)
      .That(far_m > near_m, "far_m", far_m, "must be > near_m")
      .Gt("band_m", band_m, 0.0)
      .Ge("min_blob_px", min_blob_px, 1)
      .Ge("morphology_px", morphology_px, 0)
      .Gt("max_band_cut_share", max_band_cut_share, 0.0)
      .Gt("max_background_cut_share", max_background_cut_share, 0.0)
      .ok();
}

nlohmann::json SegmentOptions::ToJson() const {
  return {{"near_m", near_m},
          {"far_m", far_m},
          {"band_m", band_m},
          {"min_blob_px", min_blob_px},
          {"morphology_px", morphology_px},
          {"max_band_cut_share", max_band_cut_share},
          {"max_background_cut_share", max_background_cut_share}};
}

std::optional<NearestBlob> FindNearestBlob(const SegmentOptions& o, const Sensor& s,
                                           const DepthInput& in, double band_m, Work& w,
                                           HandFeatures* f) {
  const cv::Mat1f& z = in.z;
  // Half resolution (a hand is still hundreds of pixels there): valid depth
  // within the limits, speckle removed, the front of the nearest significant
  // blob, its band and the component holding most of the nearest surface.
  HalfResolutionValid(o, s, in, w);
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
  return NearestBlob{best, o.near_m, back, roi};
}

bool ExtractHandMask(const SegmentOptions& o, const Sensor& s, const DepthInput& in,
                     const NearestBlob& blob, Work& w) {
  const cv::Mat1f& z = in.z;
  const cv::Rect& roi = blob.roi;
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
    if (!w.planes.planes.empty()) {
      const cv::Vec2f* ray = s.rays().ptr<cv::Vec2f>(roi.y + v) + roi.x;
      for (int u = 0; u < roi.width; ++u)
        if (m[u] && w.planes.Holds({ray[u][0] * zr[u], ray[u][1] * zr[u], zr[u]})) m[u] = 0;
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

void FillShadows(const Sensor& s, const cv::Mat1f& z, const cv::Rect& roi, cv::Mat1b* band) {
  const double shadow_px_per_inverse_m = s.fx() * kKinectBaselineM;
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

CutShares CutShare(const DepthInput& in, const cv::Mat1b& mask,
                   const std::vector<cv::Point>& outline, const NearestBlob& blob, double step_m) {
  // Outline pixels with a neighbour outside the mask where the surface goes
  // on: just beyond the band's far end (the blob ends because the band does),
  // or background at the outline's own depth (because the foreground does).
  const cv::Mat1f& z = in.z;
  if (outline.empty()) return {};
  const float lo = static_cast<float>(blob.back_m - 0.01),
              hi = static_cast<float>(blob.back_m + 0.03);
  const float step = static_cast<float>(step_m);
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

double HandArea(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi) {
  // Each pixel's footprint at depth z is (z / fx)(z / fy); every second pixel
  // in both directions stands for four.
  double sum = 0;
  for (int v = roi.y; v < roi.y + roi.height; v += 2) {
    const uchar* m = mask.ptr<uchar>(v);
    const float* zr = z.ptr<float>(v);
    for (int u = roi.x; u < roi.x + roi.width; u += 2)
      if (m[u] && std::isfinite(zr[u])) sum += static_cast<double>(zr[u]) * zr[u];
  }
  return 4.0 * sum / (s.fx() * s.fy());
}

void HandBox(const Sensor& s, const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
             HandFeatures* f) {
  // Every second pixel is plenty.
  cv::Vec3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
  const cv::Mat2f& rays = s.rays();
  for (int v = roi.y; v < roi.y + roi.height; v += 2)
    for (int u = roi.x; u < roi.x + roi.width; u += 2) {
      if (!mask(v, u) || !std::isfinite(z(v, u))) continue;
      const cv::Vec3d p(rays(v, u)[0] * z(v, u), rays(v, u)[1] * z(v, u), z(v, u));
      for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
    }
  f->box_min_m = lo;
  f->box_max_m = hi;
}

void ExcludeBlob(const NearestBlob& blob, Work& w) {
  if (w.excluded.empty()) w.excluded = cv::Mat1b::zeros(w.labels.size());
  for (int v = 0; v < w.labels.rows; ++v) {
    const int* l = w.labels.ptr<int>(v);
    uchar* x = w.excluded.ptr<uchar>(v);
    for (int u = 0; u < w.labels.cols; ++u)
      if (l[u] == blob.label) x[u] = 255;
  }
}

}  // namespace depthgrasp::hand
