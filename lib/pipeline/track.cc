#include "pipeline/track.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/files.h"
#include "core/output.h"
#include "pipeline/recording_calibration.h"
#include "tracking/overlay.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool TrackOptions::Check(std::string* error) const {
  OptionCheck c("track", error);
  c.Required("input", input.string())
      .Required("output", output.string())
      .Ge("overlay_png_every", outputs.overlay_png_every, 0)
      .Nested(c.ok() && recording.Check(error))
      .Nested(c.ok() && tracker.Check(error));
  return c.ok();
}

nlohmann::json TrackOptions::ToJson() const {
  return {{"input", input.string()},
          {"calibration", calibration},
          {"output", output.string()},
          {"overlay", outputs.overlay},
          {"overlay_png_every", outputs.overlay_png_every},
          {"skip_bad_frames", skip_bad_frames},
          {"recording", recording.ToJson()},
          {"tracker", tracker.ToJson()}};
}

TrackSummary RunTrack(const TrackOptions& o) {
  CommandOutput out("track", o);
  auto source = OpenRecording(o.input, o.recording);
  std::vector<std::string> calibration_warnings;
  const Calibration calib = CalibrationForRecording(o.calibration, *source, &calibration_warnings);
  TrackSession session(o.tracker, o.outputs, calib, out.dir());
  TrackAll(source.get(), o.skip_bad_frames, "track", &session);
  TrackSummary summary = session.Finish();
  if (summary.frames == 0) throw DataError({o.input.string()}, "no frame could be read");
  summary.source_warnings = calibration_warnings;
  for (const std::string& w : source->Warnings()) summary.source_warnings.push_back(w);
  summary.seconds = out.seconds();
  WriteCalibration(out.dir() / "calibration.yaml", calib);
  out.Commit({{"source", source->Describe()}, {"summary", summary.ToJson()}});
  return summary;
}

bool EvaluateOptions::Check(std::string* error) const {
  return OptionCheck("evaluate", error)
      .Required("track", track.string())
      .That(groundtruth.empty() != labels.empty(), "groundtruth",
            groundtruth.string() + (labels.empty() ? "" : " and labels " + labels.string()),
            "expected one of groundtruth (3D truth) and labels (2D pixel labels)")
      .That(input.empty() || !labels.empty(), "input", input.string(),
            "the recording is read only with labels")
      .Required("output", output.string())
      .That(fs::absolute(output) != fs::absolute(track), "output", output.string(),
            "must differ from the track folder")
      .ok();
}

nlohmann::json EvaluateOptions::ToJson() const {
  return {{"track", track.string()},
          {"groundtruth", groundtruth.string()},
          {"labels", labels.string()},
          {"input", input.string()}};
}

namespace {

// The labels scored in pixels, and as a ground-truth table through the depth
// at the labelled pixels of the recording the track was made from.
CsvTable LabelsAsGroundTruth(const EvaluateOptions& o, const CsvTable& track,
                             const Calibration& calib, LabelScore* score) {
  const PixelLabels labels = PixelLabels::Read(o.labels);
  fs::path input = o.input;
  // The recording is read as the track read it (its unit, clock and topic).
  RecordingOptions recording;
  const fs::path summary = o.track / "summary.json";
  if (input.empty() || fs::exists(summary)) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadFileBytes(summary));
      if (input.empty()) input = j.at("options").at("input").get<std::string>();
      if (j["options"].contains("recording"))
        recording = RecordingOptions::FromJson(j["options"]["recording"]);
    } catch (const nlohmann::json::exception& e) {
      throw DataError({summary.string()},
                      std::string("options.input (the recording): ") + e.what() + "; give --input");
    }
  }
  const std::unique_ptr<FrameSource> source = OpenRecording(input, recording);
  if (!source->SupportsRandomAccess())
    throw UsageError("input: " + input.string() +
                     " cannot be read frame by frame; labels need a fakenect or PGM recording");
  const DepthTable table = MakeDepthTable(calib);
  std::string text;
  *score = ScoreLabels(
      track, labels, calib.depth_camera,
      [&](int64_t frame) {
        cv::Mat1f z;
        BackProjector::FrameToDepth(source->Read(frame), table, &z);
        return z;
      },
      &text);
  return CsvTable::Parse(text, o.labels.string() + " (through the depth at the labels)");
}

}  // namespace

Evaluation RunEvaluate(const EvaluateOptions& o, LabelScore* labels_score) {
  CommandOutput out("evaluate", o, {"evaluation.json", true});
  const CsvTable track = CsvTable::Read(o.track / "track.csv");
  const Calibration calib = ReadCalibration(o.track / "calibration.yaml");
  LabelScore label_score;
  const CsvTable gt = o.labels.empty() ? CsvTable::Read(o.groundtruth)
                                       : LabelsAsGroundTruth(o, track, calib, &label_score);
  std::vector<ErrorRow> rows;
  const Evaluation ev = EvaluateTrack(track, gt, calib.depth_camera, &rows);
  {
    std::ofstream csv(out.dir() / "errors.csv");
    csv << "frame,point,gt_z_m,error_3d_mm,error_2d_px,raw_error_3d_mm\n";
    for (const auto& r : rows) {
      csv << r.frame << "," << r.point << "," << r.gt_z_m << "," << r.error_3d_mm << ","
          << r.error_2d_px << ",";
      if (std::isfinite(r.raw_error_3d_mm)) csv << r.raw_error_3d_mm;
      csv << "\n";
    }
    if (!csv) throw IoError("errors.csv: write failed");
  }
  if (!media::WriteImage(out.dir() / "errors.png", DrawErrorTraces(rows, ev.frames)))
    throw IoError((o.output / "errors.png").string() + ": cannot write PNG");
  nlohmann::json sections = {{"evaluation", ev.ToJson()}};
  if (!o.labels.empty()) {
    sections["labels"] = label_score.ToJson();
    if (labels_score) *labels_score = label_score;
  }
  out.Commit(sections);
  return ev;
}

}  // namespace depthgrasp
