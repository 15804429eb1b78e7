// `depthgrasp live` and `depthgrasp record`: a Kinect through libfreenect.
// Live mode runs the offline objects unchanged: FreenectSource (a FrameSource)
// feeds a TrackSession, whose filter state feeds a HapticDriver stepped at
// 1 kHz on its own thread, and with an application (`--app pen|gestures|arm`)
// the AppRun the offline command drives; outputs are the offline commands'
// files, and `simulate` on the run's track.csv replays its forces step for step.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/app_run.h"
#include "haptics/driver.h"
#include "live/freenect_source.h"
#include "tracking/session.h"

namespace depthgrasp {

struct LiveOptions {
  std::string calibration;         // calibration YAML or preset:NAME
  std::filesystem::path output;    // track.csv, forces, timing, summary.json
  std::filesystem::path scenario;  // grasp scenario; empty = tracking only
  std::filesystem::path record;    // also write a fakenect recording here
  std::string udp;                 // HOST:PORT for force datagrams
  int decimation = 10;             // object/forces rows every N-th haptic step
  bool headless = false;           // no window
  bool realtime = false;           // ask for SCHED_FIFO for the haptic thread
  int64_t frames = 0;              // stop after N depth frames (0 = no limit)
  double duration_s = 0;           // stop after S seconds (0 = no limit)
  bool overwrite = false;
  TrackerOptions tracker;  // the application's tracker kind overrides tracker.kind
  AppOptions app;          // pen, gestures or arm; empty name = tracking only
  FreenectOptions device;
  std::filesystem::path window_png;  // save the last window image here (for checks)

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct LiveSummary {
  int64_t frames = 0;
  double seconds = 0;
  std::string stopped_because;  // "frames", "duration", "window closed", or the error
  int64_t dropped_by_device = 0, dropped_by_consumer = 0;
  TrackSummary track;
  std::optional<haptics::GraspSummary> simulate;
  nlohmann::json app;      // the application's summary (null without one)
  std::string app_report;  // its one-line report
  // The haptic loop's period (1 ms nominal): mean, standard deviation, 99th
  // percentile and maximum, in microseconds.
  double period_mean_us = 0, period_std_us = 0, period_p99_us = 0, period_max_us = 0;
  std::string haptic_scheduling;  // what the haptic thread ran under (with a scenario)
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// Runs until the frame or time limit, the window is closed (q / Esc), Ctrl-C,
// or the device stops. Outputs are complete in every case; Ctrl-C then throws
// Interrupted and a stalled device IoError, after the outputs are committed.
LiveSummary RunLive(const LiveOptions& options);

struct RecordOptions {
  std::filesystem::path output;  // fakenect folder
  std::string calibration;       // optional: written beside the frames as calibration.yaml
  int64_t frames = 0;
  double duration_s = 0;
  bool overwrite = false;
  FreenectOptions device;
};

// A fakenect recording from the device (depth, RGB, accelerometer); returns frames written.
int64_t RunRecord(const RecordOptions& options);

}  // namespace depthgrasp
