#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/convert.h"

namespace depthgrasp::commands {

Command ConvertCommand() {
  return {"convert", "Convert a recording to calibrated point clouds (PCD/PLY) or depth maps (EXR)",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              ConvertOptions o;
              std::string format = "pcd", frames;
              bool ascii = false;
              RecordingFlags rec;
            };
            auto f = std::make_shared<Flags>();
            app->add_option(flag::kInput.Spec(), f->o.input,
                            "recording: fakenect folder, TUM RGB-D folder, ROS .bag, .pgm "
                            "file/folder, 16-bit PNG "
                            "folder or raw stream")
                ->required();
            app->add_option(flag::kCalibration.Spec(), f->o.calibration, kRecordingCalibrationHelp);
            app->add_option(flag::kOutput.Spec(), f->o.output,
                            "output folder (must not hold results unless --overwrite)")
                ->required();
            app->add_option("--format", f->format,
                            "pcd, ply or exr; tum writes the recording in the TUM RGB-D layout")
                ->check(CLI::IsMember({"pcd", "ply", "exr", "tum"}))
                ->capture_default_str();
            app->add_flag("!--no-register", f->o.tum_register,
                          "tum: keep the depth in the depth camera's pixels (default: registered "
                          "to the RGB camera when the calibration has one)");
            app->add_option("--frames", f->frames,
                            "frame range A:B (0-based, B exclusive), A: or a single frame");
            app->add_flag("--organized", f->o.organized,
                          "keep the 640x480 layout with NaN where there is no depth");
            app->add_flag("--color", f->o.color,
                          "XYZRGB coloured from the RGB image (calibration needs rgb_camera)");
            app->add_flag("--ascii", f->ascii, "ASCII PCD/PLY instead of binary");
            app->add_option("--exr-compression", f->o.exr_compression,
                            "EXR: none (the default, near PCD's time) or zip (a third of the "
                            "bytes, 16x the time)")
                ->check(CLI::IsMember({"none", "zip"}))
                ->capture_default_str();
            app->add_option(flag::kJobs.Spec(), f->o.jobs, "worker threads (0 = all cores)")
                ->capture_default_str();
            AddRecordingRunFlags(app, &f->o.overwrite, &f->o.skip_bad_frames, &f->rec);
            return [f] {
              f->o.tum = f->format == "tum";
              if (!f->o.tum) f->o.format = ParseCloudFormat(f->format);
              f->o.binary = !f->ascii;
              f->o.recording = ToRecordingOptions(f->rec);
              if (!f->frames.empty())
                ParseFrameRange(f->frames, &f->o.first_frame, &f->o.end_frame);
              const ConvertSummary s = RunConvert(f->o);
              for (const std::string& w : s.warnings)
                std::fprintf(stderr, "warning: %s\n", w.c_str());
              std::printf("%s\n", s.BriefReport().c_str());
              for (const auto& k : s.skipped)
                std::printf("  skipped frame %lld: %s\n", static_cast<long long>(k.frame),
                            k.error.c_str());
              std::printf("wrote %s (summary.json)\n", f->o.output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::commands
