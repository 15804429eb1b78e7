#include <cstdio>
#include <memory>

#include "commands/app_flags.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/gestures.h"

namespace depthgrasp::commands {

Command GesturesCommand() {
  return {"gestures",
          "Robot commands from hand gestures (push, pull, circles, open hand held still): "
          "events.csv; --nxt drives a LEGO NXT",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              GesturesRunOptions o;
              RecordingFlags rec;
            };
            auto f = std::make_shared<Flags>();
            app->add_option(flag::kInput.Spec(), f->o.input, "recording to track");
            app->add_option(flag::kTrack.Spec(), f->o.track, "folder written by depthgrasp track");
            app->add_option(flag::kCalibration.Spec(), f->o.calibration, kRecordingCalibrationHelp);
            app->add_option(flag::kOutput.Spec(), f->o.output, "output folder")->required();
            AddGestureFlags(app, &f->o.gestures, &f->o.motors, &f->o.nxt, &f->o.labels);
            app->add_option("--baud", f->o.baud, "serial baud rate")->capture_default_str();
            AddRecordingRunFlags(app, &f->o.overwrite, &f->o.skip_bad_frames, &f->rec);
            return [f] {
              f->o.recording = ToRecordingOptions(f->rec);
              const GesturesSummary s = RunGestures(f->o);
              std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::commands
