#include "pipeline/pen.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/media.h"
#include "core/output.h"

namespace fs = std::filesystem;

namespace depthgrasp {
namespace {

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw IoError(path.string() + ": write failed");
}

}  // namespace

TrackerOptions PenRunOptions::PenTrackerDefaults() {
  TrackerOptions t;
  t.kind = "closest";
  t.closest_pixels = 20;
  t.closest_min_blob_m2 = 1.5e-4;  // a fingertip seen end-on shows about 2.4 cm2
  t.kalman.measurement_sigma_m = 0.002;
  t.kalman.accel_noise = 4.0;
  return t;
}

bool PenRunOptions::Check(std::string* error) const {
  OptionCheck c("pen", error);
  c.Required("input", input.string())
      .Required("calibration", calibration)
      .Required("output", output.string())
      .That(tracker.kind == "closest", "tracker.kind", tracker.kind,
            "the pen follows the closest point")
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

PenSummary RunPen(const PenRunOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  CheckOutputFree(o.output, o.overwrite);
  const Calibration calib = LoadCalibration(o.calibration);
  std::optional<CsvTable> truth;
  if (!o.truth.empty()) truth = CsvTable::Read(o.truth);
  auto source = OpenRecording(o.input, o.recording);
  StagedOutputDir out(o.output, o.overwrite);
  TrackSession session(o.tracker, {}, calib, out.staging());
  PenSession pen(o.pen, calib.depth_camera);
  cv::Mat1f scene_depth;  // the first frame's, drawn faintly under the strokes
  TrackAll(source.get(), o.skip_bad_frames, "pen", &session,
           [&](const RawFrame& frame, const TrackFrame& tracked) {
             pen.Add(tracked, session.tracker().last_depth());
             if (scene_depth.empty())
               scene_depth = FrameDepth(frame, DepthTable(*calib.depth_model));
           });
  PenSummary summary;
  summary.track = session.Finish();
  if (summary.track.frames == 0) throw DataError({o.input.string()}, "no frame could be read");
  const std::vector<Stroke>& strokes = pen.Finish();
  summary.frames = summary.track.frames;
  summary.strokes = static_cast<int>(strokes.size());
  for (const Stroke& s : strokes) {
    summary.pen_points += static_cast<int64_t>(s.points.size());
    summary.ink_m += s.length_m;
  }
  summary.zones = pen.ZoneSummary();
  if (truth) summary.score = ScorePen(strokes, *truth, o.pen, calib.depth_camera);
  WriteText(out.staging() / "strokes.csv", StrokesCsv(strokes));
  if (!o.pen.zones.empty()) WriteText(out.staging() / "zones.csv", ZonesCsv(pen.zone_samples()));
  const cv::Mat3b drawing = DrawStrokes(strokes, scene_depth, calib.depth_camera, o.pen);
  const cv::Mat3b background = DrawStrokes({}, scene_depth, calib.depth_camera, o.pen);
  if (!media::WriteImage(out.staging() / "drawing.png", drawing) ||
      !media::WriteImage(out.staging() / "background.png", background))
    throw IoError((o.output / "drawing.png").string() + ": cannot write PNG");
  WriteText(out.staging() / "drawing.svg",
            StrokesSvg(strokes, calib.depth_camera, "background.png"));
  WriteCalibration(out.staging() / "calibration.yaml", calib);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.track.seconds = summary.seconds;
  nlohmann::json j = SummaryHeader("pen", o.ToJson());
  j["source"] = source->Describe();
  j["summary"] = summary.ToJson();
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return summary;
}

}  // namespace depthgrasp
