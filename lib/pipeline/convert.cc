#include "pipeline/convert.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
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
#include "io/tum.h"
#include "pipeline/recording_calibration.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool ConvertOptions::Check(std::string* error) const {
  OptionCheck c("convert", error);
  c.Required("input", input.string())
      .Required("output", output.string())
      .Ge("first_frame", first_frame, static_cast<decltype(first_frame)>(0))
      .That(end_frame < 0 || end_frame > first_frame, "frames",
            std::to_string(first_frame) + ":" + std::to_string(end_frame), "range is empty")
      .Ge("jobs", jobs, 0)
      .Gt("fps", recording.fps, 0.0)
      .That(exr_compression == "zip" || exr_compression == "none", "exr_compression",
            exr_compression, "expected zip or none")
      .That(!(color && format == CloudFormat::kExr), "color", color,
            "EXR output holds depth and XYZ only; use pcd or ply")
      .That(!(tum && (color || organized)), "format", "tum",
            "the TUM layout writes depth and colour images; --color and --organized are for clouds")
      .Nested(c.ok() && recording.Check(error));
  return c.ok();
}

nlohmann::json ConvertOptions::ToJson() const {
  return {{"input", input.string()},
          {"calibration", calibration},
          {"output", output.string()},
          {"format", tum ? "tum" : ToString(format)},
          {"tum_register", tum_register},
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
          {"seconds", seconds},
          {"warnings", warnings}};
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

// A frame of another size than the calibration's depth camera is bad data.
void CheckFrameFits(const RawFrame& frame, const PinholeCamera& camera) {
  if (frame.rows() != camera.height || frame.cols() != camera.width)
    throw DataError({frame.depth_file, frame.index},
                    "depth image is " + std::to_string(frame.cols()) + "x" +
                        std::to_string(frame.rows()) + " but the calibration's depth camera is " +
                        std::to_string(camera.width) + "x" + std::to_string(camera.height));
}

FrameStats ConvertOne(const RawFrame& frame, const Calibration& calib,
                      const BackProjector& projector, const DepthTable& table,
                      const ConvertOptions& options, const fs::path& dir) {
  CheckFrameFits(frame, calib.depth_camera);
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
  // With --color every cloud has colour fields: a point without a colour (the
  // frame has no RGB image, or the point is outside or hidden in it) is 0, 0, 0
  // with alpha 0, so that one folder holds one layout and black stays black.
  cv::Mat3b colors;
  cv::Mat1b has_color;
  if (options.color && !frame.rgb.empty()) {
    ColorizeResult c = ColorizeCloud(xyz, frame.rgb, *calib.rgb_camera, calib.depth_camera,
                                     calib.depth_from_rgb.Inverse());
    colors = c.rgb;
    has_color = c.has_color;
    st.colored = true;
  } else if (options.color) {
    colors = cv::Mat3b::zeros(xyz.rows, xyz.cols);
    has_color = cv::Mat1b::zeros(xyz.rows, xyz.cols);
  }
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06lld%s", static_cast<long long>(frame.index),
                Extension(options.format));
  const CloudStats cloud =
      WriteCloud(dir / name, options.format, xyz, colors,
                 {options.organized, options.binary, options.exr_compression == "zip"}, has_color);
  st.points = cloud.valid;
  st.invalid = st.pixels - cloud.valid;
  st.zmin = cloud.z_min;
  st.zmax = cloud.z_max;
  return st;
}
// One frame into the TUM layout: z in the depth camera, or registered to the
// RGB camera when `rgb_from_depth` is given.
FrameStats ConvertTumOne(const RawFrame& frame, const BackProjector& projector,
                         const DepthTable& table, const std::optional<PinholeCamera>& rgb_camera,
                         const Rigid3d& rgb_from_depth, TumWriter* writer) {
  CheckFrameFits(frame, projector.camera());
  cv::Mat1f z;
  BackProjector::FrameToDepth(frame, table, &z);
  if (rgb_camera) {
    cv::Mat3f xyz;
    projector.DepthToXyz(z, &xyz);
    z = RegisterDepthToRgb(xyz, *rgb_camera, rgb_from_depth);
  }
  std::optional<std::array<double, 3>> accel;
  if (frame.accel)
    accel = std::array<double, 3>{frame.accel->x / AccelSample::kCountsPerG * kStandardGravity,
                                  frame.accel->y / AccelSample::kCountsPerG * kStandardGravity,
                                  frame.accel->z / AccelSample::kCountsPerG * kStandardGravity};
  writer->Write(frame.host_s, z, frame.rgb, accel);
  FrameStats st;
  st.pixels = static_cast<int64_t>(z.total());
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const float d = z(v, u);
      if (!(std::isfinite(d) && d > 0)) continue;
      ++st.points;
      st.zmin = std::min(st.zmin, d);
      st.zmax = std::max(st.zmax, d);
    }
  st.invalid = st.pixels - st.points;
  return st;
}

std::unique_ptr<FrameSource> OpenForConvert(const ConvertOptions& options) {
  RecordingOptions recording = options.recording;
  // RGB images are read only to colour the points or for the TUM layout; clouds
  // carry no gravity, so there a bad accelerometer reading is only counted.
  recording.load_rgb = options.color || options.tum;
  recording.load_accel = options.tum;
  return OpenRecording(options.input, recording);
}

// Skipped frames in frame order; a run that wrote nothing is a failure.
void SortSkippedAndCheckWritten(const ConvertOptions& options, ConvertSummary* summary) {
  std::sort(summary->skipped.begin(), summary->skipped.end(),
            [](const SkippedFrame& a, const SkippedFrame& b) { return a.frame < b.frame; });
  if (summary->frames_written == 0)
    throw DataError(
        {options.input.string()},
        "no frame could be converted" +
            (summary->skipped.empty() ? std::string() : ": " + summary->skipped.front().error));
}

// What the user should know of a run: the calibration it fell back on, what the
// reader read past, frames without colour under --color.
std::vector<std::string> ConvertWarnings(const ConvertOptions& options,
                                         const ConvertSummary& summary,
                                         std::vector<std::string> calibration_warnings,
                                         const FrameSource& source) {
  std::vector<std::string> w = std::move(calibration_warnings);
  for (const std::string& s : source.Warnings()) w.push_back(s);
  if (options.color && summary.frames_without_color > 0)
    w.push_back(std::to_string(summary.frames_without_color) +
                " frame(s) had no RGB image: their clouds' points have no colour "
                "(0, 0, 0 with alpha 0)");
  return w;
}

// The TUM layout's writer, for the RGB camera where the depth is registered to
// it (`rgb`, set), else for the depth camera.
std::unique_ptr<TumWriter> MakeTumWriter(const ConvertOptions& options, const Calibration& calib,
                                         const fs::path& staging,
                                         std::optional<PinholeCamera>* rgb) {
  if (!options.tum) return nullptr;
  if (options.tum_register && calib.rgb_camera) *rgb = calib.rgb_camera;
  return std::make_unique<TumWriter>(
      staging, IntrinsicsOf(*rgb ? **rgb : calib.depth_camera, rgb->has_value()));
}

// Every frame of options' range through `each`, in parallel where the source
// reads frames at random; a bad frame goes to `bad` (called inside the catch,
// where it may rethrow).
void ConvertFrames(FrameSource* source, const ConvertOptions& options,
                   const std::function<void(const RawFrame&)>& each,
                   const std::function<void(int64_t, const DataError&)>& bad) {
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
        each(source->Read(index));
      } catch (const DataError& e) {
        bad(index, e);
      }
      progress.Advance();
    });
    progress.Finish();
    return;
  }
  Progress progress("convert", 0);
  RawFrame frame;
  for (int64_t index = 0;; ++index) {
    ThrowIfInterrupted();
    if (options.end_frame >= 0 && index >= options.end_frame) break;
    try {
      if (!source->Next(&frame)) break;
      if (index < options.first_frame) continue;
      each(frame);
    } catch (const DataError& e) {
      bad(index, e);
    }
    progress.Advance();
  }
  progress.Finish();
}

}  // namespace

ConvertSummary RunConvert(const ConvertOptions& options) {
  CommandOutput out("convert", options);
  std::unique_ptr<FrameSource> source = OpenForConvert(options);
  std::vector<std::string> calibration_warnings;
  const Calibration calib =
      CalibrationForRecording(options.calibration, *source, &calibration_warnings);
  if (options.color && !calib.rgb_camera)
    throw UsageError(
        "color: the calibration " +
        (options.calibration.empty() ? "the recording describes" : options.calibration) +
        " has no rgb_camera");

  ConvertSummary summary;
  summary.source_description = source->Describe();
  summary.frames_in_source = source->FrameCount().value_or(-1);

  const BackProjector projector(calib.depth_camera);
  const DepthTable table = MakeDepthTable(calib);
  const fs::path& dir = out.dir();  // staged here, before the workers share it
  std::optional<PinholeCamera> tum_rgb;
  const std::unique_ptr<TumWriter> tum = MakeTumWriter(options, calib, dir, &tum_rgb);
  const Rigid3d rgb_from_depth = calib.depth_from_rgb.Inverse();
  auto convert_one = [&](const RawFrame& frame) {
    if (!tum) return ConvertOne(frame, calib, projector, table, options, dir);
    return ConvertTumOne(frame, projector, table, tum_rgb, rgb_from_depth, tum.get());
  };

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

  ConvertFrames(
      source.get(), options, [&](const RawFrame& f) { record(convert_one(f)); }, handle_bad);
  SortSkippedAndCheckWritten(options, &summary);
  summary.invalid_pixel_share = invalid_sum / static_cast<double>(summary.frames_written);
  summary.depth_min_m = std::isfinite(zmin) ? zmin : 0.0;
  summary.depth_max_m = std::isfinite(zmax) ? zmax : 0.0;
  summary.seconds = out.seconds();

  if (tum) tum->Finish();
  summary.warnings = ConvertWarnings(options, summary, calibration_warnings, *source);
  out.Commit({{"summary", summary.ToJson()},
              {"source_metadata", source->Metadata()},
              {"calibration_provenance", calib.provenance},
              {"depth_model", calib.depth_model->Type()}});
  return summary;
}

}  // namespace depthgrasp
