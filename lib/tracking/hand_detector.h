// The source paper's heuristic hand detector, per frame, without memory: the
// hand is the nearest significant blob; its band of depth is segmented and
// cleaned, then contour, convex hull and convexity defects give the fingertips,
// the distance transform the palm centre, and the wrist line the wrist points.
// 3D points follow the ground truth's definitions (datasets/README.md).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/back_projector.h"
#include "tracking/observation.h"

namespace depthgrasp {

struct HandDetectorOptions {
  double near_m = 0.45;               // nothing nearer is considered
  double far_m = 1.6;                 // nothing further is considered
  double band_m = 0.15;               // depth kept behind the nearest blob's front
  int min_blob_px = 300;              // smaller blobs are noise, not a hand
  int morphology_px = 2;              // opening radius that removes speckle
  double min_defect_depth_m = 0.018;  // valleys between fingers at least this deep
  double tip_merge_m = 0.015;         // candidate tips closer than this are one
  double min_notch_depth_m = 0.0045;  // a shallower valley's bottom that ends a finger's end
  double identity_margin_m = 0.02;    // the thumb this much nearer the web than the index
                                      // (3D) is all one cue of the identity can say
  // A reading of the hand this much better than the one last frame's
  // identities follow (in units of one cue's full say; ScoreWebs) overrules
  // them, in time.
  double identity_clear_score = 0.6;
  double max_finger_reach_m = 0.17;  // fingertips lie within this of the palm centre (3D)
  double max_finger_width_m =
      0.08;  // a tip candidate must be a protrusion at most four fingers wide
  double min_palm_radius_m = 0.02;       // the blob's largest inscribed circle must fit a palm:
  double max_palm_radius_m = 0.07;       // a table, a body or a wall is wider
  double finger_radius_m = 0.009;        // skin to the finger's axis (tips are reported there)
  double thumb_radius_m = 0.010;         // the same for the thumb (an adult's is ~2 cm wide)
  double palm_half_thickness_m = 0.015;  // skin to the palm's mid-plane
  double depth_window_m = 0.012;         // side of the window depth is sampled in
  // What makes a blob a hand, in metric units (else the frame is no_hand and
  // the next nearest blob is tried, up to max_blobs):
  double min_hand_area_m2 = 0.002;  // its surface seen at its depth: a hand end-on (20-35 cm^2) ...
  double max_hand_area_m2 = 0.08;   // ... up to a hand and its forearm in the band
  double max_end_on_area_m2 = 0.02;   // fingers seen end-on (no valley, or the palm edge-on)
                                      // are a hand's only if the blob is no larger than a
                                      // hand seen face-on
  double min_finger_width_m = 0.010;  // thumb or index at its end (the cap's width)
  double max_tip_width_m = 0.025;
  double curl_reach_m = 0.05;       // a curled finger's tip within this of its silhouette's end
  double curl_edge_step_m = 0.025;  // ... where its surface steps back this much to the hand
  double max_cut_step_m =
      0.025;  // a fingertip's end steps back more than this to what is beyond it
  double min_tip_reach_m = 0.035;  // a fingertip is at least this far from the palm centre (3D)
  // Of the outline, the share that ends where the band does (a surface's
  // slice): a forearm leaving the band is 7 cm of a hand's 30 cm (a fist) to
  // 70 cm (fingers spread), a fifth at most.
  double max_band_cut_share = 0.25;
  // With a learned background, the share that ends where the band does or
  // where the foreground does on a surface the background holds at the
  // outline's depth (a body that moved only partly). A hand that moved beside
  // a still forearm, or whose forearm moved only partly, borders its learned
  // self along one side of the forearm at most: 20-25 cm of 50-90 cm.
  double max_background_cut_share = 0.4;
  int max_blobs = 3;
  // A blob too wide for a hand, or cut by the band, may be a surface a hand
  // is held over (a table, a wall): the plane that holds most of it is fitted
  // (RANSAC) and everything on it, to this distance in front, or behind it is
  // set aside before the search goes on (up to two planes: a table's top and
  // its front). One that is no plane may be a hand and forearm reaching away
  // from the camera, deeper than the band: it is searched again in a band
  // twice as deep.
  double support_plane_tol_m = 0.01;
  double support_fit_tol_m = 0.004;   // the plane's fit: inliers within this (or 3 noise sigmas)
  double min_support_area_m2 = 0.04;  // the plane's surface in the blob: over a hand and forearm

  bool Check(std::string* error) const;
};

// The side of the index the thumb lies on, seen from the palm centre in the
// image: +1 when the thumb is clockwise of the index on the screen (a right
// hand palm to the camera, or a left hand's back), -1 the other way, 0 on
// the line.
int HandSide(cv::Point2f thumb, cv::Point2f index, cv::Point2f palm);

class HandDetector {
 public:
  HandDetector(const PinholeCamera& camera, const HandDetectorOptions& options);
  // Detection reuses working images held by the detector: one detector per thread.
  // `z_m`: metric depth (NaN = none).
  HandObservation Detect(const cv::Mat1f& z_m,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  // The same with a learned background: only `foreground` (255, z_m's size)
  // can be a hand, and the whole of z_m is what lies around it. Where the
  // hand's outline meets a surface the background holds at its own depth, the
  // blob ends because the foreground does, not the surface (a still forearm
  // beside a moving part, a body part that moved only partly): that is no
  // fingertip, and counts with the band's cut towards a surface's slice.
  HandObservation Detect(const cv::Mat1f& z_m, const cv::Mat1b& foreground,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  // The same from 11-bit raw codes through `table`, converting only the pixels it
  // looks at (every second pixel, then the hand's region).
  HandObservation Detect(const cv::Mat1w& raw, const DepthTable& table,
                         const std::optional<IdentityHint>& hint = std::nullopt) const;
  // Robust depth near `pixel`: a quantile (the median by default) of the mask's
  // depths in a window, grown when it holds too few (NaN if none).
  static double SampleDepth(const cv::Mat1f& z_m, const cv::Mat1b& mask, cv::Point2f pixel,
                            int half_window, double quantile = 0.5);
  // The palm's surface depth at its inscribed circle's centre (f.palm_pixel,
  // f.palm_radius_px): the plane fitted to the mask's depths in the circle,
  // what lies in front of it (fingers) left out; NaN if there are none.
  static double PalmDepth(const cv::Mat1f& z_m, const cv::Mat1b& mask, const HandFeatures& f);
  const HandDetectorOptions& options() const { return options_; }

 private:
  // The detector's steps, in order; each reads the working images it is given.
  struct DepthInput;
  struct NearestBlob {
    int label;      // in the half-resolution labels
    double back_m;  // far end of the depth band
    cv::Rect roi;   // the blob's box at full resolution, with a margin
  };
  struct Palm {
    double px_per_m = 0;  // image scale at the palm's depth
    int window = 1;       // half side of depth sampling windows, pixels
    cv::Vec3d skin_m;     // the palm's front surface
  };
  struct TipCandidate {
    cv::Point2f p;
    double valley = 0;       // deepest adjacent valley, metres
    int outline_index = -1;  // the finger's end on the outline (-1: not on it)
  };
  struct Valley {
    int a, b;  // the candidates at its two ends
    double depth_m;
    cv::Point2f bottom;
  };
  struct EndOnTip {
    cv::Point2f p;      // the cap's front
    float z;            // its depth (smoothed)
    int open_rays = 0;  // of 16 directions, those in which the mask ends
    cv::Vec3d p_m;      // the front in the camera frame
  };
  // One frame's working memory. Each stage is given it in its signature:
  // `Work&` where it writes it, `const Work&` where it reads what an earlier
  // stage wrote. The detector holds one so that its images are allocated once
  // (fresh 300 KB buffers every frame cost page faults).
  struct Work {
    cv::Mat1f z;  // metric depth of the raw path, valid in the hand's region only
    // HalfResolutionValid: the depth at half resolution, and its pixels within
    // near_m..far_m that are neither excluded nor on a plane set aside.
    cv::Mat1f zh;
    cv::Mat1b valid;
    cv::Mat1b band;      // FindNearestBlob: the nearest blob's band, half resolution
    cv::Mat labels;      // ... and its components (the blob's label is NearestBlob::label)
    cv::Mat1b excluded;  // half resolution: blobs already found not to be a hand
    // Planes set aside (n . p + d, n towards the camera): a point with
    // n . p + d < support_plane_tol_m is on or behind one.
    std::vector<cv::Vec4f> planes;
    // ExtractHandMask: the hand's full-resolution mask, non-zero in mask_roi
    // only; the band in that ROI before the opening (ROI-sized); the
    // components the mask was chosen from.
    cv::Mat1b mask;
    cv::Rect mask_roi;
    cv::Mat1b band_roi;
    cv::Mat sub_labels;
    std::vector<cv::Point> outline;  // the hand's contour, every pixel (ContourFeatures)
    cv::Mat1b palm_band;  // PalmCentre's: the mask with its band's shadows near it filled
    cv::Mat1b near_mask;  // and the mask dilated
    // EndOnTips, frame-sized: the mask's smoothed depth, its weight (the
    // share of the 5x5 window in the mask) and the depth's minimum nearby.
    cv::Mat1f end_on_z, end_on_weight, end_on_min;
    std::vector<EndOnTip> end_on;  // EndOnTips' result
    // CurledTip's scratch.
    std::vector<uchar> curl_region;
    std::vector<cv::Point> curl_todo;
    std::vector<float> curl_depths;
    std::vector<cv::Point2f> curl_votes;
  };
  struct Fingertips {
    std::vector<TipCandidate> candidates;
    std::vector<Valley> valleys;
    // The outline the candidates' outline_index counts along (Work::outline).
    const std::vector<cv::Point>* outline = nullptr;
  };
  // One reading of the hand: valley `valley` is the web between thumb and
  // index, its end a (else b) the thumb; `score`, the hand's shape's support
  // for it (ScoreWebs).
  struct WebHypothesis {
    size_t valley = 0;
    bool a_is_thumb = true;
    double score = 0;
  };
  // The valley between thumb and index and which of its ends is the thumb:
  // last frame's identities where they are followed, unless the shape has
  // clearly said otherwise for a few frames.
  struct WebChoice {
    size_t valley = 0;
    bool a_is_thumb = true;
    const IdentityHint* hint = nullptr;  // last frame's identities it follows, if any
    bool hinted_a_is_thumb = false;      // what they say, with a hint
    bool one_end = false;                // followed by one of the valley's ends alone
    int contradicted = 0;                // as IdentityHint's, for this frame
    bool borne_out = false;
  };
  HandObservation DetectImpl(const DepthInput& in, const std::optional<IdentityHint>& hint,
                             Work& w) const;
  // The steps on one blob: a hand with thumb and index; a palm whose fingers
  // were not found; something in front that may hide a hand; or no hand
  // (obs->rejected says why). The next nearest blob is tried after the middle two.
  // kSurface: no hand, and wider than one or cut by the band (a surface it may be held over).
  // kClipped: no hand, its palm cut by the image's border (a surface a hand
  // may be held over, or something at the image's edge in front of one).
  enum class BlobVerdict { kHand, kMaybeHand, kOccluder, kSurface, kClipped, kNotHand };
  BlobVerdict DetectInBlob(const DepthInput& in, const NearestBlob& blob,
                           const std::optional<IdentityHint>& hint, Work& w,
                           HandObservation* obs) const;
  // w.zh, the depth at half resolution, and w.valid, its pixels within
  // near_m..far_m that are neither in w.excluded nor on a plane set aside.
  void HalfResolutionValid(const DepthInput& in, Work& w) const;
  // The nearest significant blob at half resolution and its depth band, among
  // pixels not in w.excluded (w.band, w.labels).
  std::optional<NearestBlob> FindNearestBlob(const DepthInput& in, double band_m, Work& w,
                                             HandFeatures* f) const;
  // Sets a blob that is no hand aside for the next search (w.excluded).
  static void ExcludeBlob(const NearestBlob& blob, Work& w);
  // Fits the plane holding most of a blob (its half-resolution pixels) and sets
  // it, with what lies behind it, aside for the next search (w.planes);
  // false when no plane holds min_support_area_m2 of the blob.
  bool ExcludeSupportPlane(const NearestBlob& blob, Work& w) const;
  // Whether camera-frame point p lies on or behind one of `planes` (Work::planes).
  bool OnSupportPlane(const cv::Vec3f& p, const std::vector<cv::Vec4f>& planes) const;
  // The shares of the hand's outline where the surface
  // goes on: beyond the band's far end; that or (with a background) into the
  // background at the outline's own depth.
  struct CutShares {
    double band = 0, band_or_background = 0;
  };
  CutShares CutShare(const DepthInput& in, const cv::Mat1b& mask,
                     const std::vector<cv::Point>& outline, const NearestBlob& blob) const;
  // The mask's surface at its depth (m^2), from every second pixel.
  double HandArea(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi) const;
  // The hand's full-resolution mask (w.mask, w.band_roi) inside the blob's
  // box, from the blob's components (w.labels).
  bool ExtractHandMask(const DepthInput& in, const NearestBlob& blob, Work& w) const;
  // Fills in `band` (the band's pixels in `roi`) the runs of a row without
  // depth that are shadows the hand casts on itself, or dropouts. The
  // projector sits kKinectBaselineM beside the camera along a row, so a nearer
  // surface hides the pattern from fx b |1/z_a - 1/z_b| pixels of the one
  // behind it. A finger curled in front of the palm shadows a strip of the
  // palm; where the strip reaches the palm's side, it and the opening after it
  // cut a notch into the silhouette, and the palm's inscribed circle shrinks
  // and jumps. A gap between spread fingers is no shadow: both its sides are
  // at the fingers' depth.
  void FillShadows(const cv::Mat1f& z, const cv::Rect& roi, cv::Mat1b* band) const;
  void HandBox(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
               HandFeatures* f) const;
  // Contour, hull, convexity defects and enclosing shapes; false for no usable contour.
  // `outline`: the largest contour, every pixel.
  static bool ContourFeatures(const cv::Mat1b& mask, const cv::Rect& roi, HandFeatures* f,
                              std::vector<cv::Point>* outline);
  // The centre and radius of the largest inscribed circle of `palm` (ROI-sized:
  // the mask in `roi`, or its band with the shadows filled) centred in `mask`.
  // `ridge`: the exact distance, and the centre in the middle of the ridge of
  // centres whose circles are within half a pixel as large (PalmCentre).
  static void FindPalm(const cv::Mat1b& mask, const cv::Mat1b& palm, const cv::Rect& roi,
                       HandFeatures* f, bool ridge = false);
  // The palm centre reported: the inscribed circle of the hand's band with
  // its shadows filled (FillShadows), where the mask's circle (f, palm: what
  // the hand's shape is judged by) was cut short by them; either centred on
  // the middle of its ridge (FindPalm).
  // Reads w.band_roi; its working images are w.palm_band and w.near_mask.
  PointObservation PalmCentre(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                              const HandFeatures& f, const Palm& palm, Work& w) const;
  // The palm's depth and scale; none without depth there, and `hand_shaped`
  // false when its size is not a palm's (`narrow`: smaller).
  std::optional<Palm> MeasurePalm(const cv::Mat1f& z, const cv::Mat1b& mask, const HandFeatures& f,
                                  bool* hand_shaped, bool* narrow) const;
  // Fingertip candidates: the ends of the valleys between fingers, found
  // along the hand's `outline` (every pixel; kept by reference in the result).
  Fingertips FingertipCandidates(const cv::Mat1f& z, const cv::Mat1b& mask,
                                 const std::vector<cv::Point>& outline, const HandFeatures& f,
                                 const Palm& palm) const;
  // Every reading of the hand, scored from its shape as a whole, by evidence
  // that holds for a left or a right hand, palm or back to the camera, and
  // for mirrored images: the thumb points out to the side of the hand's axis
  // (forearm to palm centre) more than the index, and more than any other
  // finger; the web is the largest valley (deep and wide: gaps between spread
  // fingers are deep but narrow); and the thumb's tip is nearer the web than
  // the index's (the index rises from a knuckle 4-5 cm beyond it).
  // `roi`: where the mask may be non-zero.
  std::vector<WebHypothesis> ScoreWebs(const cv::Mat1f& z, const cv::Mat1b& mask,
                                       const cv::Rect& roi, const HandFeatures& f,
                                       const Fingertips& tips, const Palm& palm) const;
  // The best reading; with last frame's identities, theirs where the valley
  // they followed (when a pinch closes, the web shrinks below the valley
  // beside the curled fingers) unless the shape has clearly said otherwise for
  // a few frames.
  WebChoice ChooseWeb(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                      const HandFeatures& f, const Fingertips& tips, const Palm& palm,
                      const std::optional<IdentityHint>& hint) const;
  // Else last frame's identities kept by one end of a valley that stayed
  // where last frame's thumb or index was, while the other moved beyond the
  // pair's reach (its candidate slipped along its finger for a frame).
  void FollowOneEnd(const Fingertips& tips, const IdentityHint& hint, double px_per_m,
                    WebChoice* c) const;
  // A tip's 3D point (one finger radius behind the skin) and the pixel it is sampled at.
  // `width_m`, if given: the finger's width at its end, NaN when its outline
  // has no round cap there or no finger behind the cap (a wedge widening at
  // once, as a table's corner does).
  std::optional<PointObservation> LocateTip(const cv::Mat1f& z, const cv::Mat1b& mask,
                                            const HandFeatures& f, const Fingertips& tips,
                                            const TipCandidate& tip, int window,
                                            double* width_m) const;
  // The tip whose end sphere's centre is seen at pixel `c`.
  std::optional<PointObservation> TipAt(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f c,
                                        int window) const;
  // A finger curled towards the camera: its silhouette ends on a bent joint
  // (`end`; depth sampled in `window`) and its tip lies inside the silhouette,
  // in front of the hand. The tip's centre from the edge where it steps back
  // to the hand, or nothing when the finger is not curled.
  std::optional<cv::Point2f> CurledTip(const cv::Mat1f& z, const cv::Mat1b& mask, cv::Point2f end,
                                       cv::Point2f palm, int window, Work& w) const;
  // `index_curled`: the index was located inside the silhouette (CurledTip).
  bool AssignThumbAndIndex(const cv::Mat1f& z, const cv::Mat1b& mask, const HandFeatures& f,
                           const Fingertips& tips, const WebChoice& web, int window, Work& w,
                           HandObservation* obs, std::pair<double, double>* widths,
                           bool* index_curled) const;
  // Fingertips seen end-on, a finger pointing at the camera, whose outline
  // shows no valley (or whose palm, edge-on, no palm-sized region): the fronts
  // of finger-sized caps in the mask. Each is the nearest point within a
  // finger's radius, and from it the surface steps back by half a radius, or
  // ends, within two radii in every direction. Nearest first, one per cap.
  // `search`: only caps there (empty: the blob's box), the depth read
  // `margin_px` around it. The caps land in w.end_on.
  void EndOnTips(const cv::Mat1f& z, const cv::Mat1b& mask, const NearestBlob& blob, Work& w,
                 const cv::Rect& search = cv::Rect(), int margin_px = 0) const;
  // Thumb and index among the end-on tips: the thumb the tip nearest last
  // frame's (within 3 cm, in the image and in depth), else the one standing
  // more than two fingers' widths apart from the others; the index the tip
  // nearest the thumb, and within a tip's merge distance of last frame's
  // index where the thumb was last frame's.
  bool EndOnThumbAndIndex(const cv::Mat1f& z, const cv::Mat1b& mask, const NearestBlob& blob,
                          const IdentityHint& hint, Work& w, HandObservation* obs) const;
  // An index shorter than the middle finger and pressed to it, or bending
  // towards the camera: the end-on tip nearest the index's end (the valley's,
  // obs->identity->index) that is another finger's (beside the line from the
  // palm centre to that end) or that finger's front (a finger's radius nearer
  // than the end), between that end and the thumb's, and nearer the web than
  // that end. If there is one it becomes the index, and what the valley's end
  // gave is returned: the middle finger's tip.
  std::optional<PointObservation> UncoverIndex(const cv::Mat1f& z, const cv::Mat1b& mask,
                                               const NearestBlob& blob, const HandFeatures& f,
                                               cv::Point2f web, const Palm& palm, Work& w,
                                               HandObservation* obs) const;
  // Middle, ring and pinky from the candidates beyond the index, or from
  // `middle` on (the valley's end an index hidden beside it left).
  void NameOtherFingers(const cv::Mat1f& z, const cv::Mat1b& mask, const HandFeatures& f,
                        const Fingertips& tips, const WebChoice& web, int window,
                        const std::optional<PointObservation>& middle, HandObservation* obs) const;
  void FindWrist(const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                 const HandFeatures& f, int window, HandObservation* obs) const;
  cv::Vec3d BackProject(cv::Point2f pixel, double z) const;
  // Half side of the depth sampling window at an image scale (pixels per metre).
  int DepthWindow(double px_per_m) const;
  mutable Work work_;  // the entry points' (Detect): one detector per thread
  PinholeCamera camera_;
  BackProjector projector_;
  HandDetectorOptions options_;
};

}  // namespace depthgrasp
