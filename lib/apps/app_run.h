// One run of an application (pen, gestures, arm): tracked frames in, the
// application's files and summary out. The offline commands (`pen`,
// `gestures`, `arm`) and live mode (`live --app`) drive the same objects, so a
// live session and an offline run over its recording write the same rows.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "apps/arm.h"
#include "apps/gestures.h"
#include "apps/pen.h"
#include "camera/calibration.h"
#include "core/check.h"
#include "core/csv.h"
#include "core/serial.h"
#include "tracking/session.h"
#include "tracking/tracker.h"

namespace depthgrasp {

// ---- pen --------------------------------------------------------------------

// The closest-point tracker with a filter for a pen: its measurements are the
// mean of the nearest pixels, steadier than a hand's contour points.
TrackerOptions PenTrackerDefaults();

struct PenSummary {
  int64_t frames = 0;
  int strokes = 0;
  int64_t pen_points = 0;  // frames with the pen down
  double ink_m = 0;        // total stroke length
  nlohmann::json zones = nlohmann::json::object();
  std::optional<PenScore> score;
  TrackSummary track;  // the caller's
  double seconds = 0;  // the caller's
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

class PenRun {
 public:
  // `truth`: a pen-truth.csv to score the strokes against (may be empty).
  PenRun(const PenOptions& options, const Calibration& calibration,
         const std::filesystem::path& truth = {});
  // A frame tracked by the closest-point tracker, and the depth it searched.
  void Add(const DepthFrame& frame, const TrackFrame& tracked, const cv::Mat1f& searched_depth_m);
  // The strokes so far (the open one included) over the first frame's depth.
  cv::Mat3b View() const;
  // Writes strokes.csv, zones.csv (with zones), drawing.png, background.png
  // (the faint depth image) and drawing.svg into `dir`.
  PenSummary Finish(const std::filesystem::path& dir);

 private:
  PenOptions options_;
  PinholeCamera camera_;
  std::optional<CsvTable> truth_;
  PenSession pen_;
  cv::Mat1f scene_depth_;  // the first frame's, drawn faintly under the strokes
  int64_t frames_ = 0;
};

// ---- gestures ---------------------------------------------------------------

struct GesturesSummary {
  int64_t frames = 0, motions = 0;
  std::map<std::string, int64_t> commands, rejections;
  std::optional<GestureScore> score;
  int64_t telegrams_sent = 0, telegrams_dropped = 0;
  double seconds = 0;  // the caller's
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

class GesturesRun {
 public:
  // `nxt`: the NXT's serial device (empty = none), opened here; `labels`: a
  // gestures.csv to score against (may be empty); `fps` converts its frames.
  GesturesRun(const GestureOptions& options, const NxtOptions& motors, const std::string& nxt,
              int baud, const std::filesystem::path& labels, double fps);
  // One frame of the hand's palm; sends a recognised command's telegrams.
  void Add(const GestureInput& input);
  const std::vector<GestureEvent>& events() const { return recognizer_.events(); }
  // Waits for the link to take every byte, then writes events.csv and motions.csv into `dir`.
  GesturesSummary Finish(const std::filesystem::path& dir);

 private:
  NxtOptions motors_;
  std::string nxt_name_;
  std::unique_ptr<SerialPort> nxt_;
  std::optional<CsvTable> labels_;
  double fps_;
  GestureRecognizer recognizer_;
  int64_t frames_ = 0;
  std::vector<double> palm_speed_m_s_;  // per frame, for timeline.png
  std::optional<GestureInput> last_palm_;
  std::map<std::string, int64_t> commands_;
};

// ---- arm --------------------------------------------------------------------

struct ArmSummary {
  int64_t frames = 0, with_point = 0, unreachable = 0;
  int64_t packets_sent = 0, packets_dropped = 0;
  double shoulder_min_deg = 0, shoulder_max_deg = 0, elbow_min_deg = 0, elbow_max_deg = 0;
  double seconds = 0;  // the caller's
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

// The tracker that reports `point`: the closest-point tracker for "closest",
// else the hand tracker (UsageError for a point it does not report).
TrackerOptions ArmTracker(const TrackerOptions& given, const std::string& point,
                          const Calibration& calibration);

class ArmRun {
 public:
  // `serial`: the Arduino's device (empty = none), opened here.
  ArmRun(const ArmOptions& options, const ArmCalibration& servos, const std::string& serial,
         int baud);
  ArmSession& session() { return arm_; }
  bool has_link() const { return port_ != nullptr; }
  // A tracked frame: follows its `point` (the filtered state), or holds.
  void Add(const TrackFrame& tracked, const std::string& point);
  // The arm as commanded now, drawn in its plane.
  cv::Mat3b View() const;
  // Waits for the link to take every byte, then writes angles.csv and angles.png into `dir`.
  ArmSummary Finish(const std::filesystem::path& dir);

 private:
  ArmOptions options_;
  std::string serial_name_;
  std::unique_ptr<SerialPort> port_;
  ArmSession arm_;
};

// ---- one interface for live mode ---------------------------------------------

// What `live --app` runs, with the offline commands' options.
struct AppOptions {
  std::string name;  // "" (tracking only) or an application's (Apps())
  PenOptions pen;
  std::filesystem::path pen_truth;
  GestureOptions gestures;
  NxtOptions motors;
  std::string nxt;
  std::filesystem::path labels;
  ArmOptions arm;
  std::filesystem::path servo_calibration;
  std::string serial;
  std::string point = "palm_center";
  int baud = 0;  // 0: the device's usual rate (NXT 115200, Arduino 9600)
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
  // The tracker the application needs, from the user's tracker options.
  TrackerOptions Tracker(const TrackerOptions& given, const Calibration& calibration) const;
  int Baud() const;
};

class AppRun;

// An application as live mode runs it by name: its tracker, its options'
// check and JSON (its part of AppOptions), its serial link's usual rate, and
// the run. An application is its own files (apps/NAME, pipeline/NAME,
// commands/NAME) and one entry of Apps() in app_run.cc.
struct AppSpec {
  std::string name;
  std::string tracker;  // the tracker it runs, in words ("closest", "hand", "by --point")
  // The tracker's options, from the user's (`given`).
  TrackerOptions (*tracker_options)(const AppOptions& o, const TrackerOptions& given,
                                    const Calibration& calibration);
  // The tracker's defaults where they differ from the tracking commands'
  // (the user's flags still win), if any.
  std::optional<TrackerOptions> tracker_defaults;
  // Folds the application's options' check into `c`.
  void (*check)(const AppOptions& o, OptionCheck& c, std::string* error);
  nlohmann::json (*to_json)(const AppOptions& o);
  int usual_baud;  // its serial link's usual rate (0: none)
  std::unique_ptr<AppRun> (*make)(const AppOptions& o, const Calibration& calibration, double fps);
};
// Every application, in the order the help lists them.
const std::vector<AppSpec>& Apps();
// The application named `name`; null if there is none.
const AppSpec* FindApp(const std::string& name);
std::vector<std::string> AppNames();

class AppRun {
 public:
  virtual ~AppRun() = default;
  // Null for a tracking-only run (empty name).
  static std::unique_ptr<AppRun> Make(const AppOptions& options, const Calibration& calibration,
                                      double fps);
  virtual void Add(const DepthFrame& frame, const TrackFrame& tracked, const Tracker& tracker) = 0;
  // The application's state for a window, depth-camera sized.
  virtual cv::Mat3b View(const PinholeCamera& camera) const = 0;
  // Writes the application's files into `dir`; its summary section and one-line report.
  // `seconds` is the run's wall time, for the report.
  virtual nlohmann::json Finish(const std::filesystem::path& dir, double seconds,
                                std::string* report) = 0;
};

}  // namespace depthgrasp
