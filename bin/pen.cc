#include <cstdio>
#include <memory>
#include <vector>

#include "bin/command.h"
#include "bin/recording_flags.h"
#include "core/error.h"
#include "pipeline/pen.h"

namespace depthgrasp::cli {

namespace {

cv::Rect ParseRegion(const std::string& text) {
  int x = 0, y = 0, w = 0, h = 0;
  char end = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &x, &y, &w, &h, &end) != 4 || x < 0 || y < 0 ||
      w <= 0 || h <= 0)
    throw UsageError("--region '" + text +
                     "': expected x,y,width,height in depth pixels (positive width and height)");
  return {x, y, w, h};
}

}  // namespace

Command PenCommand() {
  return {
      "pen",
      "Invisible pen: the closest point draws strokes inside a depth band (drawing.svg/png, "
      "strokes.csv, zones.csv)",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          PenRunOptions o;
          RecordingFlags rec;
          std::string region;
          std::vector<std::string> zones;
        };
        auto f = std::make_shared<Flags>();
        auto& p = f->o.pen;
        app->add_option("--input,-i", f->o.input, "recording (any supported format)")->required();
        app->add_option("--calibration,-c", f->o.calibration, "calibration YAML or preset:NAME")
            ->required();
        app->add_option("--output,-o", f->o.output, "output folder")->required();
        app->add_option("--near-m", p.near_m, "the pen is down from this depth ...")
            ->capture_default_str();
        app->add_option("--far-m", p.far_m, "... to this depth")->capture_default_str();
        app->add_option("--region", f->region,
                        "and only inside this depth-image region: x,y,width,height");
        app->add_option("--gap-ms", p.gap_ms,
                        "a stroke breaks when the pen is lost for longer than this")
            ->capture_default_str();
        app->add_option("--max-jump-m", p.max_jump_m,
                        "... or jumps further than this between frames")
            ->capture_default_str();
        app->add_option("--step-mm", p.step_m, "arc-length spacing of the drawn strokes")
            ->transform([](std::string s) { return std::to_string(std::stod(s) * 1e-3); });
        app->add_option("--zone", f->zones,
                        "a box x0,y0,z0,x1,y1,z1 (metres, depth camera frame) whose "
                        "foreground points are counted per frame; repeatable");
        app->add_option("--zone-min-points", p.zone_min_points,
                        "a zone is entered when it holds this many points")
            ->capture_default_str();
        app->add_option("--truth", f->o.truth,
                        "pen-truth.csv (synth --scene pen) to score the drawing against");
        app->add_option("--closest-pixels", f->o.tracker.closest_pixels,
                        "nearest pixels averaged into the pen point")
            ->capture_default_str();
        app->add_option("--kalman-q", f->o.tracker.kalman.accel_noise,
                        "filter process noise (m^2/s^3)")
            ->capture_default_str();
        app->add_option("--kalman-r-m", f->o.tracker.kalman.measurement_sigma_m,
                        "filter measurement noise sigma (m)")
            ->capture_default_str();
        AddBackgroundFlags(app, &f->o.tracker.background);
        app->add_flag("--overwrite", f->o.overwrite, "replace an existing output folder");
        app->add_flag("--skip-bad-frames", f->o.skip_bad_frames,
                      "record bad frames in the summary and go on");
        AddRecordingFlags(app, &f->rec);
        return [f] {
          f->o.recording = ToRecordingOptions(f->rec);
          if (!f->region.empty()) f->o.pen.region = ParseRegion(f->region);
          for (size_t k = 0; k < f->zones.size(); ++k)
            f->o.pen.zones.push_back(ParseZone(f->zones[k], static_cast<int>(k)));
          const PenSummary s = RunPen(f->o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::cli
