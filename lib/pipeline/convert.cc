#include "pipeline/convert.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "camera/registration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/parallel.h"
#include "core/progress.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool ConvertOptions::Check(std::string* error) const {
  OptionCheck c("convert", error);
  c.Required("input", input.string())
      .Required("calibration", calibration)
      .Required("output", output.string())
      .Ge("first_frame", first_frame, static_cast<decltype(first_frame)>(0))
      .That(end_frame < 0 || end_frame > first_frame, "frames",
            std::to_string(first_frame) + ":" + std::to_string(end_frame), "range is empty")
      .Ge("jobs", jobs, 0)
      .Gt("fps", recording.fps, 0.0)
      .That(exr_compression == "zip" || exr_compression == "none", "exr_compression",
            exr_compression, "expected zip or none")
      .That(!(color && format == CloudFormat::kExr), "color", color,
            "EXR output holds depth and XYZ only; use pcd or ply");
  return c.ok();
}

nlohmann::json ConvertOptions::ToJson() const {
  return {{"input", input.string()},
          {"calibration", calibration},
          {"output", output.string()},
          {"format", ToString(format)},
          {"first_frame", first_frame},
          {"end_frame", end_frame},
          {"organized", organized},
          {"color", color},
          {"binary", binary},
          {"exr_compression", exr_compression},
          {"jobs", jobs},
          {"overwrite", overwrite},
          {"skip_bad_frames", skip_bad_frames},
          {"byte_order", recording.byte_order == ByteOrderMode::kAuto  ? "auto"
                         : recording.byte_order == ByteOrderMode::kBig ? "big"
                                                                       : "little"},
          {"raw_layout", recording.raw_layout ? ToString(*recording.raw_layout) : "auto"},
          {"fps", recording.fps}};
}

std::string ConvertSummary::BriefReport() const {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "convert %s: %lld frames written, %zu skipped, %lld points, invalid pixels %.1f %%, "
      "depth %.3f..%.3f m, %.2f s (%.1f frames/s)",
      termination.c_str(), static_cast<long long>(frames_written), skipped.size(),
      static_cast<long long>(points_written), 100.0 * invalid_pixel_share, depth_min_m, depth_max_m,
      seconds, seconds > 0 ? frames_written / seconds : 0.0);
  return buf;
}

nlohmann::json ConvertSummary::ToJson() const {
  nlohmann::json skipped_json = nlohmann::json::array();
  for (const auto& s : skipped) skipped_json.push_back({{"frame", s.frame}, {"error", s.error}});
  return {{"termination", termination},
          {"source", source_description},
          {"frames_in_source", frames_in_source},
          {"frames_written", frames_written},
          {"frames_without_color", frames_without_color},
          {"frames_skipped", skipped.size()},
          {"skipped", skipped_json},
          {"points_written", points_written},
          {"invalid_pixel_share", invalid_pixel_share},
          {"depth_min_m", depth_min_m},
          {"depth_max_m", depth_max_m},
          {"seconds", seconds}};
}

void ParseFrameRange(const std::string& text, int64_t* first, int64_t* end) {
  const size_t colon = text.find(':');
  auto parse = [&](const std::string& s, int64_t fallback) -> int64_t {
    if (s.empty()) return fallback;
    size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(s, &used);
    } catch (...) {
      used = 0;
    }
    if (used != s.size() || v < 0)
      throw UsageError("frames = '" + text + "': expected A:B with A, B >= 0");
    return v;
  };
  if (colon == std::string::npos) {
    *first = parse(text, 0);
    *end = *first + 1;
    return;
  }
  *first = parse(text.substr(0, colon), 0);
  *end = parse(text.substr(colon + 1), -1);
  if (*end >= 0 && *end <= *first)
    throw UsageError("frames = '" + text + "': range is empty (B is exclusive)");
}

namespace {
struct FrameStats {
  int64_t invalid = 0, pixels = 0, points = 0;
  float zmin = std::numeric_limits<float>::infinity(),
        zmax = -std::numeric_limits<float>::infinity();
  bool colored = false;
};

FrameStats ConvertOne(const RawFrame& frame, const Calibration& calib,
                      const BackProjector& projector, const DepthTable& table,
                      const ConvertOptions& options, const fs::path& dir) {
  if (frame.depth.rows != calib.depth_camera.height || frame.depth.cols != calib.depth_camera.width)
    throw DataError({frame.depth_file, frame.index},
                    "depth image is " + std::to_string(frame.depth.cols) + "x" +
                        std::to_string(frame.depth.rows) +
                        " but the calibration's depth camera is " +
                        std::to_string(calib.depth_camera.width) + "x" +
                        std::to_string(calib.depth_camera.height));
  // Kept per worker thread: a fresh 3.7 MB image every frame costs its page faults.
  thread_local cv::Mat3f xyz;
  if (frame.encoding == DepthEncoding::kRaw11) {
    projector.RawToXyz(frame.depth, table, &xyz);
  } else {
    cv::Mat1f z;
    BackProjector::FrameToDepth(frame, table, &z);
    projector.DepthToXyz(z, &xyz);
  }
  FrameStats st;
  st.pixels = static_cast<int64_t>(xyz.total());
  cv::Mat3b colors;
  if (options.color && !frame.rgb.empty()) {
    const ColorizeResult c = ColorizeCloud(xyz, frame.rgb, *calib.rgb_camera, calib.depth_camera,
                                           calib.depth_from_rgb.Inverse());
    colors = c.rgb;
    st.colored = true;
  }
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06lld%s", static_cast<long long>(frame.index),
                Extension(options.format));
  const CloudStats cloud =
      WriteCloud(dir / name, options.format, xyz, colors,
                 {options.organized, options.binary, options.exr_compression == "zip"});
  st.points = cloud.valid;
  st.invalid = st.pixels - cloud.valid;
  st.zmin = cloud.z_min;
  st.zmax = cloud.z_max;
  return st;
}
}  // namespace

ConvertSummary RunConvert(const ConvertOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  CheckOutputFree(options.output, options.overwrite);

  const Calibration calib = LoadCalibration(options.calibration);
  if (options.color && !calib.rgb_camera)
    throw UsageError("color: the calibration " + options.calibration + " has no rgb_camera");
  RecordingOptions recording = options.recording;
  recording.load_rgb = options.color;  // RGB images are read only to colour the points
  recording.load_accel = false;        // clouds carry no gravity: a bad reading is only counted
  std::unique_ptr<FrameSource> source = OpenRecording(options.input, recording);

  ConvertSummary summary;
  summary.source_description = source->Describe();
  summary.frames_in_source = source->FrameCount().value_or(-1);

  const BackProjector projector(calib.depth_camera);
  const DepthTable table = MakeDepthTable(calib);
  StagedOutputDir out(options.output, options.overwrite);

  std::mutex mutex;
  double invalid_sum = 0;
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  auto record = [&](const FrameStats& st) {
    std::lock_guard<std::mutex> lock(mutex);
    ++summary.frames_written;
    summary.points_written += st.points;
    if (options.color && !st.colored) ++summary.frames_without_color;
    invalid_sum +=
        static_cast<double>(st.invalid) / static_cast<double>(std::max<int64_t>(st.pixels, 1));
    zmin = std::min(zmin, st.zmin);
    zmax = std::max(zmax, st.zmax);
  };
  auto handle_bad = [&](int64_t index, const DataError& e) {
    if (!options.skip_bad_frames) throw;
    std::lock_guard<std::mutex> lock(mutex);
    summary.skipped.push_back({index, e.what()});
  };

  if (source->SupportsRandomAccess()) {
    const int64_t count = *source->FrameCount();
    const int64_t end = options.end_frame < 0 ? count : std::min(options.end_frame, count);
    if (options.first_frame >= count)
      throw UsageError("frames: first frame " + std::to_string(options.first_frame) +
                       " is past the end (" + std::to_string(count) + " frames)");
    Progress progress("convert", end - options.first_frame);
    ParallelFor(end - options.first_frame, options.jobs, [&](int64_t k) {
      ThrowIfInterrupted();
      const int64_t index = options.first_frame + k;
      try {
        const RawFrame frame = source->Read(index);
        record(ConvertOne(frame, calib, projector, table, options, out.staging()));
      } catch (const DataError& e) {
        handle_bad(index, e);
      }
      progress.Advance();
    });
    progress.Finish();
  } else {
    Progress progress("convert", 0);
    RawFrame frame;
    for (int64_t index = 0;; ++index) {
      ThrowIfInterrupted();
      if (options.end_frame >= 0 && index >= options.end_frame) break;
      try {
        if (!source->Next(&frame)) break;
        if (index < options.first_frame) continue;
        record(ConvertOne(frame, calib, projector, table, options, out.staging()));
      } catch (const DataError& e) {
        handle_bad(index, e);
      }
      progress.Advance();
    }
    progress.Finish();
  }
  std::sort(summary.skipped.begin(), summary.skipped.end(),
            [](const SkippedFrame& a, const SkippedFrame& b) { return a.frame < b.frame; });
  if (summary.frames_written == 0)
    throw DataError(
        {options.input.string()},
        "no frame could be converted" +
            (summary.skipped.empty() ? std::string() : ": " + summary.skipped.front().error));
  summary.invalid_pixel_share = invalid_sum / static_cast<double>(summary.frames_written);
  summary.depth_min_m = std::isfinite(zmin) ? zmin : 0.0;
  summary.depth_max_m = std::isfinite(zmax) ? zmax : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json j = SummaryHeader("convert", options.ToJson());
  j["summary"] = summary.ToJson();
  j["source_metadata"] = source->Metadata();
  j["calibration_provenance"] = calib.provenance;
  j["depth_model"] = calib.depth_model->Type();
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return summary;
}

}  // namespace depthgrasp
