#include "apps/app_run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/media.h"
#include "core/output.h"

namespace fs = std::filesystem;

namespace depthgrasp {
namespace {

void WritePng(const fs::path& path, const cv::Mat3b& image) {
  if (!media::WriteImage(path, image)) throw IoError(path.string() + ": cannot write PNG");
}

void Caption(cv::Mat3b* img, const std::string& text, int line, const cv::Scalar& colour) {
  cv::putText(*img, text, {10, 28 + 30 * line}, cv::FONT_HERSHEY_SIMPLEX, 0.8, colour, 2,
              cv::LINE_AA);
}

}  // namespace

// ---- pen --------------------------------------------------------------------

TrackerOptions PenTrackerDefaults() {
  TrackerOptions t;
  t.kind = "closest";
  t.closest_pixels = 20;
  t.closest_min_blob_m2 = 1.5e-4;  // a fingertip seen end-on shows about 2.4 cm2
  t.kalman.measurement_sigma_m = 0.002;
  t.kalman.accel_noise = 4.0;
  t.kalman.SteadyModelOnly();  // a pen stroke is steady motion
  t.kalman.adaptive_noise = false;
  return t;
}

std::string PenSummary::BriefReport() const {
  char buf[400];
  std::snprintf(buf, sizeof buf, "pen: %lld frames, %d strokes, %.1f cm of ink, %.2f s",
                static_cast<long long>(frames), strokes, ink_m * 100, seconds);
  std::string r = buf;
  if (score) {
    std::snprintf(buf, sizeof buf,
                  "\n  against the truth: path %.2f mm mean, %.2f mm p95; %d strokes for %d (%d "
                  "spurious); latency %d frames",
                  score->path_mean_mm, score->path_p95_mm, score->strokes, score->truth_strokes,
                  score->spurious_strokes, score->latency_frames);
    r += buf;
  }
  return r;
}

nlohmann::json PenSummary::ToJson() const {
  nlohmann::json j = {{"frames", frames},       {"strokes", strokes}, {"pen_points", pen_points},
                      {"ink_m", ink_m},         {"zones", zones},     {"seconds", seconds},
                      {"track", track.ToJson()}};
  j["score"] = score ? score->ToJson() : nlohmann::json(nullptr);
  return j;
}

PenRun::PenRun(const PenOptions& options, const Calibration& calibration, const fs::path& truth)
    : options_(options),
      camera_(calibration.depth_camera),
      pen_(options, calibration.depth_camera) {
  if (!truth.empty()) truth_ = CsvTable::Read(truth);
}

void PenRun::Add(const DepthFrame& frame, const TrackFrame& tracked, const cv::Mat1f& searched) {
  ++frames_;
  pen_.Add(tracked, searched);
  if (scene_depth_.empty()) scene_depth_ = frame.depth().clone();
}

cv::Mat3b PenRun::View() const {
  std::vector<Stroke> all = pen_.strokes();
  if (const auto& open = pen_.open_stroke()) all.push_back(*open);
  for (Stroke& s : all)  // the drawing shows the measured points while a run is on
    if (s.resampled_m.empty())
      for (const PenPoint& p : s.points) s.resampled_m.push_back(p.position_m);
  return DrawStrokes(all, scene_depth_, camera_, options_);
}

PenSummary PenRun::Finish(const fs::path& dir) {
  const std::vector<Stroke>& strokes = pen_.Finish();
  PenSummary s;
  s.frames = frames_;
  s.strokes = static_cast<int>(strokes.size());
  for (const Stroke& k : strokes) {
    s.pen_points += static_cast<int64_t>(k.points.size());
    s.ink_m += k.length_m;
  }
  s.zones = pen_.ZoneSummary();
  if (truth_) s.score = ScorePen(strokes, *truth_, options_, camera_);
  WriteFileAtomic(dir / "strokes.csv", StrokesCsv(strokes));
  if (!options_.zones.empty()) WriteFileAtomic(dir / "zones.csv", ZonesCsv(pen_.zone_samples()));
  WritePng(dir / "drawing.png", DrawStrokes(strokes, scene_depth_, camera_, options_));
  WritePng(dir / "background.png", DrawStrokes({}, scene_depth_, camera_, options_));
  WriteFileAtomic(dir / "drawing.svg", StrokesSvg(strokes, camera_, "background.png"));
  return s;
}

// ---- gestures ---------------------------------------------------------------

std::string GesturesSummary::BriefReport() const {
  std::string counts;
  for (const auto& [c, n] : commands) counts += " " + c + " " + std::to_string(n);
  char buf[400];
  std::snprintf(buf, sizeof buf, "gestures: %lld frames, %lld motions, commands:%s; %.2f s",
                static_cast<long long>(frames), static_cast<long long>(motions),
                counts.empty() ? " none" : counts.c_str(), seconds);
  std::string r = buf;
  if (score) {
    std::snprintf(buf, sizeof buf,
                  "\n  against the labels: %lld of %lld gestures (%.1f %%), %lld false commands "
                  "(%.2f per minute of other motion), latency %.0f ms median, %.0f ms max",
                  static_cast<long long>(score->correct), static_cast<long long>(score->gestures),
                  100 * score->recognised_share, static_cast<long long>(score->false_commands),
                  score->false_per_minute, score->latency_median_ms, score->latency_max_ms);
    r += buf;
  }
  if (telegrams_sent + telegrams_dropped > 0) {
    std::snprintf(buf, sizeof buf, "\n  NXT: %lld commands sent, %lld dropped",
                  static_cast<long long>(telegrams_sent),
                  static_cast<long long>(telegrams_dropped));
    r += buf;
  }
  return r;
}

nlohmann::json GesturesSummary::ToJson() const {
  return {{"frames", frames},
          {"motions", motions},
          {"commands", commands},
          {"rejections", rejections},
          {"score", score ? score->ToJson() : nlohmann::json(nullptr)},
          {"nxt", {{"sent", telegrams_sent}, {"dropped", telegrams_dropped}}},
          {"seconds", seconds}};
}

GesturesRun::GesturesRun(const GestureOptions& options, const NxtOptions& motors,
                         const std::string& nxt, int baud, const fs::path& labels, double fps)
    : motors_(motors), nxt_name_(nxt), fps_(fps), recognizer_(options) {
  if (!labels.empty()) labels_ = CsvTable::Read(labels);
  if (!nxt.empty()) nxt_ = std::make_unique<SerialPort>(nxt, baud);
}

void GesturesRun::Add(const GestureInput& input) {
  ++frames_;
  double speed = std::numeric_limits<double>::quiet_NaN();
  if (input.palm_m && last_palm_ && input.t_s > last_palm_->t_s)
    speed = cv::norm(*input.palm_m - *last_palm_->palm_m) / (input.t_s - last_palm_->t_s);
  if (input.palm_m) last_palm_ = input;
  const auto at = static_cast<size_t>(std::max<int64_t>(0, input.frame));
  if (at < (size_t(1) << 24)) {  // a frame index as the labels count them
    if (palm_speed_m_s_.size() <= at)
      palm_speed_m_s_.resize(at + 1, std::numeric_limits<double>::quiet_NaN());
    palm_speed_m_s_[at] = speed;
  }
  if (const auto e = recognizer_.Add(input)) {
    ++commands_[e->command];
    if (nxt_) nxt_->Write(NxtCommandTelegrams(e->command, motors_));
  }
}

GesturesSummary GesturesRun::Finish(const fs::path& dir) {
  WriteFileAtomic(dir / "events.csv", GestureEventsCsv(recognizer_.events()));
  WriteFileAtomic(dir / "motions.csv", GestureMotionsCsv(recognizer_.motion_log()));
  if (!media::WriteImage(dir / "timeline.png",
                         DrawGestureTimeline(palm_speed_m_s_, recognizer_.events(),
                                             labels_ ? &*labels_ : nullptr)))
    throw IoError((dir / "timeline.png").string() + ": cannot write PNG");
  if (nxt_ && !nxt_->Drain(2.0))
    throw IoError("serial " + nxt_name_ + ": the NXT took no bytes for 2 s");
  GesturesSummary s;
  s.frames = frames_;
  s.commands = commands_;
  s.motions = recognizer_.motions();
  s.rejections = recognizer_.rejections();
  if (nxt_) s.telegrams_sent = nxt_->sent(), s.telegrams_dropped = nxt_->dropped();
  if (labels_) s.score = ScoreGestures(recognizer_.events(), *labels_, s.frames, fps_);
  return s;
}

// ---- arm --------------------------------------------------------------------

std::string ArmSummary::BriefReport() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "arm: %lld frames, %lld with the point, %lld out of reach; shoulder %.1f-%.1f deg, "
                "elbow %.1f-%.1f deg; %.2f s",
                static_cast<long long>(frames), static_cast<long long>(with_point),
                static_cast<long long>(unreachable), shoulder_min_deg, shoulder_max_deg,
                elbow_min_deg, elbow_max_deg, seconds);
  std::string r = buf;
  if (packets_sent + packets_dropped > 0) {
    std::snprintf(buf, sizeof buf, "\n  serial: %lld packets sent, %lld dropped",
                  static_cast<long long>(packets_sent), static_cast<long long>(packets_dropped));
    r += buf;
  }
  return r;
}

nlohmann::json ArmSummary::ToJson() const {
  return {{"frames", frames},
          {"with_point", with_point},
          {"unreachable", unreachable},
          {"packets_sent", packets_sent},
          {"packets_dropped", packets_dropped},
          {"shoulder_deg_range", {shoulder_min_deg, shoulder_max_deg}},
          {"elbow_deg_range", {elbow_min_deg, elbow_max_deg}},
          {"seconds", seconds}};
}

TrackerOptions ArmTracker(const TrackerOptions& given, const std::string& point,
                          const Calibration& calibration) {
  TrackerOptions t = given;
  t.kind = point == "closest" ? "closest" : "hand";
  const std::vector<std::string> names = MakeTracker(calibration, t)->PointNames();
  if (std::find(names.begin(), names.end(), point) == names.end()) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw UsageError("--point '" + point + "': the hand tracker reports " + list +
                     "; closest follows the nearest point");
  }
  return t;
}

ArmRun::ArmRun(const ArmOptions& options, const ArmCalibration& servos, const std::string& serial,
               int baud)
    : options_(options),
      serial_name_(serial),
      port_(serial.empty() ? nullptr : std::make_unique<SerialPort>(serial, baud)),
      arm_(options, servos, [this](const std::array<uint8_t, 2>& p) {
        if (port_) port_->Write({p[0], p[1]});
      }) {}

void ArmRun::Add(const TrackFrame& f, const std::string& point) {
  const auto it = f.points.find(point);
  arm_.Follow(f.frame, f.device_ts, f.t_s,
              it != f.points.end() ? it->second.FilteredPosition() : std::nullopt);
}

cv::Mat3b ArmRun::View() const {
  const int w = 640, h = 480;
  cv::Mat3b img(h, w, cv::Vec3b(40, 30, 30));
  const double scale = 0.45 * w / options_.reach_m();  // pixels per metre
  const cv::Point2d base(w / 2.0, h - 40.0);
  auto px = [&](const cv::Vec2d& p) {  // the arm's plane: x right, y up
    return cv::Point(static_cast<int>(std::lround(base.x + scale * p[0])),
                     static_cast<int>(std::lround(base.y - scale * p[1])));
  };
  cv::circle(img, px({0, 0}), static_cast<int>(scale * options_.reach_m()), cv::Scalar(90, 90, 90),
             1, cv::LINE_AA);
  if (arm_.rows().empty()) return img;
  const ArmRow& r = arm_.rows().back();
  const double t1 = r.angles.shoulder_deg * M_PI / 180;
  const cv::Vec2d elbow(options_.upper_m * std::cos(t1), options_.upper_m * std::sin(t1));
  const cv::Vec2d hand = ForwardKinematics(r.angles, options_);
  cv::line(img, px({0, 0}), px(elbow), cv::Scalar(60, 200, 240), 6, cv::LINE_AA);
  cv::line(img, px(elbow), px(hand), cv::Scalar(255, 160, 60), 6, cv::LINE_AA);
  if (r.target_m)
    cv::drawMarker(img, px(*r.target_m),
                   r.reachable ? cv::Scalar(80, 220, 80) : cv::Scalar(80, 80, 255),
                   cv::MARKER_CROSS, 18, 2);
  char buf[80];
  std::snprintf(buf, sizeof buf, "shoulder %.0f deg, elbow %.0f deg", r.angles.shoulder_deg,
                r.angles.elbow_deg);
  Caption(&img, buf, 0, cv::Scalar(220, 220, 220));
  return img;
}

ArmSummary ArmRun::Finish(const fs::path& dir) {
  WriteFileAtomic(dir / "angles.csv", AnglesCsv(arm_.rows()));
  WritePng(dir / "angles.png", DrawAngleTraces(arm_.rows()));
  if (port_ && !port_->Drain(2.0))
    throw IoError("serial " + serial_name_ + ": the device took no bytes for 2 s");
  ArmSummary s;
  s.frames = static_cast<int64_t>(arm_.rows().size());
  s.unreachable = arm_.unreachable();
  s.shoulder_min_deg = s.elbow_min_deg = 180;
  for (const ArmRow& r : arm_.rows()) {
    s.with_point += r.target_m.has_value();
    s.shoulder_min_deg = std::min(s.shoulder_min_deg, r.angles.shoulder_deg);
    s.shoulder_max_deg = std::max(s.shoulder_max_deg, r.angles.shoulder_deg);
    s.elbow_min_deg = std::min(s.elbow_min_deg, r.angles.elbow_deg);
    s.elbow_max_deg = std::max(s.elbow_max_deg, r.angles.elbow_deg);
  }
  if (port_) s.packets_sent = port_->sent(), s.packets_dropped = port_->dropped();
  return s;
}

// ---- one interface for live mode ---------------------------------------------

bool AppOptions::Check(std::string* error) const {
  OptionCheck c("app", error);
  const AppSpec* spec = FindApp(name);
  std::string names;
  for (const std::string& n : AppNames()) names += (names.empty() ? "" : ", ") + n;
  c.That(name.empty() || spec, "name", name, "expected one of " + names).Ge("baud", baud, 0);
  if (spec && c.ok()) spec->check(*this, c, error);
  return c.ok();
}

nlohmann::json AppOptions::ToJson() const {
  const AppSpec* spec = FindApp(name);
  if (!spec) return nullptr;
  nlohmann::json j = {{"name", name}};
  j.update(spec->to_json(*this));
  return j;
}

TrackerOptions AppOptions::Tracker(const TrackerOptions& given,
                                   const Calibration& calibration) const {
  const AppSpec* spec = FindApp(name);
  return spec ? spec->tracker_options(*this, given, calibration) : given;
}

int AppOptions::Baud() const {
  if (baud > 0) return baud;
  const AppSpec* spec = FindApp(name);
  return spec && spec->usual_baud > 0 ? spec->usual_baud : 9600;
}

namespace {

class PenApp final : public AppRun {
 public:
  PenApp(const AppOptions& o, const Calibration& calib) : run_(o.pen, calib, o.pen_truth) {}
  void Add(const DepthFrame& frame, const TrackFrame& tracked, const Tracker& tracker) override {
    run_.Add(frame, tracked, tracker.last_depth());
  }
  cv::Mat3b View(const PinholeCamera&) const override { return run_.View(); }
  nlohmann::json Finish(const fs::path& dir, double seconds, std::string* report) override {
    PenSummary s = run_.Finish(dir);
    s.seconds = seconds;
    *report = s.BriefReport();
    nlohmann::json j = s.ToJson();
    j.erase("track");  // the live summary's own
    return j;
  }

 private:
  PenRun run_;
};

class GesturesApp final : public AppRun {
 public:
  GesturesApp(const AppOptions& o, double fps)
      : run_(o.gestures, o.motors, o.nxt, o.Baud(), o.labels, fps) {}
  void Add(const DepthFrame&, const TrackFrame& tracked, const Tracker&) override {
    run_.Add(GestureInputFrom(tracked));
  }
  cv::Mat3b View(const PinholeCamera& camera) const override {
    cv::Mat3b img(camera.height, camera.width, cv::Vec3b(40, 30, 30));
    const auto& events = run_.events();
    Caption(&img, "commands: " + std::to_string(events.size()), 0, cv::Scalar(220, 220, 220));
    for (size_t k = 0; k < std::min<size_t>(events.size(), 8); ++k) {
      const GestureEvent& e = events[events.size() - 1 - k];
      char buf[80];
      std::snprintf(buf, sizeof buf, "%s  (frame %lld, score %.2f)", e.command.c_str(),
                    static_cast<long long>(e.frame), e.score);
      Caption(&img, buf, 1 + static_cast<int>(k),
              k == 0 ? cv::Scalar(60, 200, 240) : cv::Scalar(150, 150, 150));
    }
    return img;
  }
  nlohmann::json Finish(const fs::path& dir, double seconds, std::string* report) override {
    GesturesSummary s = run_.Finish(dir);
    s.seconds = seconds;
    *report = s.BriefReport();
    return s.ToJson();
  }

 private:
  GesturesRun run_;
};

class ArmApp final : public AppRun {
 public:
  explicit ArmApp(const AppOptions& o)
      : point_(o.point),
        servos_(o.servo_calibration.empty() ? ArmCalibration{}
                                            : ArmCalibration::Read(o.servo_calibration)),
        run_(o.arm, servos_, o.serial, o.Baud()) {}
  void Add(const DepthFrame&, const TrackFrame& tracked, const Tracker&) override {
    run_.Add(tracked, point_);
  }
  cv::Mat3b View(const PinholeCamera&) const override { return run_.View(); }
  nlohmann::json Finish(const fs::path& dir, double seconds, std::string* report) override {
    ArmSummary s = run_.Finish(dir);
    s.seconds = seconds;
    *report = s.BriefReport();
    nlohmann::json j = s.ToJson();
    j["servo_calibration"] = servos_.ToJson();
    return j;
  }

 private:
  std::string point_;
  ArmCalibration servos_;
  ArmRun run_;
};

}  // namespace

// ---- the registry -------------------------------------------------------------

const std::vector<AppSpec>& Apps() {
  static const std::vector<AppSpec> apps = {
      {"pen", "closest",
       [](const AppOptions&, const TrackerOptions& given, const Calibration&) {
         TrackerOptions t = given;
         t.kind = "closest";
         return t;
       },
       PenTrackerDefaults(),
       [](const AppOptions& o, OptionCheck& c, std::string* error) {
         c.Nested(o.pen.Check(error));
       },
       [](const AppOptions& o) -> nlohmann::json {
         return {{"pen", o.pen.ToJson()}, {"truth", OptionalJson(o.pen_truth.string())}};
       },
       0,
       [](const AppOptions& o, const Calibration& calib, double) -> std::unique_ptr<AppRun> {
         return std::make_unique<PenApp>(o, calib);
       }},
      {"gestures", "hand",
       [](const AppOptions&, const TrackerOptions& given, const Calibration&) {
         TrackerOptions t = given;
         t.kind = "hand";
         return t;
       },
       std::nullopt,
       [](const AppOptions& o, OptionCheck& c, std::string* error) {
         c.Nested(o.gestures.Check(error)).Nested(c.ok() && o.motors.Check(error));
       },
       [](const AppOptions& o) -> nlohmann::json {
         return {{"gestures", o.gestures.ToJson()},
                 {"labels", OptionalJson(o.labels.string())},
                 {"nxt", OptionalJson(o.nxt)},
                 {"baud", o.Baud()},
                 {"motors", o.motors.ToJson()}};
       },
       115200,
       [](const AppOptions& o, const Calibration&, double fps) -> std::unique_ptr<AppRun> {
         return std::make_unique<GesturesApp>(o, fps);
       }},
      {"arm", "by --point",
       [](const AppOptions& o, const TrackerOptions& given, const Calibration& calib) {
         return ArmTracker(given, o.point, calib);
       },
       std::nullopt,
       [](const AppOptions& o, OptionCheck& c, std::string* error) {
         c.Required("point", o.point).Nested(c.ok() && o.arm.Check(error));
       },
       [](const AppOptions& o) -> nlohmann::json {
         return {{"point", o.point},
                 {"arm", o.arm.ToJson()},
                 {"servo_calibration", OptionalJson(o.servo_calibration.string())},
                 {"serial", OptionalJson(o.serial)},
                 {"baud", o.Baud()}};
       },
       9600,
       [](const AppOptions& o, const Calibration&, double) -> std::unique_ptr<AppRun> {
         return std::make_unique<ArmApp>(o);
       }},
  };
  return apps;
}

const AppSpec* FindApp(const std::string& name) {
  for (const AppSpec& a : Apps())
    if (a.name == name) return &a;
  return nullptr;
}

std::vector<std::string> AppNames() {
  std::vector<std::string> names;
  for (const AppSpec& a : Apps()) names.push_back(a.name);
  return names;
}

std::unique_ptr<AppRun> AppRun::Make(const AppOptions& o, const Calibration& calib, double fps) {
  const AppSpec* spec = FindApp(o.name);
  return spec ? spec->make(o, calib, fps) : nullptr;
}

}  // namespace depthgrasp
