// Hand-gesture commands for a robot, after the second source paper's LEGO NXT
// demo: forward (push the palm toward the sensor and back), backward (pull away
// and back), rotate_cw / rotate_ccw (a circle of the palm, clockwise as the
// user facing the sensor sees it), stop (an open hand held still).
//
// The recogniser segments the palm trajectory at rests (speed thresholds), then
// matches each motion from rest to rest against templates by dynamic time
// warping (DTW) on the trajectory normalised for position and size; motions
// that match no template well enough, are too small, too short or too long, or
// do not end near where they began are no gesture. One motion gives at most
// one command, so the return stroke of a push is never a second one. Stop is
// a rule, not a template: the palm within a small box for the hold time with
// most fingertips seen, and the palm still when it fires: a gesture that has
// begun to leave rest is no stop.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/csv.h"
#include "tracking/observation.h"

namespace depthgrasp {

// The five commands, in the order of confusion matrices.
const std::vector<std::string>& GestureCommands();

struct GestureOptions {
  double start_speed_m_s = 0.15;  // a motion starts when the palm moves faster than this ...
  double rest_speed_m_s = 0.1;    // ... and ends when it stays slower than this
  double rest_s = 0.10;           // for this long
  double speed_window_s = 0.167;  // speed from positions this far apart (5 frames)
  double min_duration_s = 0.35, max_duration_s = 3.5;
  double min_extent_m = 0.06;  // smaller motions are no gesture
  double max_closure = 0.35;   // a gesture ends within this share of its extent from its start
  int samples = 32;            // each motion and template is resampled to this many points
  double band = 0.3;           // DTW's Sakoe-Chiba band, as a share of the samples
  double accept = 0.15;        // the largest accepted DTW distance (normalised units)
  double margin = 1.25;        // the best command's distance times this must beat the others'
  // Stop: still for this long, longer than people rest between gestures
  // (0.3-0.6 s after one and again before the next) plus the slow end of one
  // stroke and start of the next (up to 0.2 s each below 0.05 m/s) ...
  double stop_hold_s = 1.6;
  double stop_still_speed_m_s = 0.05;  // ... slower than this when it fires and in 90 % of
                                       // the hold ...
  double stop_box_m = 0.025;           // ... spread (10th-90th percentile) within this per axis ...
  double stop_drift_m = 0.01;          // ... drifting less than this over the hold ...
  int stop_min_tips = 2;               // ... with at least this many fingertips seen ...
  double stop_open_share = 0.8;        // ... in this share of the frames the hand was measured in
  double max_gap_s = 0.3;              // a motion with the palm lost longer than this is dropped
  double turn_s = 0.3;  // a pause shorter than this is a turn within one motion (a push's
                        // far end), not a rest between two
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// One frame of the tracked hand: the filtered palm centre and how many
// fingertips were measured.
struct GestureInput {
  int64_t frame = 0;
  uint32_t device_ts = 0;
  double t_s = 0;
  std::optional<cv::Vec3d> palm_m;
  int tips = 0;
  bool measured = false;  // the palm measured, not predicted through a frame the hand was missed
};

// The palm and the measured tips of a tracked frame: the palm as measured, or
// the filter's prediction while coasting. The recogniser takes the median of
// three frames itself, which removes the palm centre's one-frame jumps; the
// filter would spread each over several frames.
GestureInput GestureInputFrom(const TrackFrame& frame);
// The same from row `row` of a track.csv.
GestureInput GestureInputFrom(const CsvTable& track, size_t row);

struct GestureEvent {
  int64_t frame = 0;
  uint32_t device_ts = 0;
  double t_s = 0;
  std::string command;
  double score = 0;  // 1 - DTW distance / accept (stop: 1)
};

// How a motion was judged.
struct GestureMatch {
  std::string command;  // empty: no gesture
  double distance = 0, runner_up = 0;
  std::string reason;  // why it was rejected
};

// One motion from rest to rest and its verdict.
struct GestureMotion {
  double start_s = 0, end_s = 0;
  double extent_m = 0;
  GestureMatch match;
};

class GestureRecognizer {
 public:
  explicit GestureRecognizer(const GestureOptions& options);
  // The command recognised at this frame, if any.
  std::optional<GestureEvent> Add(const GestureInput& input);
  const std::vector<GestureEvent>& events() const { return events_; }
  // Motions judged so far (for summaries): accepted and rejected.
  int64_t motions() const { return motions_; }
  const std::map<std::string, int64_t>& rejections() const { return rejections_; }
  const std::vector<GestureMotion>& motion_log() const { return log_; }
  // Judges one motion from rest to rest.
  GestureMatch Classify(const std::vector<double>& t_s, const std::vector<cv::Vec3d>& p_m) const;

 private:
  struct Sample {
    double t;
    cv::Vec3d p;  // median of three
    int tips;
    bool measured;
    cv::Vec3d raw;     // as given
    double speed = 0;  // over the speed window, m/s
  };
  std::optional<GestureEvent> EndMotion(const GestureInput& at);
  std::optional<GestureEvent> CheckStop(const GestureInput& at, double speed);

  GestureOptions options_;
  std::vector<std::pair<std::string, std::vector<cv::Vec3d>>> templates_;
  std::vector<Sample> history_;  // the palm's recent samples
  bool moving_ = false;
  size_t motion_start_ = 0;  // index into history_
  double rest_since_ = -1;
  double still_since_ = -1e9;  // when the last motion came to rest
  bool pending_ = false;       // the last motion did not return: it may go on after a turn
  size_t pending_start_ = 0;
  double pending_rest_ = 0;
  bool merge_ = false;  // the current motion may continue the pending one
  size_t merge_start_ = 0;
  bool stop_armed_ = true;
  double last_seen_ = -1e9;
  std::vector<GestureEvent> events_;
  int64_t motions_ = 0;
  std::map<std::string, int64_t> rejections_;
  std::vector<GestureMotion> log_;
};

// motions.csv: start_s,end_s,extent_m,command,reason,distance,runner_up.
std::string GestureMotionsCsv(const std::vector<GestureMotion>& motions);

// DTW distance between two equally sampled trajectories: the mean point
// distance along the best warping path within a band of `band` samples.
double DtwDistance(const std::vector<cv::Vec3d>& a, const std::vector<cv::Vec3d>& b, int band);

// Scores events against labels (start_frame, end_frame, command; "none" marks
// motion that is no gesture): an event belongs to the label whose frames, or
// the `late_s` after them, hold it.
struct GestureScore {
  int64_t gestures = 0, correct = 0;
  double recognised_share = 0;
  int64_t false_commands = 0;      // events outside every gesture
  double non_gesture_minutes = 0;  // frames labelled none, or outside every label
  double false_per_minute = 0;
  double latency_max_ms = 0, latency_median_ms = 0;  // event after the gesture's end
  // confusion[truth][predicted]; truth "none" for false commands, predicted "missed".
  std::map<std::string, std::map<std::string, int64_t>> confusion;
  nlohmann::json ToJson() const;
};
GestureScore ScoreGestures(const std::vector<GestureEvent>& events, const CsvTable& labels,
                           int64_t frames, double fps, double late_s = 0.3);

// events.csv: frame,device_ts,command,score. `score` is how clearly the motion
// matched: 1 - (its DTW distance to the command's template) / --accept, from 0
// (just accepted) to 1 (the template exactly); a stop, a rule, scores 1.
std::string GestureEventsCsv(const std::vector<GestureEvent>& events);

// timeline.png: the palm's speed over the frames, each command a coloured mark
// with its name at the frame it fired, and, with labels, each labelled gesture
// as a bar of its command's colour under the trace (grey: no gesture).
// `palm_speed_m_s` holds one value per frame (NaN where the palm is not seen).
cv::Mat3b DrawGestureTimeline(const std::vector<double>& palm_speed_m_s,
                              const std::vector<GestureEvent>& events, const CsvTable* labels);

// LEGO Mindstorms NXT direct commands: a telegram is a 2-byte little-endian
// length, then 0x80 (no reply), 0x04 SETOUTPUTSTATE, port, power (int8), mode,
// regulation mode, turn ratio (int8), run state, tacho limit (uint32 LE).
struct NxtOptions {
  int left_port = 1;  // 0-2 = A-C; the drive motors are on B and C by LEGO's convention
  int right_port = 2;
  int power = 60;  // 1-100
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};
inline constexpr uint8_t kNxtMotorOn = 0x01, kNxtBrake = 0x02, kNxtRegulated = 0x04;
inline constexpr uint8_t kNxtRegulationSpeed = 1, kNxtRunStateRunning = 0x20;
std::vector<uint8_t> NxtSetOutputState(uint8_t port, int8_t power, uint8_t mode, uint8_t regulation,
                                       int8_t turn_ratio, uint8_t run_state, uint32_t tacho_limit);
// Both drive motors' telegrams for a command: forward +power on both, backward
// -power, rotate_cw left +power and right -power (the robot turns clockwise
// seen from above), rotate_ccw the reverse, stop power 0 with the brake on.
std::vector<uint8_t> NxtCommandTelegrams(const std::string& command, const NxtOptions& options);

}  // namespace depthgrasp
