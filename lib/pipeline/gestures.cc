#include "pipeline/gestures.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/progress.h"
#include "core/serial.h"
#include "tracking/session.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool GesturesRunOptions::Check(std::string* error) const {
  OptionCheck c("gestures", error);
  c.That(input.empty() != track.empty(), "input", input.string(),
         "give exactly one of a recording (-i) or a track folder (-t)")
      .That(input.empty() || !calibration.empty(), "calibration", calibration,
            "required with a recording")
      .Required("output", output.string())
      .Gt("baud", baud, 0)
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
                      {"motors",
                       {{"left_port", motors.left_port},
                        {"right_port", motors.right_port},
                        {"power", motors.power}}}};
  if (!input.empty()) j["tracker"] = tracker.ToJson();
  return j;
}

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

GesturesSummary RunGestures(const GesturesRunOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  CheckOutputFree(o.output, o.overwrite);
  std::optional<CsvTable> labels;
  if (!o.labels.empty()) labels = CsvTable::Read(o.labels);
  std::unique_ptr<SerialPort> nxt;
  if (!o.nxt.empty()) nxt = std::make_unique<SerialPort>(o.nxt, o.baud);
  StagedOutputDir out(o.output, o.overwrite);
  GestureRecognizer recognizer(o.gestures);
  GesturesSummary s;
  double fps = o.recording.fps;
  auto feed = [&](const GestureInput& in) {
    ++s.frames;
    if (const auto e = recognizer.Add(in)) {
      ++s.commands[e->command];
      if (nxt) nxt->Write(NxtCommandTelegrams(e->command, o.motors));
    }
  };
  if (!o.track.empty()) {
    const CsvTable t = CsvTable::Read(o.track / "track.csv");
    if (!t.Has("palm_center_x"))
      throw DataError({t.path()}, "no palm_center columns: gestures need the hand tracker's track");
    Progress progress("gestures", static_cast<int64_t>(t.rows()));
    for (size_t r = 0; r < t.rows(); ++r) {
      ThrowIfInterrupted();
      feed(GestureInputFrom(t, r));
      progress.Advance();
    }
    progress.Finish();
  } else {
    const Calibration calib = LoadCalibration(o.calibration);
    TrackerOptions tracker = o.tracker;
    tracker.kind = "hand";
    auto source = OpenRecording(o.input, o.recording);
    TrackSession session(tracker, {}, calib, out.staging());
    TrackAll(source.get(), o.skip_bad_frames, "gestures", &session,
             [&](const RawFrame&, const TrackFrame& tracked) { feed(GestureInputFrom(tracked)); });
    session.Finish();
    WriteCalibration(out.staging() / "calibration.yaml", calib);
  }
  if (s.frames == 0) throw DataError({(o.track.empty() ? o.input : o.track).string()}, "no frames");
  if (nxt && !nxt->Drain(2.0)) throw IoError("serial " + o.nxt + ": the NXT took no bytes for 2 s");
  s.motions = recognizer.motions();
  s.rejections = recognizer.rejections();
  if (nxt) s.telegrams_sent = nxt->sent(), s.telegrams_dropped = nxt->dropped();
  if (labels) s.score = ScoreGestures(recognizer.events(), *labels, s.frames, fps);
  {
    std::ofstream csv(out.staging() / "events.csv", std::ios::binary);
    csv << GestureEventsCsv(recognizer.events());
    if (!csv) throw IoError((o.output / "events.csv").string() + ": write failed");
  }
  {
    std::ofstream csv(out.staging() / "motions.csv", std::ios::binary);
    csv << GestureMotionsCsv(recognizer.motion_log());
    if (!csv) throw IoError((o.output / "motions.csv").string() + ": write failed");
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json j = SummaryHeader("gestures", o.ToJson());
  j["summary"] = s.ToJson();
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return s;
}

}  // namespace depthgrasp
