#include "tracking/hand/fingertips.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/stats.h"
#include "tracking/circle_fit.h"

namespace depthgrasp::hand {

namespace {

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

// The mask's width (m) 2 cm in from a tip (less, to stay outside the palm's
// circle), across the direction to the palm;
// at most 10 cm is measured (the pixel on the line counted on both sides).
double WidthBehindTip(const cv::Mat1b& mask, cv::Point2f tip, cv::Point2f palm, float palm_radius,
                      double px_per_m) {
  cv::Point2f in = palm - tip;
  const float len = std::max(1e-3f, std::hypot(in.x, in.y));
  in *= 1.0f / len;
  // 2 cm in, or less for a short finger (a thumb held in): not inside the
  // palm, whose width that would be.
  const float behind = std::min(static_cast<float>(0.02 * px_per_m), len - palm_radius);
  const cv::Point2f q = tip + in * std::max(0.0f, behind);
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

bool FingertipOptions::Check(std::string* error) const {
  return OptionCheck("tracking.fingertips", error)
      .Gt("min_defect_depth_m", min_defect_depth_m, 0.0)
      .That(min_notch_depth_m > 0 && min_notch_depth_m <= min_defect_depth_m, "min_notch_depth_m",
            min_notch_depth_m, "must be > 0 and <= min_defect_depth_m")
      .Gt("tip_merge_m", tip_merge_m, 0.0)
      .Gt("max_finger_reach_m", max_finger_reach_m, 0.0)
      .Ge("min_tip_reach_m", min_tip_reach_m, 0.0)
      .Gt("max_finger_width_m", max_finger_width_m, 0.0)
      .Ge("finger_radius_m", finger_radius_m, 0.0)
      .Ge("thumb_radius_m", thumb_radius_m, 0.0)
      .Gt("min_finger_width_m", min_finger_width_m, 0.0)
      .That(max_tip_width_m > min_finger_width_m, "max_tip_width_m", max_tip_width_m,
            "must be > min_finger_width_m")
      .Gt("max_cut_step_m", max_cut_step_m, 0.0)
      .Gt("curl_reach_m", curl_reach_m, 0.0)
      .Gt("curl_edge_step_m", curl_edge_step_m, 0.0)
      .ok();
}

nlohmann::json FingertipOptions::ToJson() const {
  return {
      {"min_defect_depth_m", min_defect_depth_m},
      {"min_notch_depth_m", min_notch_depth_m},
      {"tip_merge_m", tip_merge_m},
      {"max_finger_reach_m", max_finger_reach_m},
      {"min_tip_reach_m", min_tip_reach_m},
      {"max_finger_width_m", max_finger_width_m},
      {"finger_radius_m", finger_radius_m},
      {"thumb_radius_m", thumb_radius_m},
      {"min_finger_width_m", min_finger_width_m},
      {"max_tip_width_m", max_tip_width_m},
      {"max_cut_step_m", max_cut_step_m},
      {"tip",
       "centre of the circle fitted to the finger's round end (the outline within 1.4 radii of "
       "the end, inside the silhouette), depth sampled there, one radius behind the skin; a "
       "finger's end never crosses a notch between closed fingers"},
      {"curl",
       {{"model",
         "a tip whose surface comes more than two finger radii nearer within reach_m of its "
         "outline's end is located inside the silhouette, at the edge stepping back edge_step_m "
         "to the hand, no further than reach_m behind the end"},
        {"reach_m", curl_reach_m},
        {"edge_step_m", curl_edge_step_m}}}};
}

Fingertips FingertipCandidates(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
                               const cv::Mat1b& mask, const std::vector<cv::Point>& outline,
                               const HandFeatures& f, const Palm& palm) {
  const double px_per_m = palm.px_per_m;
  Fingertips out;
  out.outline = &outline;
  std::vector<TipCandidate>& cands = out.candidates;
  const float R = f.palm_radius_px;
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
    if (!std::isfinite(zp) || cv::norm(s.BackProject(p, zp) - palm.skin_m) > o.max_finger_reach_m)
      return -1;
    // A finger: 2 cm in from the tip (or where the palm's circle begins, for a
    // thumb held in), the mask is at most four fingers wide.
    if (WidthBehindTip(mask, p, f.palm_pixel, R, px_per_m) > o.max_finger_width_m) return -1;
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

std::optional<PointObservation> LocateTip(const FingertipOptions& o, const Sensor& s,
                                          const cv::Mat1f& z, const cv::Mat1b& mask,
                                          const HandFeatures& f, const Fingertips& tips,
                                          const TipCandidate& tip, int window, double* width_m) {
  // The end sphere's centre lies one radius inside the silhouette and one
  // radius behind the skin (TipAt).
  const cv::Point2f inward = f.palm_pixel - tip.p;
  const float len = std::max(1e-3f, std::hypot(inward.x, inward.y));
  const double zs0 = SampleDepth(z, mask, tip.p, window, kTipQuantile);
  if (!std::isfinite(zs0)) return std::nullopt;
  const float shift = static_cast<float>(o.finger_radius_m * s.fx() / zs0);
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
  if (tip.outline_index >= 0 && tips.outline)
    if (const auto cap = TipCapAt(*tips.outline, tip.outline_index, shift);
        cap && inside(cap->end.centre)) {
      c = inside(cap->centre) ? cap->centre : cap->end.centre;
      capped = true;
      const bool elongated = StaysFingerWide(mask, tip.p, cap->end.centre, 2 * cap->end.radius);
      if (width_m && elongated) *width_m = 2.0 * cap->end.radius * zs0 / s.fx();
    }
  // A bent finger's end need not face the palm: the step towards the palm can
  // leave the silhouette, or land on the hand behind the finger (more than a
  // finger's width behind the end). Then the centre is that of the end's own
  // surface within two radii of it.
  const double finger_m = 2 * o.finger_radius_m;
  if ((!capped && !inside(c)) || SampleDepth(z, mask, c, window, kTipQuantile) - zs0 > finger_m)
    c = SurfaceCentre(z, mask, tip.p, 2 * shift, zs0 - finger_m / 2, zs0 + finger_m).value_or(c);
  return TipAt(o, s, z, mask, c, window);
}

std::optional<PointObservation> TipAt(const FingertipOptions& o, const Sensor& s,
                                      const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f c,
                                      int window) {
  const double zs = SampleDepth(z, mask, c, window, kTipQuantile);
  if (!std::isfinite(zs)) return std::nullopt;
  const cv::Vec3d skin = s.BackProject(c, zs);
  return PointObservation{c, skin + o.finger_radius_m * cv::normalize(skin)};
}

std::optional<cv::Point2f> CurledTip(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
                                     const cv::Mat1b& mask, cv::Point2f end, cv::Point2f palm,
                                     int window, Work& w) {
  const double z_end = SampleDepth(z, mask, end, window);
  if (!std::isfinite(z_end)) return std::nullopt;
  const double px_per_m = s.fx() / z_end;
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
  std::vector<uchar>& in = w.curl_region;
  in.assign(static_cast<size_t>(box.area()), 0);
  std::vector<cv::Point>& todo = w.curl_todo;
  todo.assign(1, c0);
  in[static_cast<size_t>((c0.y - box.y) * box.width + c0.x - box.x)] = 1;
  std::vector<float>& depths = w.curl_depths;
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
  const float front = OrderStatistic(depths, 0.02);
  if (z_end - front <= 2 * o.finger_radius_m) return std::nullopt;
  // Its tip's edge: where that surface steps back to the hand behind it, more
  // than a finger's radius from the end and towards the palm. Each edge pixel
  // votes for the tip's centre one radius inside, away from the step.
  // The hand behind the tip lies within the curl's reach behind the
  // silhouette's end (at about the palm's depth); a step to anything further
  // is one through the hand, to what lies behind it (the gap between two
  // fingers held side by side, which the mask's closing fills).
  const double hand_back = z_end + o.curl_reach_m;
  std::vector<cv::Point2f>& votes = w.curl_votes;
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
            !mask(q) || !(z(q) - z(p) > o.curl_edge_step_m) || !(z(q) <= hand_back))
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
  if (!best || !(SampleDepth(z, mask, *best, 2, 0.2) - front <= 2 * o.finger_radius_m))
    return std::nullopt;
  return best;
}

void EndOnTips(const FingertipOptions& o, const Sensor& s, const cv::Mat1f& z,
               const cv::Mat1b& mask, const NearestBlob& blob, Work& w, const cv::Rect& search,
               int margin_px) {
  // The depth is read `margin_px` around the search, for the rays from its caps.
  const cv::Rect roi = search.empty()
                           ? blob.roi
                           : cv::Rect(search.x - margin_px, search.y - margin_px,
                                      search.width + 2 * margin_px, search.height + 2 * margin_px) &
                                 blob.roi;
  const cv::Rect caps = search.empty() ? roi : search & roi;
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
      const bool in = mask(v + roi.y, u + roi.x) && d >= blob.near_m && d <= blob.back_m;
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
  const double radius_m = o.finger_radius_m;
  // A finger's radius at the nearest depth: the largest a cap is seen.
  const int r = std::max(1, cvRound(radius_m * s.fx() / nearest));
  cv::erode(zr, zmin, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)),
            cv::Point(-1, -1), 1, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED,
            cv::morphologyDefaultBorderValue());
  constexpr int kRays = 16;
  // Whether the surface steps back, or ends, in every direction; `out`: the
  // directions in which the mask ends.
  const auto steps_back = [&](int u, int v, float z0, int* out) {
    *out = 0;
    const double reach = 2 * radius_m * s.fx() / z0;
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
    const double merge = 1.5 * radius_m * s.fx() / tips[i].z;
    bool near_kept = false;
    for (size_t j = 0; j < kept && !near_kept; ++j) near_kept = Dist(tips[i].p, tips[j].p) < merge;
    if (!near_kept) tips[kept++] = tips[i];
  }
  tips.resize(kept);
  for (EndOnTip& t : tips) t.p_m = s.BackProject(t.p, t.z);
}

}  // namespace depthgrasp::hand
