// One tracking run's outputs, fed frame by frame: track.csv, the overlay video
// and PNGs, and the summary's figures. `track` feeds it from a recording, live
// mode from a device: the same tracker, the same files.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "camera/calibration.h"
#include "camera/depth_model.h"
#include "core/csv.h"
#include "core/frame.h"
#include "core/media.h"
#include "tracking/tracker.h"

namespace depthgrasp {

struct TrackOutputOptions {
  bool overlay = false;       // overlay.avi (MJPEG) of the tracking window
  int overlay_png_every = 0;  // also PNG frames, every N-th frame (0 = none)
};

struct TrackSummary {
  int64_t frames = 0;
  std::map<std::string, int64_t> status_counts;
  // Frames without a thumb and index (no_hand, lost, palm, coasting), by the detector's reason.
  std::map<std::string, int64_t> rejected_counts;
  // Tracked frames by the hand the track was decided to be ("right", "left",
  // "" while undecided).
  std::map<std::string, int64_t> hand_counts;
  std::string last_hand;  // the last decided hand of a tracked frame ("" for none)
  // "right" or "left", whichever most tracked frames were (a tie: the last
  // decided); else "unknown".
  std::string Hand() const;
  double cpu_ms_median = 0, cpu_ms_p99 = 0;
  double seconds = 0;
  std::vector<std::pair<int64_t, std::string>> skipped;
  // The first accelerometer reading among the run's first kGravityFrames
  // frames: the gravity a grasp simulation of this run uses.
  std::optional<AccelSample> accelerometer;
  // What the recording's reader read past (FrameSource::Warnings).
  std::vector<std::string> source_warnings;
  std::string BriefReport() const;
  // What the user should know of the run: a hand in view while the background
  // was learned. One line each, without a newline.
  std::vector<std::string> Warnings() const;
  nlohmann::json ToJson() const;
  // The accelerometer reading of a summary.json's "summary" section, if it has one.
  static std::optional<AccelSample> AccelerometerFromJson(const nlohmann::json& summary);
};

// Frames searched from the start of a run for the accelerometer reading that
// sets gravity.
inline constexpr int kGravityFrames = 5;

class TrackSession {
 public:
  TrackSession(const TrackerOptions& tracker, const TrackOutputOptions& outputs,
               const Calibration& calibration, const std::filesystem::path& folder);
  ~TrackSession();
  // Tracks the frame and writes its row (and overlay). `haptic_time` sees the
  // tracked frame before its row is written and returns the row's haptic_s
  // (live mode: the simulation time from which the haptic loop uses it).
  // `want_overlay` draws the overlay image even when no file needs it (for a
  // window).
  // `frame` is read through table() (DepthFrame(raw, session.table())).
  const TrackFrame& Process(
      const DepthFrame& frame, bool want_overlay = false,
      const std::function<std::optional<double>(const TrackFrame&)>& haptic_time = {});
  void Skip(int64_t index, const std::string& error);
  const cv::Mat3b& overlay() const { return overlay_; }
  const TrackFrame& last() const { return last_; }
  const Tracker& tracker() const { return *tracker_; }
  // The calibration's raw-to-metres table: the one every frame of the session is read through.
  const DepthTable& table() const { return table_; }
  // Closes the files; the summary's figures (seconds are the caller's).
  TrackSummary Finish();

 private:
  TrackOutputOptions outputs_;
  std::filesystem::path folder_;
  DepthTable table_;
  std::unique_ptr<Tracker> tracker_;
  std::vector<std::string> names_;
  std::ofstream csv_;
  media::VideoFile video_;
  cv::Mat3b overlay_;
  TrackFrame last_;
  std::vector<double> cpu_;
  TrackSummary summary_;
};

class FrameSource;

// Tracks every frame of `source` through `session`, with progress on a
// terminal and Ctrl-C honoured; `each` sees every tracked frame. A bad frame
// stops the run (DataError), or with `skip_bad_frames` is recorded in the
// session and skipped.
void TrackAll(FrameSource* source, bool skip_bad_frames, const std::string& progress_name,
              TrackSession* session,
              const std::function<void(const DepthFrame&, const TrackFrame&)>& each = {});

// Header and one row of track.csv: frame, device_ts, host_s, t_s (the filter's
// clock), status; per point the filtered position, velocity and pixel; per point
// the raw position; cpu_ms; haptic_s (in a live run with a haptic loop: the
// simulation time from which the loop used the row). Every number but cpu_ms
// is written exactly (the shortest decimal that reads back as the same value),
// so a replay of the file sees what the run saw.
std::string TrackCsvHeader(const std::vector<std::string>& points);
std::string TrackCsvRow(const TrackFrame& frame, const std::vector<std::string>& points,
                        std::optional<double> haptic_s = std::nullopt);
// The status of track.csv's row `row` (its `status` column); DataError naming
// the file, line and text for one that is no status.
TrackStatus TrackCsvStatus(const CsvTable& track, size_t row);

}  // namespace depthgrasp
