// The flags several commands share, and the names of their fields in messages.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "commands/flag_names.h"
#include "io/open_recording.h"
#include "tracking/background.h"
#include "tracking/tracker.h"

namespace depthgrasp::commands {

// The flag that sets an options field whose name differs from the flag's
// ("background.frames" -> "--background"), for messages in the user's words; "" if
// none is registered. Fields spelt like their flag need no entry.
std::string FlagForKey(const std::string& key);

// --calibration's help for commands that read a recording.
inline constexpr const char* kRecordingCalibrationHelp =
    "calibration YAML or preset:NAME (default: the camera the recording describes: a ROS bag's "
    "camera_info, a dataset.yaml, TUM's intrinsics; else a Kinect v1's, preset:rgbdemo)";

// Flags shared by commands that read recordings.
struct RecordingFlags {
  std::string byte_order = "auto";
  std::string raw_layout = "auto";
  double fps = 30.0;
  bool fps_given = false;
  std::optional<double> depth_unit_mm;
  std::string topic;
};
void AddRecordingFlags(CLI::App* app, RecordingFlags* flags);
// What every command that reads a recording into an output folder adds:
// --overwrite, --skip-bad-frames and the recording flags.
void AddRecordingRunFlags(CLI::App* app, bool* overwrite, bool* skip_bad_frames,
                          RecordingFlags* flags);
// The flags as the readers' options.
inline RecordingOptions ToRecordingOptions(const RecordingFlags& f) {
  RecordingOptions o;
  o.byte_order = ParseByteOrderMode(f.byte_order);
  if (f.raw_layout != "auto") o.raw_layout = ParseRawLayout(f.raw_layout);
  o.fps = f.fps;
  o.fps_given = f.fps_given;
  o.depth_unit_mm = f.depth_unit_mm;
  o.topic = f.topic;
  return o;
}

// --background N and its thresholds.
void AddBackgroundFlags(CLI::App* app, BackgroundOptions* options);
// The filter's flags: --closest-pixels, --kalman-q, --kalman-r-m and the rest.
void AddFilterFlags(CLI::App* app, TrackerOptions* tracker);
// `defaults` (an application's tracker), with the filter's flags the user
// gave on `app` (AddFilterFlags) taken from `given`, and the tracker's kind,
// background and mirroring (flags of their own) from `given` too.
TrackerOptions WithDefaultsNotGiven(const CLI::App& app, const TrackerOptions& defaults,
                                    TrackerOptions given);

// Every tracker setting of `track`: --tracker, the depth band, the filter and the background.
void AddTrackerFlags(CLI::App* app, TrackerOptions* tracker);

// "8x6" -> cols 8, rows 6; throws UsageError naming the flag otherwise.
void ParseBoardSize(const std::string& text, int* cols, int* rows);

}  // namespace depthgrasp::commands
