#include "pipeline/pen.h"

#include <chrono>
#include <cstdio>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/output.h"
#include "pipeline/recording_calibration.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool PenRunOptions::Check(std::string* error) const {
  OptionCheck c("pen", error);
  c.Required("input", input.string())
      .Required("output", output.string())
      .That(tracker.kind == "closest", "tracker.kind", tracker.kind,
            "the pen follows the closest point")
      .Nested(c.ok() && recording.Check(error))
      .Nested(c.ok() && tracker.Check(error))
      .Nested(c.ok() && pen.Check(error));
  return c.ok();
}

nlohmann::json PenRunOptions::ToJson() const {
  return {{"input", input.string()},
          {"calibration", calibration},
          {"output", output.string()},
          {"truth", OptionalJson(truth.string())},
          {"skip_bad_frames", skip_bad_frames},
          {"pen", pen.ToJson()},
          {"tracker", tracker.ToJson()}};
}

PenSummary RunPen(const PenRunOptions& o) {
  CommandOutput out("pen", o);
  auto source = OpenRecording(o.input, o.recording);
  const Calibration calib = CalibrationForRecording(o.calibration, *source);
  TrackSession session(o.tracker, {}, calib, out.dir());
  PenRun pen(o.pen, calib, o.truth);
  TrackAll(source.get(), o.skip_bad_frames, "pen", &session,
           [&](const DepthFrame& frame, const TrackFrame& tracked) {
             pen.Add(frame, tracked, session.tracker().last_depth());
           });
  const TrackSummary track = session.Finish();
  if (track.frames == 0) throw DataError({o.input.string()}, "no frame could be read");
  PenSummary summary = pen.Finish(out.dir());
  summary.track = track;
  WriteCalibration(out.dir() / "calibration.yaml", calib);
  summary.seconds = out.seconds();
  summary.track.seconds = summary.seconds;
  out.Commit({{"source", source->Describe()}, {"summary", summary.ToJson()}});
  return summary;
}

}  // namespace depthgrasp
