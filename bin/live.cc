// `depthgrasp live` and `depthgrasp record`: a Kinect through libfreenect.
#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "live/live.h"

namespace depthgrasp::cli {

Command LiveCommand() {
  return {
      "live",
      "Track a hand on a Kinect (libfreenect) and run the grasp simulation at 1 kHz, with a window",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<LiveOptions>();
        app->add_option("--calibration,-c", o->calibration, "calibration YAML or preset:NAME")
            ->required();
        app->add_option("--output,-o", o->output,
                        "output folder (track.csv, forces, timing, summary.json)")
            ->required();
        app->add_option("--scenario,-s", o->scenario,
                        "grasp scenario JSON; without it, tracking only");
        app->add_option("--record", o->record,
                        "also write a fakenect recording of the session to this folder");
        app->add_option("--udp", o->udp, "stream force datagrams to HOST:PORT (IPv4)");
        app->add_option("--decimation", o->decimation, "object/forces rows every N-th haptic step")
            ->capture_default_str();
        app->add_flag("--headless", o->headless, "no window");
        app->add_option("--frames,-n", o->frames, "stop after N depth frames");
        app->add_option("--duration", o->duration_s, "stop after S seconds");
        app->add_option("--device", o->device.device_index, "device index")->capture_default_str();
        app->add_option("--tracker", o->tracker.kind, "hand | closest")->capture_default_str();
        app->add_option("--closest-pixels", o->tracker.closest_pixels,
                        "closest tracker: nearest pixels averaged")
            ->capture_default_str();
        app->add_option("--stall-timeout", o->device.stall_timeout_s,
                        "seconds without a depth frame before the device counts as stopped")
            ->capture_default_str();
        app->add_option("--window-png", o->window_png,
                        "write the window's image to this PNG at every frame");
        app->add_flag("--overwrite", o->overwrite, "replace existing output folders");
        return [o] {
          const LiveSummary s = RunLive(*o);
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
        app->add_option("--output,-o", o->output, "fakenect folder to write")->required();
        app->add_option("--calibration,-c", o->calibration,
                        "calibration YAML or preset:NAME to store beside the frames");
        app->add_option("--frames,-n", o->frames, "stop after N depth frames");
        app->add_option("--duration", o->duration_s, "stop after S seconds");
        app->add_option("--device", o->device.device_index, "device index")->capture_default_str();
        app->add_flag("!--no-rgb", o->device.rgb, "depth and accelerometer only");
        app->add_option("--stall-timeout", o->device.stall_timeout_s,
                        "seconds without a depth frame before the device counts as stopped")
            ->capture_default_str();
        app->add_flag("--overwrite", o->overwrite, "replace an existing folder");
        return [o] {
          const int64_t n = RunRecord(*o);
          std::printf("record: %lld depth frames\nwrote %s\n", static_cast<long long>(n),
                      o->output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::cli
