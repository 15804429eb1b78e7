#include "tracking/session.h"

#include <charconv>
#include <cstdio>
#include <iterator>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/progress.h"
#include "core/stats.h"
#include "io/frame_source.h"
#include "tracking/overlay.h"

namespace fs = std::filesystem;

namespace depthgrasp {

std::string TrackSummary::BriefReport() const {
  std::string counts;
  for (const auto& [k, v] : status_counts) counts += " " + k + " " + std::to_string(v);
  char buf[300];
  std::snprintf(buf, sizeof buf,
                "track: %lld frames (%s ), tracker CPU %.2f ms median, %.2f ms p99, %.2f s",
                static_cast<long long>(frames), counts.c_str() + (counts.empty() ? 0 : 1),
                cpu_ms_median, cpu_ms_p99, seconds);
  return buf;
}

std::string TrackSummary::Hand() const {
  const auto count = [&](const char* h) {
    const auto it = hand_counts.find(h);
    return it == hand_counts.end() ? int64_t{0} : it->second;
  };
  const int64_t right = count("right"), left = count("left");
  if (right != left) return right > left ? "right" : "left";
  return last_hand.empty() ? "unknown" : last_hand;
}

std::vector<std::string> TrackSummary::Warnings() const {
  std::vector<std::string> out = source_warnings;
  const auto hand = rejected_counts.find(kHandWhileLearning);
  if (hand == rejected_counts.end()) return out;
  const auto quiet = rejected_counts.find(kLearning);
  const int64_t learned = hand->second + (quiet == rejected_counts.end() ? 0 : quiet->second);
  out.push_back("a hand was in view in " + std::to_string(hand->second) + " of the " +
                std::to_string(learned) +
                " frames the background was learned from: the background holds it, and the "
                "hand is cut off wherever it stays there (--background N needs N frames without "
                "a hand at the start)");
  return out;
}

nlohmann::json TrackSummary::ToJson() const {
  nlohmann::json sk = nlohmann::json::array();
  for (const auto& [f, e] : skipped) sk.push_back({{"frame", f}, {"error", e}});
  nlohmann::json j = {{"frames", frames},
                      {"status_counts", status_counts},
                      {"rejected_counts", rejected_counts},
                      {"cpu_ms_median", cpu_ms_median},
                      {"cpu_ms_p99", cpu_ms_p99},
                      {"seconds", seconds},
                      {"skipped", sk},
                      {"hand", Hand()},
                      {"hand_frames", hand_counts},
                      {"warnings", Warnings()}};
  if (accelerometer)
    j["accelerometer"] = {
        {"x", accelerometer->x}, {"y", accelerometer->y}, {"z", accelerometer->z}};
  return j;
}

std::optional<AccelSample> TrackSummary::AccelerometerFromJson(const nlohmann::json& summary) {
  if (!summary.is_object() || !summary.contains("accelerometer")) return std::nullopt;
  const nlohmann::json& a = summary["accelerometer"];
  if (!a.is_object() || !a["x"].is_number() || !a["y"].is_number() || !a["z"].is_number())
    return std::nullopt;
  AccelSample s;
  s.x = a["x"].get<int16_t>(), s.y = a["y"].get<int16_t>(), s.z = a["z"].get<int16_t>();
  return s;
}

namespace {

// The shortest decimal that reads back as exactly `v` (strtod, Python's
// float), without an exponent: a replay of the file sees the values the run
// had, bit for bit.
template <typename T>
std::string Num(T v) {
  char buf[400];  // room for the fixed notation of any double
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
  return std::string(buf, r.ptr);
}

void AppendVec(const std::optional<cv::Vec3d>& p, std::string* r) {
  if (p)
    *r += "," + Num((*p)[0]) + "," + Num((*p)[1]) + "," + Num((*p)[2]);
  else
    *r += ",,,";
}

}  // namespace

TrackStatus TrackCsvStatus(const CsvTable& track, size_t row) {
  const int column = track.Column("status");
  if (const auto s = ParseTrackStatus(track.Text(row, column))) return *s;
  std::string expected;
  for (size_t i = 0; i < std::size(kTrackStatuses); ++i)
    expected += std::string(i == 0                               ? ""
                            : i + 1 == std::size(kTrackStatuses) ? " or "
                                                                 : ", ") +
                ToString(kTrackStatuses[i]);
  throw DataError({track.path()}, "line " + std::to_string(row + 2) + ", column status: '" +
                                      track.Text(row, column) + "': expected " + expected);
}

std::string TrackCsvHeader(const std::vector<std::string>& points) {
  std::string h = "frame,device_ts,host_s,t_s,status,hand";
  for (const auto& p : points)
    h += "," + p + "_x," + p + "_y," + p + "_z," + p + "_vx," + p + "_vy," + p + "_vz," + p +
         "_u," + p + "_v";
  for (const auto& p : points) h += ",raw_" + p + "_x,raw_" + p + "_y,raw_" + p + "_z";
  return h + ",cpu_ms,haptic_s\n";
}

std::string TrackCsvRow(const TrackFrame& f, const std::vector<std::string>& points,
                        std::optional<double> haptic_s) {
  std::string r = std::to_string(f.frame) + "," + std::to_string(f.device_ts) + "," +
                  Num(f.host_s) + "," + Num(f.t_s) + "," + ToString(f.status) + "," +
                  HandName(f.chirality);
  static const TrackedPoint kNone;
  auto point = [&](const std::string& name) -> const TrackedPoint& {
    const auto it = f.points.find(name);
    return it == f.points.end() ? kNone : it->second;
  };
  for (const auto& name : points) {
    const TrackedPoint& tp = point(name);
    AppendVec(tp.filtered ? std::optional(tp.filtered->position_m) : std::nullopt, &r);
    AppendVec(tp.filtered ? std::optional(tp.filtered->velocity_m_s) : std::nullopt, &r);
    if (tp.pixel)
      r += "," + Num(tp.pixel->x) + "," + Num(tp.pixel->y);
    else
      r += ",,";
  }
  for (const auto& name : points) AppendVec(point(name).raw_m, &r);
  char cpu[32];
  std::snprintf(cpu, sizeof cpu, ",%.4f,", f.cpu_ms);
  r += cpu;
  if (haptic_s) r += Num(*haptic_s);
  return r + "\n";
}

TrackSession::TrackSession(const TrackerOptions& tracker, const TrackOutputOptions& outputs,
                           const Calibration& calib, const fs::path& folder)
    : outputs_(outputs),
      folder_(folder),
      table_(MakeDepthTable(calib)),
      tracker_(MakeTracker(calib, tracker)) {
  names_ = tracker_->PointNames();
  csv_.open(folder / "track.csv");
  if (!csv_) throw IoError((folder / "track.csv").string() + ": cannot open for writing");
  csv_ << TrackCsvHeader(names_);
  if (outputs.overlay) {
    if (!video_.Open(folder / "overlay.avi", "MJPG", 30.0,
                     cv::Size(calib.depth_camera.width, calib.depth_camera.height)))
      throw IoError((folder / "overlay.avi").string() + ": OpenCV cannot write MJPEG video");
  }
  if (outputs.overlay_png_every > 0) fs::create_directories(folder / "overlay");
}

TrackSession::~TrackSession() = default;

const TrackFrame& TrackSession::Process(
    const DepthFrame& frame, bool want_overlay,
    const std::function<std::optional<double>(const TrackFrame&)>& haptic_time) {
  last_ = tracker_->Process(frame);
  csv_ << TrackCsvRow(last_, names_, haptic_time ? haptic_time(last_) : std::nullopt);
  cpu_.push_back(last_.cpu_ms);
  ++summary_.status_counts[ToString(last_.status)];
  if (last_.status == TrackStatus::kTracked) {
    ++summary_.hand_counts[HandName(last_.chirality)];
    if (last_.chirality != 0) summary_.last_hand = HandName(last_.chirality);
  }
  if (const std::string& why = tracker_->last_observation().rejected; !why.empty())
    ++summary_.rejected_counts[why];
  const int64_t index = summary_.frames++;
  const RawFrame& raw = frame.raw();
  if (index < kGravityFrames && raw.accel && !summary_.accelerometer)
    summary_.accelerometer = raw.accel;
  const bool png = outputs_.overlay_png_every > 0 && index % outputs_.overlay_png_every == 0;
  if (outputs_.overlay || png || want_overlay) {
    overlay_ = DrawTrackingOverlay(frame.depth(), tracker_->last_observation(), last_);
    if (outputs_.overlay) video_.Write(overlay_);
    if (png) {
      char name[48];
      std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(raw.index));
      if (!media::WriteImage(folder_ / "overlay" / name, overlay_))
        throw IoError((folder_ / "overlay" / name).string() + ": cannot write PNG");
    }
  }
  return last_;
}

void TrackSession::Skip(int64_t index, const std::string& error) {
  summary_.skipped.emplace_back(index, error);
}

TrackSummary TrackSession::Finish() {
  csv_.close();
  if (!csv_) throw IoError((folder_ / "track.csv").string() + ": write failed");
  video_.Close();
  if (!cpu_.empty()) {
    const std::vector<double> q = Percentiles(cpu_, {0.5, 0.99});
    summary_.cpu_ms_median = q[0], summary_.cpu_ms_p99 = q[1];
  }
  return summary_;
}

void TrackAll(FrameSource* source, bool skip_bad_frames, const std::string& progress_name,
              TrackSession* session,
              const std::function<void(const DepthFrame&, const TrackFrame&)>& each) {
  Progress progress(progress_name, source->FrameCount().value_or(0));
  RawFrame frame;
  for (int64_t index = 0;; ++index) {
    ThrowIfInterrupted();
    try {
      if (!source->Next(&frame)) break;
    } catch (const DataError& e) {
      if (!skip_bad_frames) throw;
      session->Skip(index, e.what());
      continue;
    }
    const DepthFrame depth(frame, session->table());
    const TrackFrame& tracked = session->Process(depth);
    if (each) each(depth, tracked);
    progress.Advance();
  }
  progress.Finish();
}

}  // namespace depthgrasp
