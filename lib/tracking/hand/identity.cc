#include "tracking/hand/identity.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/check.h"

namespace depthgrasp::hand {

namespace {

// The weights of ScoreWebs' cues, each in [-1, 1] (set on the random hands of
// seeds 1-6, right and left, palm and back first; README, "Hands that are not
// ours").
constexpr double kSidewaysWeight = 1.0, kMostSidewaysWeight = 1.0, kSizeWeight = 1.0,
                 kNearerWeight = 1.0;
// Cosines of the angle to the hand's axis: a thumb this much less distal than a finger is
// clearly the more sideways.
constexpr double kSidewaysScale = 0.3;
// Frames in a row a clear contradiction must last to overrule last frame's identities.
constexpr int kIdentityFrames = 3;

double Clamp1(double x) { return std::clamp(x, -1.0, 1.0); }

// Else (ChooseWeb) last frame's identities kept by one end of a valley that
// stayed where last frame's thumb or index was, while the other moved beyond
// the pair's reach (its candidate slipped along its finger for a frame).
void FollowOneEnd(const FingertipOptions& fingers, const Fingertips& tips, const IdentityHint& hint,
                  double px_per_m, WebChoice* c) {
  const std::vector<TipCandidate>& cands = tips.candidates;
  // An end within half the pair's reach (ChooseWeb) of last frame's thumb or
  // index, and nearer it than half the other end's distance.
  const double reach = 2 * fingers.tip_merge_m * px_per_m;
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

}  // namespace

bool IdentityOptions::Check(std::string* error) const {
  return OptionCheck("tracking.identity", error)
      .Gt("margin_m", margin_m, 0.0)
      .Gt("clear_score", clear_score, 0.0)
      .ok();
}

nlohmann::json IdentityOptions::ToJson() const {
  return {{"model",
           "every reading of the hand (a valley as the web, either end the thumb) scored by "
           "four cues in [-1, 1]: the thumb the more sideways of the pair, the most sideways of "
           "all, the web the largest valley, the thumb nearer the web (margin_m); last frame's "
           "reading kept unless another is clear_score better for a few frames"},
          {"margin_m", margin_m},
          {"clear_score", clear_score}};
}

std::vector<WebHypothesis> ScoreWebs(const IdentityOptions& o, const Sensor& s, const cv::Mat1f& z,
                                     const cv::Mat1b& mask, const cv::Rect& roi,
                                     const HandFeatures& f, const Fingertips& tips,
                                     const Palm& palm) {
  const std::vector<TipCandidate>& cands = tips.candidates;
  const std::vector<Valley>& valleys = tips.valleys;
  const size_t n = cands.size();
  const cv::Point2f c = f.palm_pixel;
  const float R = std::max(1.0f, f.palm_radius_px);
  // The hand's distal axis: from the forearm (the mask's mass beyond the
  // palm, on the side away from the fingers) through the palm centre; else
  // towards the fingers' mean direction.
  cv::Point2f fingers(0, 0);
  for (const TipCandidate& t : cands) {
    const cv::Point2f d = t.p - c;
    fingers += d * (1.0f / std::max(1e-3f, std::hypot(d.x, d.y)));
  }
  cv::Point2f arm(0, 0);
  int arm_n = 0;
  // Every fourth pixel each way: the arm's centroid within a few pixels.
  for (int v = roi.y; v < roi.y + roi.height; v += 4) {
    const uchar* m = mask.ptr<uchar>(v);
    for (int u = roi.x; u < roi.x + roi.width; u += 4) {
      if (!m[u]) continue;
      const cv::Point2f q(static_cast<float>(u) - c.x, static_cast<float>(v) - c.y);
      if (q.dot(q) > 2.25f * R * R && q.dot(fingers) < 0) arm += q, ++arm_n;
    }
  }
  cv::Point2f axis = arm_n > 0 ? -arm : fingers;
  const float axis_len = std::hypot(axis.x, axis.y);
  axis = axis_len > 1e-3f ? axis * (1.0f / axis_len) : cv::Point2f(0, -1);
  // How distal each candidate's direction from the palm centre is: the
  // fingers point along the axis, the thumb out to the side.
  std::vector<double> distal(n);
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2f d = cands[i].p - c;
    distal[i] = d.dot(axis) / std::max(1e-3f, std::hypot(d.x, d.y));
  }
  // Each candidate's and valley bottom's camera-frame point.
  const auto point3 = [&](cv::Point2f p) {
    const double zp = SampleDepth(z, mask, p, palm.window);
    return std::isfinite(zp) ? std::optional<cv::Vec3d>(s.BackProject(p, zp)) : std::nullopt;
  };
  std::vector<std::optional<cv::Vec3d>> tip3(n);
  for (size_t i = 0; i < n; ++i) tip3[i] = point3(cands[i].p);
  std::vector<double> size(valleys.size());
  double largest = 0;
  for (size_t v = 0; v < valleys.size(); ++v) {
    size[v] = valleys[v].depth_m * Dist(cands[static_cast<size_t>(valleys[v].a)].p,
                                        cands[static_cast<size_t>(valleys[v].b)].p);
    largest = std::max(largest, size[v]);
  }
  std::vector<WebHypothesis> out;
  for (size_t v = 0; v < valleys.size(); ++v) {
    const Valley& valley = valleys[v];
    const double sz = largest > 0 ? Clamp1(2 * size[v] / largest - 1) : 0;
    const auto web3 = point3(valley.bottom);
    for (const bool a_is_thumb : {true, false}) {
      const int t = a_is_thumb ? valley.a : valley.b, x = a_is_thumb ? valley.b : valley.a;
      const auto& t3 = tip3[static_cast<size_t>(t)];
      const auto& x3 = tip3[static_cast<size_t>(x)];
      const double nearer =
          web3 && t3 && x3 ? Clamp1((cv::norm(*x3 - *web3) - cv::norm(*t3 - *web3)) / o.margin_m)
                           : 0;
      // The thumb points out more to the side than the index, and than any other finger.
      double rest = 1;
      for (size_t k = 0; k < n; ++k)
        if (static_cast<int>(k) != t) rest = std::min(rest, distal[k]);
      const double sideways = Clamp1(
          (distal[static_cast<size_t>(x)] - distal[static_cast<size_t>(t)]) / kSidewaysScale);
      const double most_sideways = Clamp1((rest - distal[static_cast<size_t>(t)]) / kSidewaysScale);
      out.push_back({v, a_is_thumb,
                     kSidewaysWeight * sideways + kMostSidewaysWeight * most_sideways +
                         kSizeWeight * sz + kNearerWeight * nearer});
    }
  }
  return out;
}

int HandSide(cv::Point2f thumb, cv::Point2f index, cv::Point2f palm) {
  const cv::Point2f dt = thumb - palm, dx = index - palm;
  const double turn = dx.x * dt.y - dx.y * dt.x;
  return turn > 0 ? 1 : turn < 0 ? -1 : 0;
}

WebChoice ChooseWeb(const IdentityOptions& o, const FingertipOptions& fingers, const Sensor& s,
                    const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                    const HandFeatures& f, const Fingertips& tips, const Palm& palm,
                    const std::optional<IdentityHint>& hint) {
  const std::vector<TipCandidate>& cands = tips.candidates;
  const std::vector<Valley>& valleys = tips.valleys;
  const std::vector<WebHypothesis> readings = ScoreWebs(o, s, z, mask, roi, f, tips, palm);
  const auto score_of = [&](size_t valley, bool a_is_thumb) {
    return readings[2 * valley + (a_is_thumb ? 0 : 1)].score;
  };
  // The best reading, and how much better than the best with another thumb or web.
  const auto best_it = std::max_element(
      readings.begin(), readings.end(),
      [](const WebHypothesis& x, const WebHypothesis& y) { return x.score < y.score; });
  const WebHypothesis best = *best_it;
  WebChoice c;
  c.valley = best.valley;
  c.a_is_thumb = best.a_is_thumb;
  const auto margin_over_rest = [&](size_t valley, bool a_is_thumb) {
    double rest = -std::numeric_limits<double>::infinity();
    const Valley& v = valleys[valley];
    const int thumb = a_is_thumb ? v.a : v.b;
    for (const WebHypothesis& r : readings) {
      const Valley& w = valleys[r.valley];
      if ((r.a_is_thumb ? w.a : w.b) != thumb) rest = std::max(rest, r.score);
    }
    return score_of(valley, a_is_thumb) - rest;
  };
  c.borne_out = margin_over_rest(best.valley, best.a_is_thumb) > o.clear_score;
  if (!hint) return c;
  const double px_per_m = palm.px_per_m;
  double best_cost = 4 * fingers.tip_merge_m * px_per_m;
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
  if (!c.hint) FollowOneEnd(fingers, tips, *hint, px_per_m, &c);
  if (!c.hint) {
    c.valley = best.valley;
    return c;
  }
  // Last frame's identities, unless the shape clearly says otherwise: for
  // kIdentityFrames frames in a row, or at once for identities it never bore
  // out or that only one of the valley's ends follows (which says less that
  // this is the same pair).
  const Valley& followed = valleys[c.valley];
  const int followed_thumb = c.hinted_a_is_thumb ? followed.a : followed.b;
  const int best_thumb = best.a_is_thumb ? valleys[best.valley].a : valleys[best.valley].b;
  const bool contradicts = best_thumb != followed_thumb &&
                           best.score - score_of(c.valley, c.hinted_a_is_thumb) > o.clear_score;
  c.borne_out = hint->borne_out || margin_over_rest(c.valley, c.hinted_a_is_thumb) > o.clear_score;
  c.a_is_thumb = c.hinted_a_is_thumb;
  if (contradicts) {
    c.contradicted = hint->borne_out && !c.one_end ? hint->contradicted + 1 : kIdentityFrames;
    if (c.contradicted >= kIdentityFrames) {
      c.valley = best.valley;
      c.a_is_thumb = best.a_is_thumb;
      c.contradicted = 0;
      c.borne_out = true;
    }
  }
  return c;
}

bool AssignThumbAndIndex(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                         const cv::Mat1b& mask, const HandFeatures& f, const Fingertips& tips,
                         const WebChoice& web, int window, Work& w, HandObservation* obs,
                         std::pair<double, double>* widths, bool* index_curled) {
  const Valley& valley = tips.valleys[web.valley];
  double wa = NAN, wb = NAN;
  const auto a3 = LocateTip(fingers, s, z, mask, f, tips,
                            tips.candidates[static_cast<size_t>(valley.a)], window, &wa);
  const auto b3 = LocateTip(fingers, s, z, mask, f, tips,
                            tips.candidates[static_cast<size_t>(valley.b)], window, &wb);
  if (!a3 || !b3) return false;
  *widths = {wa, wb};
  const bool a_is_thumb = web.a_is_thumb;
  const int contradicted = web.contradicted;
  const bool borne_out = web.borne_out;
  // Named by the silhouette's ends; then a finger curled towards the camera
  // is located at its tip.
  const auto uncurled = [&](const PointObservation& p, bool* curled) {
    if (const auto c = CurledTip(fingers, s, z, mask, p.pixel, f.palm_pixel, window, w))
      if (const auto t = TipAt(fingers, s, z, mask, *c, window)) {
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
  thumb += (fingers.thumb_radius_m - fingers.finger_radius_m) * cv::normalize(thumb);
  obs->identity = a_is_thumb ? IdentityHint{pa, pb, contradicted, borne_out, thumb[2]}
                             : IdentityHint{pb, pa, contradicted, borne_out, thumb[2]};
  return true;
}

bool EndOnThumbAndIndex(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                        const cv::Mat1b& mask, const NearestBlob& blob, const IdentityHint& hint,
                        Work& w, HandObservation* obs) {
  EndOnTips(fingers, s, z, mask, blob, w);
  const std::vector<EndOnTip>& tips = w.end_on;
  // The thumb: the tip nearest last frame's, within the reach ChooseWeb allows
  // a hinted tip, in the image and in depth.
  const double reach_m = 2 * fingers.tip_merge_m;
  std::optional<size_t> thumb;
  double best = std::numeric_limits<double>::infinity();
  for (size_t t = 0; t < tips.size(); ++t) {
    const double d = Dist(tips[t].p, hint.thumb);
    if (d < best && d < reach_m * s.fx() / tips[t].z &&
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
    double apart = 2 * fingers.max_tip_width_m;
    const cv::Vec3d last = s.BackProject(hint.thumb, hint.thumb_depth_m);
    for (size_t t = 0; t < tips.size(); ++t) {
      if (cv::norm(tips[t].p_m - last) > fingers.max_finger_reach_m) continue;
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
  best = fingers.max_finger_reach_m;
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
  if (hinted && Dist(tips[*index].p, hint.index) > fingers.tip_merge_m * s.fx() / tips[*index].z)
    return false;
  const int window = s.DepthWindow(s.fx() / tips[*thumb].z);
  const auto t3 = TipAt(fingers, s, z, mask, tips[*thumb].p, window),
             i3 = TipAt(fingers, s, z, mask, tips[*index].p, window);
  if (!t3 || !i3) return false;
  obs->points["thumb_tip"] = *t3;
  obs->points["index_tip"] = *i3;
  cv::Vec3d& t = obs->points["thumb_tip"].position_m;
  t += (fingers.thumb_radius_m - fingers.finger_radius_m) * cv::normalize(t);
  obs->identity =
      IdentityHint{tips[*thumb].p, tips[*index].p, hint.contradicted, hint.borne_out, t[2]};
  obs->hand_found = true;
  obs->rejected.clear();
  return true;
}

std::optional<PointObservation> UncoverIndex(const FingertipOptions& fingers, const Sensor& s,
                                             const cv::Mat1f& z, const cv::Mat1b& mask,
                                             const NearestBlob& blob, const HandFeatures& f,
                                             cv::Point2f web, const Palm& palm, Work& w,
                                             HandObservation* obs) {
  const IdentityHint& ends = *obs->identity;
  const double px_per_m = palm.px_per_m;
  const double merge_px = fingers.tip_merge_m * px_per_m;
  const double finger_px = 2 * fingers.finger_radius_m * px_per_m;
  // Only within two fingers' widths of the index's end; the depth a finger's
  // width (twice that, the finger nearer than the palm) further for the rays.
  const int reach = cvCeil(2 * finger_px);
  EndOnTips(fingers, s, z, mask, blob, w,
            cv::Rect(cvFloor(ends.index.x) - reach, cvFloor(ends.index.y) - reach, 2 * reach + 2,
                     2 * reach + 2),
            cvCeil(2 * finger_px) + 3);
  // The index's end's finger, from the palm centre.
  const cv::Point2f along = ends.index - f.palm_pixel;
  const double along_len = std::max(1e-3, static_cast<double>(std::hypot(along.x, along.y)));
  const double z_end = SampleDepth(z, mask, ends.index, palm.window);
  std::optional<cv::Point2f> best;
  double best_d = std::numeric_limits<double>::infinity();
  for (const EndOnTip& t : w.end_on) {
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
    const bool in_front = t.z < z_end - fingers.finger_radius_m;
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
  const std::optional<PointObservation> tip = TipAt(fingers, s, z, mask, *best, palm.window);
  if (!tip) return std::nullopt;
  // The valley's end is the middle finger's.
  const PointObservation middle = obs->points["index_tip"];
  obs->points["index_tip"] = *tip;
  obs->identity->index = *best;
  return middle;
}

void NameOtherFingers(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                      const cv::Mat1b& mask, const HandFeatures& f, const Fingertips& tips,
                      const WebChoice& web, int window,
                      const std::optional<PointObservation>& middle, HandObservation* obs) {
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
    if (const auto p = LocateTip(fingers, s, z, mask, f, tips, rest[i].second, window, nullptr))
      obs->points[others[named]] = *p;
}

}  // namespace depthgrasp::hand
