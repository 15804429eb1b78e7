#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/track.h"

namespace depthgrasp::commands {

Command TrackCommand() {
  return {"track",
          "Track the hand (thumb, index, palm, wrist) or the closest point over a recording",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              TrackOptions o;
              RecordingFlags rec;
            };
            auto f = std::make_shared<Flags>();
            app->add_option(flag::kInput.Spec(), f->o.input, "recording (any supported format)")
                ->required();
            app->add_option(flag::kCalibration.Spec(), f->o.calibration, kRecordingCalibrationHelp);
            app->add_option(flag::kOutput.Spec(), f->o.output, "output folder")->required();
            app->add_flag("--overlay", f->o.outputs.overlay,
                          "write overlay.avi with the tracking window");
            app->add_option("--overlay-png-every", f->o.outputs.overlay_png_every,
                            "also write every N-th overlay frame as PNG");
            AddTrackerFlags(app, &f->o.tracker);
            AddRecordingRunFlags(app, &f->o.overwrite, &f->o.skip_bad_frames, &f->rec);
            return [f] {
              f->o.recording = ToRecordingOptions(f->rec);
              const TrackSummary s = RunTrack(f->o);
              for (const std::string& w : s.Warnings())
                std::fprintf(stderr, "warning: %s\n", w.c_str());
              std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
              return 0;
            };
          }};
}

Command EvaluateCommand() {
  return {
      "evaluate",
      "Score a track against groundtruth.csv or 2D pixel labels: 3D/2D errors, detection, swaps, "
      "jitter, lag",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<EvaluateOptions>();
        app->add_option(flag::kTrack.Spec(), o->track, "folder written by depthgrasp track")
            ->required();
        auto* gt = app->add_option(flag::kGroundtruth.Spec(), o->groundtruth,
                                   "groundtruth.csv of the recording (3D truth)");
        auto* labels = app->add_option(
            "--labels,-l", o->labels,
            "labels.csv: 2D pixel labels (frame,point,u,v; point 'none': no hand), scored in "
            "pixels and in 3D through the depth at the labelled pixel");
        gt->excludes(labels);
        app->add_option(flag::kInput.Spec(), o->input,
                        "with --labels: the recording (default: the one the track was made from)");
        app->add_option(flag::kOutput.Spec(), o->output,
                        "output folder (evaluation.json, errors.csv)")
            ->required();
        app->add_flag(flag::kOverwrite.Long(), o->overwrite, "replace an existing output folder");
        return [o] {
          LabelScore labels;
          const Evaluation ev = RunEvaluate(*o, &labels);
          std::printf("%s\n", ev.BriefReport().c_str());
          if (!o->labels.empty()) std::printf("%s\n", labels.BriefReport().c_str());
          std::printf("wrote %s\n", o->output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
