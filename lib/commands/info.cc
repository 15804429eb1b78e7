#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "io/open_recording.h"

namespace depthgrasp::commands {

Command InfoCommand() {
  return {
      "info", "Describe a recording: format, frames, timestamps and raw value range",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          std::string input;
          RecordingFlags rec;
          bool json = false;
        };
        auto f = std::make_shared<Flags>();
        app->add_option(flag::kInput.Spec(), f->input, "recording (any supported format)")
            ->required();
        app->add_flag("--json", f->json, "print the facts as JSON");
        AddRecordingFlags(app, &f->rec);
        return [f] {
          auto source = OpenRecording(f->input, ToRecordingOptions(f->rec));
          int64_t frames = 0, valid = 0, pixels = 0, with_rgb = 0, with_accel = 0;
          int lo = 65535, hi = -1;
          double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
          double t0 = 0, t1 = 0;
          RawFrame frame;
          while (source->Next(&frame)) {
            if (frames == 0) t0 = frame.host_s;
            t1 = frame.host_s;
            ++frames;
            with_rgb += frame.rgb.empty() ? 0 : 1;
            with_accel += frame.accel ? 1 : 0;
            if (frame.encoding == DepthEncoding::kMetres) {
              for (size_t i = 0; i < frame.depth_m.total(); ++i) {
                const float z = frame.depth_m(static_cast<int>(i));
                ++pixels;
                if (!(std::isfinite(z) && z > 0)) continue;
                ++valid;
                z_lo = std::min<double>(z_lo, z);
                z_hi = std::max<double>(z_hi, z);
              }
              continue;
            }
            const bool metric = frame.encoding == DepthEncoding::kMetric;
            const uint16_t none = metric ? 0 : kRawNoDepth;
            for (size_t i = 0; i < frame.depth.total(); ++i) {
              const uint16_t v = frame.depth(static_cast<int>(i));
              ++pixels;
              if (v == none) continue;
              ++valid;
              lo = std::min<int>(lo, v);
              hi = std::max<int>(hi, v);
              if (metric) {
                z_lo = std::min(z_lo, v * frame.metres_per_unit);
                z_hi = std::max(z_hi, v * frame.metres_per_unit);
              }
            }
          }
          const bool metric_depth = z_hi >= z_lo;
          nlohmann::json j{
              {"source", source->Describe()},
              {"format", source->Format()},
              {"frames", frames},
              {"frames_with_rgb", with_rgb},
              {"frames_with_accel", with_accel},
              {"duration_s", t1 - t0},
              {"value_min", valid ? lo : 0},
              {"value_max", valid ? hi : 0},
              {"no_depth_share", pixels ? 1.0 - static_cast<double>(valid) / pixels : 1.0},
              {"metadata", source->Metadata()}};
          if (metric_depth) j["depth_m_range"] = {z_lo, z_hi};
          if (const auto in = source->Intrinsics())
            j["camera"] = {{"width", in->width},
                           {"height", in->height},
                           {"fx", in->fx},
                           {"fy", in->fy},
                           {"cx", in->cx},
                           {"cy", in->cy},
                           {"distortion", in->distortion},
                           {"registered_to_rgb", in->registered_to_rgb},
                           {"source", in->source}};
          if (f->json) {
            std::printf("%s\n", j.dump(2).c_str());
          } else {
            std::printf(
                "%s\n  format %s, %lld frames over %.2f s, %lld with RGB, %lld with accelerometer\n"
                "  values %d..%d, no depth %.1f %% of pixels\n",
                source->Describe().c_str(), source->Format().c_str(),
                static_cast<long long>(frames), t1 - t0, static_cast<long long>(with_rgb),
                static_cast<long long>(with_accel), valid ? lo : 0, valid ? hi : 0,
                100.0 * j["no_depth_share"].get<double>());
            if (metric_depth) std::printf("  depth %.3f..%.3f m\n", z_lo, z_hi);
            const nlohmann::json& meta = j["metadata"];
            if (meta.contains("timestamps"))
              std::printf("  timestamps: %s\n", meta["timestamps"].get<std::string>().c_str());
            if (meta.contains("depth_unit_mm"))
              std::printf("  depth unit %g mm\n", meta["depth_unit_mm"].get<double>());
            if (const auto in = source->Intrinsics())
              std::printf("  camera %dx%d fx %.3f fy %.3f cx %.3f cy %.3f (%s)\n", in->width,
                          in->height, in->fx, in->fy, in->cx, in->cy, in->source.c_str());
          }
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
