#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "bin/recording_flags.h"
#include "pipeline/gestures.h"

namespace depthgrasp::cli {

Command GesturesCommand() {
  return {
      "gestures",
      "Robot commands from hand gestures (push, pull, circles, open hand held still): "
      "events.csv; --nxt drives a LEGO NXT",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          GesturesRunOptions o;
          RecordingFlags rec;
        };
        auto f = std::make_shared<Flags>();
        auto& g = f->o.gestures;
        app->add_option("--input,-i", f->o.input, "recording to track (with -c)");
        app->add_option("--track,-t", f->o.track, "folder written by depthgrasp track");
        app->add_option("--calibration,-c", f->o.calibration,
                        "calibration YAML or preset:NAME (with -i)");
        app->add_option("--output,-o", f->o.output, "output folder")->required();
        app->add_option("--labels", f->o.labels,
                        "gestures.csv (start_frame,end_frame,command) to score against");
        app->add_option("--nxt", f->o.nxt, "serial device of a LEGO NXT (Bluetooth: /dev/rfcomm0)");
        app->add_option("--baud", f->o.baud, "serial baud rate")->capture_default_str();
        app->add_option("--left-port", f->o.motors.left_port, "left drive motor, 0-2 = A-C")
            ->capture_default_str();
        app->add_option("--right-port", f->o.motors.right_port, "right drive motor")
            ->capture_default_str();
        app->add_option("--power", f->o.motors.power, "motor power, 1-100")->capture_default_str();
        app->add_option("--accept", g.accept, "largest accepted DTW distance")
            ->capture_default_str();
        app->add_option("--speed-window-s", g.speed_window_s,
                        "palm speed from positions this far apart")
            ->capture_default_str();
        app->add_option("--rest-speed", g.rest_speed_m_s,
                        "a motion ends when the palm stays slower than this (m/s)")
            ->capture_default_str();
        app->add_option("--samples", g.samples, "points each motion is resampled to for DTW")
            ->capture_default_str();
        app->add_option("--band", g.band, "DTW band, share of the samples (0 = no warping)")
            ->capture_default_str();
        app->add_option("--margin", g.margin,
                        "the best command's distance times this must beat the others'")
            ->capture_default_str();
        app->add_option("--stop-hold-s", g.stop_hold_s, "stop: open hand still this long")
            ->capture_default_str();
        app->add_flag("--overwrite", f->o.overwrite, "replace an existing output folder");
        app->add_flag("--skip-bad-frames", f->o.skip_bad_frames,
                      "record bad frames in the summary and go on");
        AddRecordingFlags(app, &f->rec);
        return [f] {
          f->o.recording = ToRecordingOptions(f->rec);
          const GesturesSummary s = RunGestures(f->o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::cli
