#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "bin/recording_flags.h"
#include "pipeline/track.h"

namespace depthgrasp::cli {

Command TrackCommand() {
  return {
      "track", "Track the hand (thumb, index, palm, wrist) or the closest point over a recording",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          TrackOptions o;
          RecordingFlags rec;
        };
        auto f = std::make_shared<Flags>();
        auto& d = f->o.tracker.detector;
        auto& k = f->o.tracker.kalman;
        app->add_option("--input,-i", f->o.input, "recording (any supported format)")->required();
        app->add_option("--calibration,-c", f->o.calibration, "calibration YAML or preset:NAME")
            ->required();
        app->add_option("--output,-o", f->o.output, "output folder")->required();
        app->add_option("--tracker", f->o.tracker.kind, "hand or closest")
            ->check(CLI::IsMember({"hand", "closest"}))
            ->capture_default_str();
        app->add_flag("--overlay", f->o.outputs.overlay,
                      "write overlay.avi with the tracking window");
        app->add_option("--overlay-png-every", f->o.outputs.overlay_png_every,
                        "also write every N-th overlay frame as PNG");
        app->add_option("--near-m", d.near_m, "nearest depth considered")->capture_default_str();
        app->add_option("--far-m", d.far_m, "farthest depth considered")->capture_default_str();
        app->add_option("--band-m", d.band_m, "depth band kept behind the nearest blob")
            ->capture_default_str();
        app->add_option("--min-blob-px", d.min_blob_px, "smallest blob taken for a hand")
            ->capture_default_str();
        AddFilterFlags(app, &f->o.tracker);
        app->add_option("--max-coast-s", k.max_coast_s, "longest gap bridged by prediction")
            ->capture_default_str();
        AddBackgroundFlags(app, &f->o.tracker.background);
        app->add_flag("--overwrite", f->o.overwrite, "replace an existing output folder");
        app->add_flag("--skip-bad-frames", f->o.skip_bad_frames,
                      "record bad frames in the summary and go on");
        AddRecordingFlags(app, &f->rec);
        return [f] {
          f->o.recording = ToRecordingOptions(f->rec);
          const TrackSummary s = RunTrack(f->o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
          return 0;
        };
      }};
}

Command EvaluateCommand() {
  return {
      "evaluate",
      "Score a track against groundtruth.csv: 3D/2D errors, detection, swaps, jitter, lag",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<EvaluateOptions>();
        app->add_option("--track,-t", o->track, "folder written by depthgrasp track")->required();
        app->add_option("--groundtruth,-g", o->groundtruth, "groundtruth.csv of the recording")
            ->required();
        app->add_option("--output,-o", o->output, "output folder (evaluation.json, errors.csv)")
            ->required();
        app->add_flag("--overwrite", o->overwrite, "replace an existing output folder");
        return [o] {
          const Evaluation ev = RunEvaluate(*o);
          std::printf("%s\nwrote %s\n", ev.BriefReport().c_str(), o->output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::cli
