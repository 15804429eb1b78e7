// `depthgrasp live` and `depthgrasp record`: a Kinect through libfreenect.
#include <cstdio>
#include <memory>

#include "commands/app_flags.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "live/live.h"

namespace depthgrasp::commands {

Command LiveCommand() {
  return {
      "live",
      "Track a hand on a Kinect (libfreenect) and run the grasp simulation at 1 kHz, or an "
      "application (pen, gestures, arm), with a window",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          LiveOptions o;
          PenFlags pen;
          ArmFlags arm;
        };
        auto f = std::make_shared<Flags>();
        LiveOptions* o = &f->o;
        app->add_option(flag::kCalibration.Spec(), o->calibration,
                        "calibration YAML or preset:NAME")
            ->required();
        app->add_option(flag::kOutput.Spec(), o->output,
                        "output folder (track.csv, forces, timing, summary.json)")
            ->required();
        app->add_option(flag::kScenario.Spec(), o->scenario,
                        "grasp scenario JSON; without it, tracking only");
        app->add_option("--record", o->record,
                        "also write a fakenect recording of the session to this folder");
        app->add_option("--udp", o->udp, "stream force datagrams to HOST:PORT (IPv4)");
        app->add_option("--decimation", o->decimation, "object/forces rows every N-th haptic step")
            ->capture_default_str();
        app->add_flag("--headless", o->headless, "no window");
        app->add_flag("--realtime", o->realtime,
                      "run the 1 kHz haptic loop under SCHED_FIFO where permitted (CAP_SYS_NICE "
                      "or an rtprio limit); the summary says what it got");
        app->add_option("--frames,-n", o->frames, "stop after N depth frames");
        app->add_option("--duration", o->duration_s, "stop after S seconds");
        app->add_option("--device", o->device.device_index, "device index")->capture_default_str();
        app->add_option("--app", o->app.name,
                        "run an application on the tracked points, with its command's flags "
                        "below (then no --scenario)")
            ->check(CLI::IsMember(AppNames()));
        CLI::Option* tracker_kind =
            app->add_option("--tracker", o->tracker.kind,
                            "hand | closest (an application chooses its own)")
                ->capture_default_str();
        AddFilterFlags(app, &o->tracker);
        AddBackgroundFlags(app, &o->tracker.background);
        app->add_option("--baud", o->app.baud,
                        "serial baud rate of --nxt or --serial (0 = the device's usual: NXT "
                        "115200, Arduino 9600)")
            ->capture_default_str();
        AddPenFlags(app->add_option_group("pen", "with --app pen"), &o->app.pen, &o->app.pen_truth,
                    &f->pen);
        AddGestureFlags(app->add_option_group("gestures", "with --app gestures"), &o->app.gestures,
                        &o->app.motors, &o->app.nxt, &o->app.labels);
        AddArmFlags(app->add_option_group("arm", "with --app arm"), &o->app.arm, &o->app.point,
                    &o->app.servo_calibration, &o->app.serial, &f->arm);
        app->add_option("--stall-timeout", o->device.stall_timeout_s,
                        "seconds without a depth frame before the device counts as stopped")
            ->capture_default_str();
        app->add_option("--window-png", o->window_png,
                        "write the window's image to this PNG at every frame");
        app->add_flag(flag::kOverwrite.Long(), o->overwrite, "replace existing output folders");
        return [f, o, app, tracker_kind] {
          if (const AppSpec* spec = FindApp(o->app.name)) {
            if (tracker_kind->count() > 0) {
              std::string which;
              for (const AppSpec& a : Apps())
                which += (which.empty() ? "" : "; ") + a.name + ": " + a.tracker;
              throw UsageError("--tracker: --app " + o->app.name + " chooses its tracker (" +
                               which + ")");
            }
            // The application's tracker, where its flags are not given here.
            if (spec->tracker_defaults)
              o->tracker = WithDefaultsNotGiven(*app, *spec->tracker_defaults, o->tracker);
          }
          ApplyPenFlags(f->pen, &o->app.pen);
          ApplyArmFlags(f->arm, &o->app.arm);
          const LiveSummary s = RunLive(*o);
          for (const std::string& w : s.track.Warnings())
            std::fprintf(stderr, "warning: %s\n", w.c_str());
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), o->output.string().c_str());
          return 0;
        };
      }};
}

Command RecordCommand() {
  return {
      "record",
      "Write a fakenect recording (depth, RGB, accelerometer) from a Kinect through libfreenect",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<RecordOptions>();
        app->add_option(flag::kOutput.Spec(), o->output, "fakenect folder to write")->required();
        app->add_option(flag::kCalibration.Spec(), o->calibration,
                        "calibration YAML or preset:NAME to store beside the frames");
        app->add_option("--frames,-n", o->frames, "stop after N depth frames");
        app->add_option("--duration", o->duration_s, "stop after S seconds");
        app->add_option("--device", o->device.device_index, "device index")->capture_default_str();
        app->add_flag("!--no-rgb", o->device.rgb, "depth and accelerometer only");
        app->add_option("--stall-timeout", o->device.stall_timeout_s,
                        "seconds without a depth frame before the device counts as stopped")
            ->capture_default_str();
        app->add_flag(flag::kOverwrite.Long(), o->overwrite, "replace an existing folder");
        return [o] {
          const int64_t n = RunRecord(*o);
          std::printf("record: %lld depth frames\nwrote %s\n", static_cast<long long>(n),
                      o->output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
