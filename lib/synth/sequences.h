// Scripted scenes at 30 fps with ground truth: the source paper's pinch-and-lift
// experiment, an open hand moving freely, the hard cases, a distance sweep, and
// a plain static scene. Each frame is a Scene plus the hand's ground-truth
// points and the cube's centre (camera frame, metres).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "synth/hand.h"

namespace depthgrasp::synth {

// The invisible pen's truth for one frame: the point of the index tip nearest
// the image plane (the tip sphere's centre less one radius along the optical
// axis), which is what a closest-point tracker sees.
struct PenTruth {
  cv::Vec3d point_m;
  int stroke = -1;  // 0, 1, ... while the script writes; -1 while the pen travels
};

// A labelled stretch of a gesture scene: a command of `depthgrasp gestures`, or
// "none" for motion that is no gesture.
struct GestureLabel {
  int64_t start_frame = 0, end_frame = 0;  // inclusive
  std::string command;
};

struct SequenceFrame {
  Scene scene;
  std::optional<PenTruth> pen;
  std::optional<HandModel> hand;
  std::optional<cv::Vec3d> object_centre_m;
  std::optional<cv::Matx33d> object_rotation;  // cube axes in the camera frame
};

class Sequence {
 public:
  virtual ~Sequence() = default;
  virtual std::string Name() const = 0;
  virtual std::string Description() const = 0;
  // Length of the script at 30 fps; other lengths stretch it in time.
  virtual int64_t NaturalFrames() const = 0;
  virtual bool HasObject() const { return false; }
  virtual bool HasPen() const { return false; }
  // The labelled gestures of a rendering of n frames (gestures.csv); empty for other scenes.
  virtual std::vector<GestureLabel> GestureLabels(int64_t /*n*/) const { return {}; }
  // Scene facts a user needs to run on it (the pen's writing depth, ...).
  virtual nlohmann::json Facts() const { return nlohmann::json::object(); }
  // Frame i of a rendering of n frames (the script's time i / (n - 1) of the way through).
  virtual SequenceFrame Frame(int64_t i, int64_t n) const = 0;
  // The hand's size: every length of the default hand times this.
  double hand_scale() const { return hand_.scale; }
  const HandDimensions& hand() const { return hand_; }

 protected:
  explicit Sequence(const HandDimensions& hand = {}) : hand_(hand) {}
  // The hand in `pose`, at this sequence's size: its shapes and ground truth.
  void AddHand(SequenceFrame* f, const HandPose& pose) const;
  HandModel Hand(const HandPose& pose) const { return BuildHand(pose, hand_); }
  HandDimensions hand_;
};

// Which hand a scene is played with.
struct HandChoice {
  double scale = 0;          // > 0: every length times this (0: the hand's own size)
  uint64_t random_seed = 0;  // > 0: a RandomHand of this seed (0: the default hand)
  bool left = false;         // a left hand: the whole scene mirrored (x -> -x), motion and all
  bool turned = false;       // the back of the hand where the scene holds the palm
};

// "planes", "pinch", "pinch-fast", "pinch-toward", "open-hand", "poses", "hard-cases",
// "distance-sweep", "wave", "wave-fast", "pen", "gestures", "gesture-commands".
std::vector<std::string> SequenceNames();
// Throws UsageError for an unknown name. The seed varies the scripts that
// have variants (the pen's distance, size and speed; the fast wave's rate, sway and
// distance); the others ignore it.
// `hand` picks the hand; its size is the scene's own unless hand.scale or
// hand.random_seed says otherwise (1, but for `gestures`, where the seed picks
// 0.85-1.15).
std::unique_ptr<Sequence> MakeSequence(const std::string& name, uint64_t seed = 1,
                                       const HandChoice& hand = {});

// The pinch experiment's virtual cube: 10 cm edge.
inline constexpr double kCubeEdgeM = 0.10;
// How far each pad presses into it while held: with K = 60 N/m a 0.1 kg cube
// needs mu K s >= m g / 2, s >= 1.6 cm at mu = 0.5; 2.8 cm holds it through tracking errors.
inline constexpr double kPinchSqueezeM = 0.028;

}  // namespace depthgrasp::synth
