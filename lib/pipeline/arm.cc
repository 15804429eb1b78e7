#include "pipeline/arm.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/output.h"
#include "core/progress.h"
#include "core/serial.h"
#include "tracking/session.h"

namespace fs = std::filesystem;

namespace depthgrasp {
namespace {

// Sleeps until t_s after the run's start when pacing.
class Pacer {
 public:
  explicit Pacer(bool on) : on_(on) {}
  void Wait(double t_s) {
    if (!on_) return;
    if (!started_) started_ = true, t0_ = t_s, start_ = std::chrono::steady_clock::now();
    std::this_thread::sleep_until(start_ +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(t_s - t0_)));
  }

 private:
  bool on_, started_ = false;
  double t0_ = 0;
  std::chrono::steady_clock::time_point start_;
};

void FollowTrack(const ArmRunOptions& o, ArmSession* arm, Pacer* pacer) {
  const CsvTable t = CsvTable::Read(o.track / "track.csv");
  if (!t.Has(o.point + "_x"))
    throw DataError({t.path()}, "no point '" + o.point + "' (columns " + o.point +
                                    "_x, _y, _z); use --point with one of the track's points");
  const int frame = t.Column("frame"), ts = t.Column("device_ts"), tcol = t.Column("t_s");
  Progress progress("arm", static_cast<int64_t>(t.rows()));
  for (size_t r = 0; r < t.rows(); ++r) {
    ThrowIfInterrupted();
    const double f = t.Number(r, frame), d = t.Number(r, ts), s = t.Number(r, tcol);
    if (!std::isfinite(f) || !std::isfinite(d) || !std::isfinite(s))
      throw DataError({t.path()}, "line " + std::to_string(r + 2) +
                                      ": frame, device_ts and t_s must be numbers");
    pacer->Wait(s);
    arm->Follow(static_cast<int64_t>(f), static_cast<uint32_t>(d), s, t.Point3(r, o.point));
    progress.Advance();
  }
  progress.Finish();
}

void FollowRecording(const ArmRunOptions& o, const fs::path& staging, ArmSession* arm,
                     Pacer* pacer) {
  const Calibration calib = LoadCalibration(o.calibration);
  TrackerOptions tracker = o.tracker;
  tracker.kind = o.point == "closest" ? "closest" : "hand";
  auto source = OpenRecording(o.input, o.recording);
  TrackSession session(tracker, {}, calib, staging);
  if (std::find(session.tracker().PointNames().begin(), session.tracker().PointNames().end(),
                o.point) == session.tracker().PointNames().end())
    throw UsageError("--point '" + o.point +
                     "': the hand tracker reports thumb_tip, index_tip, "
                     "middle_tip, ring_tip, pinky_tip, palm_center, wrist_radial, wrist_ulnar; "
                     "closest follows the nearest point");
  TrackAll(source.get(), /*skip_bad_frames=*/false, "arm", &session,
           [&](const RawFrame&, const TrackFrame& f) {
             pacer->Wait(f.t_s);
             const auto it = f.points.find(o.point);
             arm->Follow(f.frame, f.device_ts, f.t_s,
                         it != f.points.end() ? it->second.filtered_m : std::nullopt);
           });
  session.Finish();
  WriteCalibration(staging / "calibration.yaml", calib);
}

void MirrorJoints(const ArmRunOptions& o, ArmSession* arm, Pacer* pacer) {
  const CsvTable t = CsvTable::Read(o.joints);
  for (const char* p : {"shoulder", "elbow", "hand"})
    if (!t.Has(std::string(p) + "_x"))
      throw DataError({t.path()}, std::string("missing columns ") + p + "_x, " + p + "_y, " + p +
                                      "_z (expected frame and shoulder, elbow, hand positions)");
  const int frame = t.Column("frame");
  const bool torso = t.Has("neck_x") && t.Has("hip_x");
  const int ts = t.Has("device_ts") ? t.Column("device_ts") : -1;
  const int tcol = t.Has("t_s") ? t.Column("t_s") : -1;
  for (size_t r = 0; r < t.rows(); ++r) {
    ThrowIfInterrupted();
    const double f = t.Number(r, frame);
    if (!std::isfinite(f))
      throw DataError({t.path()}, "line " + std::to_string(r + 2) + ": frame must be a number");
    const double s = tcol >= 0 ? t.Number(r, tcol) : f / o.recording.fps;
    const uint32_t d = ts >= 0 ? static_cast<uint32_t>(t.Number(r, ts))
                               : static_cast<uint32_t>(f * kDeviceTicksPerFrame);
    const auto sh = t.Point3(r, "shoulder"), el = t.Point3(r, "elbow"), ha = t.Point3(r, "hand");
    pacer->Wait(s);
    if (!sh || !el || !ha) {
      arm->Follow(static_cast<int64_t>(f), d, s, std::nullopt);  // hold
      continue;
    }
    cv::Vec3d down(0, 1, 0);  // the camera's y: down for a level sensor
    if (torso) {
      const auto neck = t.Point3(r, "neck"), hip = t.Point3(r, "hip");
      if (neck && hip && cv::norm(*hip - *neck) > 0) down = *hip - *neck;
    }
    arm->Mirror(static_cast<int64_t>(f), d, s, AnglesFromJoints(*sh, *el, *ha, down));
  }
}

}  // namespace

bool ArmRunOptions::Check(std::string* error) const {
  OptionCheck c("arm", error);
  const int sources = !track.empty() + !input.empty() + !joints.empty();
  c.That(sources == 1, "track", track.string(),
         "give exactly one of a track folder, a recording or a joints CSV")
      .That(input.empty() || !calibration.empty(), "calibration", calibration,
            "required with a recording")
      .Required("output", output.string())
      .Required("point", point)
      .Gt("baud", baud, 0)
      .Nested(c.ok() && arm.Check(error))
      .Nested(c.ok() && (input.empty() || tracker.Check(error)));
  return c.ok();
}

nlohmann::json ArmRunOptions::ToJson() const {
  nlohmann::json j = {{"track", OptionalJson(track.string())},
                      {"input", OptionalJson(input.string())},
                      {"joints", OptionalJson(joints.string())},
                      {"calibration", calibration},
                      {"output", output.string()},
                      {"point", point},
                      {"arm", arm.ToJson()},
                      {"servo_calibration", OptionalJson(servo_calibration.string())},
                      {"serial", OptionalJson(serial)},
                      {"baud", baud},
                      {"realtime", realtime || !serial.empty()}};
  if (!input.empty()) j["tracker"] = tracker.ToJson();
  return j;
}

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

ArmSummary RunArm(const ArmRunOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  CheckOutputFree(o.output, o.overwrite);
  const ArmCalibration servos =
      o.servo_calibration.empty() ? ArmCalibration{} : ArmCalibration::Read(o.servo_calibration);
  std::unique_ptr<SerialPort> port;
  if (!o.serial.empty()) port = std::make_unique<SerialPort>(o.serial, o.baud);
  StagedOutputDir out(o.output, o.overwrite);
  ArmSession arm(o.arm, servos, [&](const std::array<uint8_t, 2>& p) {
    if (port) port->Write({p[0], p[1]});
  });
  Pacer pacer(o.realtime || port);
  if (!o.track.empty())
    FollowTrack(o, &arm, &pacer);
  else if (!o.input.empty())
    FollowRecording(o, out.staging(), &arm, &pacer);
  else
    MirrorJoints(o, &arm, &pacer);
  if (arm.rows().empty())
    throw DataError({(o.track.empty() ? o.input : o.track).string()}, "no frames");
  if (port && !port->Drain(2.0))
    throw IoError("serial " + o.serial + ": the device took no bytes for 2 s");
  ArmSummary s;
  s.frames = static_cast<int64_t>(arm.rows().size());
  s.unreachable = arm.unreachable();
  s.shoulder_min_deg = s.elbow_min_deg = 180;
  for (const ArmRow& r : arm.rows()) {
    s.with_point += r.target_m.has_value();
    s.shoulder_min_deg = std::min(s.shoulder_min_deg, r.angles.shoulder_deg);
    s.shoulder_max_deg = std::max(s.shoulder_max_deg, r.angles.shoulder_deg);
    s.elbow_min_deg = std::min(s.elbow_min_deg, r.angles.elbow_deg);
    s.elbow_max_deg = std::max(s.elbow_max_deg, r.angles.elbow_deg);
  }
  if (port) s.packets_sent = port->sent(), s.packets_dropped = port->dropped();
  {
    std::ofstream csv(out.staging() / "angles.csv", std::ios::binary);
    csv << AnglesCsv(arm.rows());
    if (!csv) throw IoError((o.output / "angles.csv").string() + ": write failed");
  }
  if (!media::WriteImage(out.staging() / "angles.png", DrawAngleTraces(arm.rows())))
    throw IoError((o.output / "angles.png").string() + ": cannot write PNG");
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json j = SummaryHeader("arm", o.ToJson());
  j["servo_calibration"] = servos.ToJson();
  j["summary"] = s.ToJson();
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return s;
}

}  // namespace depthgrasp
