#include "tracking/hand/palm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "tracking/hand/segment.h"

namespace depthgrasp::hand {

namespace {

// What lies this far in front of the palm's plane is not the palm (a finger).
constexpr double kPalmFrontTrimM = 0.012;

}  // namespace

bool PalmOptions::Check(std::string* error) const {
  return OptionCheck("tracking.palm", error)
      .Gt("min_radius_m", min_radius_m, 0.0)
      .That(max_radius_m > min_radius_m, "max_radius_m", max_radius_m, "must be > min_radius_m")
      .Ge("half_thickness_m", half_thickness_m, 0.0)
      .ok();
}

nlohmann::json PalmOptions::ToJson() const {
  return {{"min_radius_m", min_radius_m},
          {"max_radius_m", max_radius_m},
          {"half_thickness_m", half_thickness_m}};
}

bool ContourFeatures(const cv::Mat1b& mask, const cv::Rect& roi, HandFeatures* f,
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

void FindPalm(const cv::Mat1b& mask, const cv::Mat1b& palm, const cv::Rect& roi, HandFeatures* f,
              bool ridge) {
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

double PalmDepth(const cv::Mat1f& z, const cv::Mat1b& mask, const HandFeatures& f) {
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
  // One sort for three ranks: the median, and the disc's ends trimmed by
  // floor(n / 20) each (below), a rank rule of its own that OrderStatistic's
  // rounded one would move by a sample on some discs.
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

std::optional<Palm> MeasurePalm(const PalmOptions& o, const Sensor& s, const cv::Mat1f& z,
                                const cv::Mat1b& mask, const HandFeatures& f, bool* hand_shaped,
                                bool* narrow) {
  const double palm_z = PalmDepth(z, mask, f);
  if (!std::isfinite(palm_z)) return std::nullopt;
  Palm palm;
  palm.px_per_m = s.fx() / palm_z;
  const double palm_radius_m = f.palm_radius_px / palm.px_per_m;
  if (palm_radius_m < o.min_radius_m || palm_radius_m > o.max_radius_m) {
    *hand_shaped = false;  // something in the band, but not shaped like a hand
    *narrow = palm_radius_m < o.min_radius_m;
    return std::nullopt;
  }
  palm.window = s.DepthWindow(palm.px_per_m);
  palm.skin_m = s.BackProject(f.palm_pixel, palm_z);
  return palm;
}

PointObservation PalmCentre(const PalmOptions& o, const Sensor& s, const cv::Mat1f& z,
                            const cv::Mat1b& mask, const cv::Rect& roi, const HandFeatures& f,
                            const Palm& palm, Work& w) {
  const double half = o.half_thickness_m;
  PointObservation out{f.palm_pixel, palm.skin_m + half * cv::normalize(palm.skin_m)};
  // The palm is measured on the band with its shadows filled, before the
  // opening could widen what they cut into it: the mask, and of the filled
  // band what lies within 3 pixels of it (the shadows in it, the strips the
  // opening cut off), not another surface it touches.
  w.band_roi.copyTo(w.palm_band);
  FillShadows(s, z, roi, &w.palm_band);
  cv::dilate(mask(roi), w.near_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  cv::bitwise_and(w.palm_band, w.near_mask, w.palm_band);
  cv::bitwise_or(w.palm_band, mask(roi), w.palm_band);
  // Its circle centred on its ridge (FindPalm).
  HandFeatures filled;
  FindPalm(mask, w.palm_band, roi, &filled, true);
  const auto at = [&](const HandFeatures& c) -> std::optional<PointObservation> {
    const double palm_z = PalmDepth(z, mask, c);
    if (!std::isfinite(palm_z)) return std::nullopt;
    const cv::Vec3d skin = s.BackProject(c.palm_pixel, palm_z);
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

}  // namespace depthgrasp::hand
