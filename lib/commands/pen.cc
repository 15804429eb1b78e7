#include <cstdio>
#include <memory>

#include "commands/app_flags.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/pen.h"

namespace depthgrasp::commands {

Command PenCommand() {
  return {"pen",
          "Invisible pen: the closest point draws strokes inside a depth band (drawing.svg/png, "
          "strokes.csv, zones.csv)",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              PenRunOptions o;
              RecordingFlags rec;
              PenFlags pen;
            };
            auto f = std::make_shared<Flags>();
            app->add_option(flag::kInput.Spec(), f->o.input, "recording (any supported format)")
                ->required();
            app->add_option(flag::kCalibration.Spec(), f->o.calibration, kRecordingCalibrationHelp);
            app->add_option(flag::kOutput.Spec(), f->o.output, "output folder")->required();
            AddPenFlags(app, &f->o.pen, &f->o.truth, &f->pen);
            AddFilterFlags(app, &f->o.tracker);
            AddBackgroundFlags(app, &f->o.tracker.background);
            AddRecordingRunFlags(app, &f->o.overwrite, &f->o.skip_bad_frames, &f->rec);
            return [f] {
              f->o.recording = ToRecordingOptions(f->rec);
              ApplyPenFlags(f->pen, &f->o.pen);
              const PenSummary s = RunPen(f->o);
              std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::commands
