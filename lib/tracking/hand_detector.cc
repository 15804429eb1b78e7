// The hand detector: a frame's depth in, thumb and index (and the other
// fingertips, the palm centre and the wrist) out. The stages live in
// tracking/hand/, one a file with its options: segment, support_plane, palm,
// fingertips, identity, wrist; this file holds the detector's own options, its
// entry points and the order in which the stages run on each blob.
#include "tracking/hand_detector.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "tracking/background.h"
#include "tracking/hand/wrist.h"

namespace depthgrasp {

bool HandDetectorOptions::Check(std::string* error) const {
  OptionCheck c("tracking", error);
  c.Nested(segment.Check(error))
      .Nested(c.ok() && support_plane.Check(error))
      .Nested(c.ok() && palm.Check(error))
      .Nested(c.ok() && fingertips.Check(error))
      .Nested(c.ok() && identity.Check(error))
      .Gt("depth_window_m", depth_window_m, 0.0)
      .Gt("min_hand_area_m2", min_hand_area_m2, 0.0)
      .That(max_hand_area_m2 > min_hand_area_m2, "max_hand_area_m2", max_hand_area_m2,
            "must be > min_hand_area_m2")
      .That(max_end_on_area_m2 > min_hand_area_m2, "max_end_on_area_m2", max_end_on_area_m2,
            "must be > min_hand_area_m2")
      .Ge("max_blobs", max_blobs, 1);
  return c.ok();
}

nlohmann::json HandDetectorOptions::ToJson() const {
  return {{"segment", segment.ToJson()},
          {"support_plane", support_plane.ToJson()},
          {"palm", palm.ToJson()},
          {"fingertips", fingertips.ToJson()},
          {"identity", identity.ToJson()},
          {"depth_window_m", depth_window_m},
          {"hand_check",
           {{"min_hand_area_m2", min_hand_area_m2},
            {"max_hand_area_m2", max_hand_area_m2},
            {"max_end_on_area_m2", max_end_on_area_m2},
            {"max_blobs", max_blobs}}}};
}

HandDetector::HandDetector(const PinholeCamera& camera, const HandDetectorOptions& options)
    : sensor_(camera, options.depth_window_m), options_(options) {}

HandObservation HandDetector::Detect(const cv::Mat1f& z,
                                     const std::optional<IdentityHint>& hint) const {
  return DetectImpl({z, nullptr, nullptr}, hint, work_);
}

HandObservation HandDetector::Detect(const cv::Mat1f& z, const cv::Mat1b& foreground,
                                     const std::optional<IdentityHint>& hint) const {
  DG_CHECK(foreground.size() == z.size());
  return DetectImpl({z, nullptr, nullptr, &foreground}, hint, work_);
}

HandObservation HandDetector::Detect(const cv::Mat1w& raw, const DepthTable& table,
                                     const std::optional<IdentityHint>& hint) const {
  work_.z.create(raw.size());
  return DetectImpl({work_.z, &raw, &table}, hint, work_);
}

// The source paper's pipeline, step by step: the nearest blob and its depth
// band, the hand's mask, contour features, the palm, fingertip candidates at
// the valleys, thumb and index around the web, the other fingers, the wrist.
// A blob that is no hand (an occluder in front, a table edge) is set aside and
// the next nearest one tried.
HandObservation HandDetector::DetectImpl(const hand::DepthInput& in,
                                         const std::optional<IdentityHint>& hint,
                                         hand::Work& w) const {
  using namespace hand;
  w.excluded.release();
  w.planes.planes.clear();
  // If no blob is a hand: the nearest one that may be (a palm without fingers
  // this frame), else the nearest blob's result.
  std::optional<HandObservation> nearest, maybe;
  double band_m = options_.segment.band_m;
  int planes = 0;
  for (int attempt = 0; attempt < options_.max_blobs;) {
    HandObservation obs;
    const std::optional<NearestBlob> blob =
        FindNearestBlob(options_.segment, sensor_, in, band_m, w, &obs.features);
    if (!blob || !ExtractHandMask(options_.segment, sensor_, in, *blob, w)) {
      obs.rejected = "nothing in the depth range";
      if (!nearest) nearest = obs;
      break;
    }
    const BlobVerdict verdict = DetectInBlob(in, *blob, hint, w, &obs);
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
        ExcludeSupportPlane(options_.support_plane, sensor_, *blob, w)) {
      ++planes;
      continue;
    }
    if (verdict == BlobVerdict::kSurface) {
      // A hand reaching away from the camera, deeper than the band.
      if (band_m > options_.segment.band_m) break;
      band_m = 2 * options_.segment.band_m;
      continue;
    }
    ExcludeBlob(*blob, w);
    ++attempt;
  }
  return maybe ? *maybe : *nearest;
}

HandDetector::BlobVerdict HandDetector::DetectInBlob(const hand::DepthInput& in,
                                                     const hand::NearestBlob& blob,
                                                     const std::optional<IdentityHint>& hint,
                                                     hand::Work& w, HandObservation* out) const {
  using namespace hand;
  const HandDetectorOptions& o = options_;
  const FingertipOptions& fingers = o.fingertips;
  const Sensor& s = sensor_;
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
  const cv::Mat1b& mask = w.mask;
  HandBox(s, z, mask, blob.roi, &f);
  if (!ContourFeatures(mask, blob.roi, &f, &w.outline)) return not_a_hand("no outline");
  const CutShares cut = CutShare(in, mask, w.outline, blob, fingers.max_cut_step_m);
  if (cut.band > o.segment.max_band_cut_share) return surface("a surface cut by the depth band");
  if (cut.band_or_background > o.segment.max_background_cut_share)
    return surface("a surface the background cuts");
  const double area = HandArea(s, z, mask, blob.roi);
  if (area < o.min_hand_area_m2) return not_a_hand("smaller than a hand", true);
  if (area > o.max_hand_area_m2) return surface("larger than a hand and forearm");
  obs.hand_found = true;
  FindPalm(mask, mask(blob.roi), blob.roi, &f);
  bool narrow = false;
  const std::optional<Palm> palm = MeasurePalm(o.palm, s, z, mask, f, &obs.hand_found, &narrow);
  // Fingers pointing at the camera: no valley between them, the palm behind
  // them edge-on.
  const auto end_on = [&]() {
    return hint && area <= o.max_end_on_area_m2 &&
           EndOnThumbAndIndex(fingers, s, z, mask, blob, *hint, w, &obs);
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
  obs.points["palm_center"] = PalmCentre(o.palm, s, z, mask, blob.roi, f, *palm, w);
  const Fingertips tips = FingertipCandidates(fingers, s, z, mask, w.outline, f, *palm);
  if (tips.valleys.empty())
    return end_on() ? BlobVerdict::kHand : rejected("no valley between fingers");
  const WebChoice web = ChooseWeb(o.identity, fingers, s, z, mask, blob.roi, f, tips, *palm, hint);
  std::pair<double, double> widths;
  bool index_curled = false;
  if (!AssignThumbAndIndex(fingers, s, z, mask, f, tips, web, palm->window, w, &obs, &widths,
                           &index_curled))
    return rejected("no depth at a fingertip");
  // Thumb and index must be fingers: at least one of their outlines ends in a
  // finger-wide round cap, and neither in one wider than two fingers (fingers
  // touching at their tips read as one). A sensor widens an outline by up to
  // a pixel on either side (a Kinect's block matching by about that, one
  // without edge widening not at all): the finger is as wide as its cap, or
  // up to two pixels narrower.
  int finger_wide = 0;
  const double widening_m = 2.0 * palm->skin_m[2] / s.fx();
  for (const double cap : {widths.first, widths.second}) {
    if (!std::isfinite(cap)) continue;
    if (cap - widening_m > 2 * fingers.max_tip_width_m)
      return not_a_hand("no finger-wide thumb and index");
    finger_wide += cap >= fingers.min_finger_width_m && cap - widening_m <= fingers.max_tip_width_m;
  }
  if (finger_wide == 0) return not_a_hand("no finger-wide thumb and index");
  for (const char* name : {"thumb_tip", "index_tip"})
    if (cv::norm(obs.points[name].position_m - palm->skin_m) < fingers.min_tip_reach_m)
      return not_a_hand("fingertips too near the palm centre");
  // The index shorter than the middle finger beside it and pressed to it,
  // its end inside the hull: the valley's side ends on the middle's. Or the
  // index bending towards the camera, its front nearer than its outline's
  // end. (An index located inside the silhouette, curled towards the camera,
  // is where CurledTip put it.)
  const std::optional<PointObservation> middle =
      index_curled ? std::nullopt
                   : UncoverIndex(fingers, s, z, mask, blob, f, tips.valleys[web.valley].bottom,
                                  *palm, w, &obs);
  NameOtherFingers(fingers, s, z, mask, f, tips, web, palm->window, middle, &obs);
  FindWrist(s, z, mask, blob.roi, f, palm->window, &obs);
  return BlobVerdict::kHand;
}

}  // namespace depthgrasp
