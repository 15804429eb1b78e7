#include "pipeline/gestures.h"

#include <chrono>
#include <cstdio>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/progress.h"
#include "pipeline/recording_calibration.h"
#include "tracking/session.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool GesturesRunOptions::Check(std::string* error) const {
  OptionCheck c("gestures", error);
  c.That(input.empty() != track.empty(), "input", input.string(),
         "give exactly one of a recording (-i) or a track folder (-t)")
      .Required("output", output.string())
      .Gt("baud", baud, 0)
      .Nested(c.ok() && recording.Check(error))
      .Nested(c.ok() && gestures.Check(error))
      .Nested(c.ok() && motors.Check(error))
      .Nested(c.ok() && (input.empty() || tracker.Check(error)));
  return c.ok();
}

nlohmann::json GesturesRunOptions::ToJson() const {
  nlohmann::json j = {{"input", OptionalJson(input.string())},
                      {"track", OptionalJson(track.string())},
                      {"calibration", calibration},
                      {"output", output.string()},
                      {"labels", OptionalJson(labels.string())},
                      {"gestures", gestures.ToJson()},
                      {"nxt", OptionalJson(nxt)},
                      {"baud", baud},
                      {"motors", motors.ToJson()}};
  if (!input.empty()) j["tracker"] = tracker.ToJson();
  return j;
}

GesturesSummary RunGestures(const GesturesRunOptions& o) {
  CommandOutput out("gestures", o);
  GesturesRun run(o.gestures, o.motors, o.nxt, o.baud, o.labels, o.recording.fps);
  if (!o.track.empty()) {
    const CsvTable t = CsvTable::Read(o.track / "track.csv");
    if (!t.Has("palm_center_x"))
      throw DataError({t.path()}, "no palm_center columns: gestures need the hand tracker's track");
    Progress progress("gestures", static_cast<int64_t>(t.rows()));
    for (size_t r = 0; r < t.rows(); ++r) {
      ThrowIfInterrupted();
      run.Add(GestureInputFrom(t, r));
      progress.Advance();
    }
    progress.Finish();
  } else {
    auto source = OpenRecording(o.input, o.recording);
    const Calibration calib = CalibrationForRecording(o.calibration, *source);
    TrackerOptions tracker = o.tracker;
    tracker.kind = "hand";
    TrackSession session(tracker, {}, calib, out.dir());
    TrackAll(
        source.get(), o.skip_bad_frames, "gestures", &session,
        [&](const DepthFrame&, const TrackFrame& tracked) { run.Add(GestureInputFrom(tracked)); });
    session.Finish();
    WriteCalibration(out.dir() / "calibration.yaml", calib);
  }
  GesturesSummary s = run.Finish(out.dir());
  if (s.frames == 0) throw DataError({(o.track.empty() ? o.input : o.track).string()}, "no frames");
  s.seconds = out.seconds();
  out.Commit({{"summary", s.ToJson()}});
  return s;
}

}  // namespace depthgrasp
