// Which finger is which: the web between thumb and index read from the whole
// hand's shape, for either hand (ScoreWebs), last frame's identities where a
// valley's end stays, thumb and index among end-on tips, an index hidden
// beside the middle finger, and the other fingers by order. The finger's
// model (its radius, reach and merge distance) is the fingertips stage's.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "tracking/hand/fingertips.h"
#include "tracking/hand/stage.h"
#include "tracking/observation.h"

namespace depthgrasp::hand {

struct IdentityOptions {
  // The thumb this much nearer the web than the index (3D) is all one cue of
  // the identity can say.
  double margin_m = 0.02;
  // A reading of the hand this much better than the one last frame's
  // identities follow (in units of one cue's full say; ScoreWebs) overrules
  // them, in time.
  double clear_score = 0.6;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// The side of the index the thumb lies on, seen from the palm centre in the
// image: +1 when the thumb is clockwise of the index on the screen (a right
// hand palm to the camera, or a left hand's back), -1 the other way, 0 on
// the line.
int HandSide(cv::Point2f thumb, cv::Point2f index, cv::Point2f palm);

// Every reading of the hand, scored from its shape as a whole, by evidence
// that holds for a left or a right hand, palm or back to the camera, and
// for mirrored images: the thumb points out to the side of the hand's axis
// (forearm to palm centre) more than the index, and more than any other
// finger; the web is the largest valley (deep and wide: gaps between spread
// fingers are deep but narrow); and the thumb's tip is nearer the web than
// the index's (the index rises from a knuckle 4-5 cm beyond it).
// `roi`: where the mask may be non-zero.
std::vector<WebHypothesis> ScoreWebs(const IdentityOptions& o, const Sensor& s, const cv::Mat1f& z,
                                     const cv::Mat1b& mask, const cv::Rect& roi,
                                     const HandFeatures& f, const Fingertips& tips,
                                     const Palm& palm);
// The best reading; with last frame's identities, theirs where the valley
// they followed (when a pinch closes, the web shrinks below the valley
// beside the curled fingers) unless the shape has clearly said otherwise for
// a few frames. Else last frame's identities kept by one end of a valley that
// stayed where last frame's thumb or index was, while the other moved beyond
// the pair's reach (its candidate slipped along its finger for a frame).
WebChoice ChooseWeb(const IdentityOptions& o, const FingertipOptions& fingers, const Sensor& s,
                    const cv::Mat1f& z, const cv::Mat1b& mask, const cv::Rect& roi,
                    const HandFeatures& f, const Fingertips& tips, const Palm& palm,
                    const std::optional<IdentityHint>& hint);
// Thumb and index at the chosen web's ends (obs->points, obs->identity);
// `widths`: their caps' widths (LocateTip); `index_curled`: the index was
// located inside the silhouette (CurledTip). False without depth at either.
bool AssignThumbAndIndex(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                         const cv::Mat1b& mask, const HandFeatures& f, const Fingertips& tips,
                         const WebChoice& web, int window, Work& w, HandObservation* obs,
                         std::pair<double, double>* widths, bool* index_curled);
// Thumb and index among the end-on tips (EndOnTips): the thumb the tip
// nearest last frame's (within 3 cm, in the image and in depth), else the one
// standing more than two fingers' widths apart from the others; the index the
// tip nearest the thumb, and within a tip's merge distance of last frame's
// index where the thumb was last frame's.
bool EndOnThumbAndIndex(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                        const cv::Mat1b& mask, const NearestBlob& blob, const IdentityHint& hint,
                        Work& w, HandObservation* obs);
// An index shorter than the middle finger and pressed to it, or bending
// towards the camera: the end-on tip nearest the index's end (the valley's,
// obs->identity->index) that is another finger's (beside the line from the
// palm centre to that end) or that finger's front (a finger's radius nearer
// than the end), between that end and the thumb's, and nearer the web than
// that end. If there is one it becomes the index, and what the valley's end
// gave is returned: the middle finger's tip.
std::optional<PointObservation> UncoverIndex(const FingertipOptions& fingers, const Sensor& s,
                                             const cv::Mat1f& z, const cv::Mat1b& mask,
                                             const NearestBlob& blob, const HandFeatures& f,
                                             cv::Point2f web, const Palm& palm, Work& w,
                                             HandObservation* obs);
// Middle, ring and pinky from the candidates beyond the index, or from
// `middle` on (the valley's end an index hidden beside it left).
void NameOtherFingers(const FingertipOptions& fingers, const Sensor& s, const cv::Mat1f& z,
                      const cv::Mat1b& mask, const HandFeatures& f, const Fingertips& tips,
                      const WebChoice& web, int window,
                      const std::optional<PointObservation>& middle, HandObservation* obs);

}  // namespace depthgrasp::hand
