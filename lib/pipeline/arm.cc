#include "pipeline/arm.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/progress.h"
#include "pipeline/recording_calibration.h"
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
    const int64_t f = t.Integer(r, frame, 0, kMaxFrame);
    const auto d = static_cast<uint32_t>(t.Integer(r, ts, 0, UINT32_MAX));
    const double s = t.Finite(r, tcol);
    pacer->Wait(s);
    arm->Follow(f, d, s, t.Point3(r, o.point));
    progress.Advance();
  }
  progress.Finish();
}

void FollowRecording(const ArmRunOptions& o, const fs::path& staging, ArmRun* arm, Pacer* pacer) {
  auto source = OpenRecording(o.input, o.recording);
  const Calibration calib = CalibrationForRecording(o.calibration, *source);
  TrackSession session(ArmTracker(o.tracker, o.point, calib), {}, calib, staging);
  TrackAll(source.get(), /*skip_bad_frames=*/false, "arm", &session,
           [&](const DepthFrame&, const TrackFrame& f) {
             pacer->Wait(f.t_s);
             arm->Add(f, o.point);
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
    const int64_t f = t.Integer(r, frame, 0, kMaxFrame);
    const double s = tcol >= 0 ? t.Finite(r, tcol) : static_cast<double>(f) / o.recording.fps;
    const uint32_t d = ts >= 0
                           ? static_cast<uint32_t>(t.Integer(r, ts, 0, UINT32_MAX))
                           : static_cast<uint32_t>(static_cast<uint64_t>(f) * kDeviceTicksPerFrame);
    const auto sh = t.Point3(r, "shoulder"), el = t.Point3(r, "elbow"), ha = t.Point3(r, "hand");
    pacer->Wait(s);
    if (!sh || !el || !ha) {
      arm->Follow(f, d, s, std::nullopt);  // hold
      continue;
    }
    cv::Vec3d down(0, 1, 0);  // the camera's y: down for a level sensor
    if (torso) {
      const auto neck = t.Point3(r, "neck"), hip = t.Point3(r, "hip");
      if (neck && hip && cv::norm(*hip - *neck) > 0) down = *hip - *neck;
    }
    arm->Mirror(f, d, s, AnglesFromJoints(*sh, *el, *ha, down));
  }
}

}  // namespace

bool ArmRunOptions::Check(std::string* error) const {
  OptionCheck c("arm", error);
  const int sources = !track.empty() + !input.empty() + !joints.empty();
  c.That(sources == 1, "track", track.string(),
         "give exactly one of a track folder, a recording or a joints CSV")
      .Required("output", output.string())
      .Required("point", point)
      .Gt("baud", baud, 0)
      .Nested(c.ok() && recording.Check(error))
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

ArmSummary RunArm(const ArmRunOptions& o) {
  CommandOutput out("arm", o);
  const ArmCalibration servos =
      o.servo_calibration.empty() ? ArmCalibration{} : ArmCalibration::Read(o.servo_calibration);
  ArmRun run(o.arm, servos, o.serial, o.baud);
  Pacer pacer(o.realtime || run.has_link());
  if (!o.track.empty())
    FollowTrack(o, &run.session(), &pacer);
  else if (!o.input.empty())
    FollowRecording(o, out.dir(), &run, &pacer);
  else
    MirrorJoints(o, &run.session(), &pacer);
  if (run.session().rows().empty())
    throw DataError({(o.track.empty() ? o.input : o.track).string()}, "no frames");
  ArmSummary s = run.Finish(out.dir());
  s.seconds = out.seconds();
  out.Commit({{"servo_calibration", servos.ToJson()}, {"summary", s.ToJson()}});
  return s;
}

}  // namespace depthgrasp
