#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "synth/recording.h"

namespace depthgrasp::commands {

Command SynthCommand() {
  return {
      "synth",
      "Write a seeded synthetic Kinect v1 recording with ground truth, or a chessboard capture set",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          synth::SynthOptions o;
          std::string board = "8x6";
          double square_mm = 40;
          std::vector<double> distance_m;
          bool no_noise = false;
        };
        auto f = std::make_shared<Flags>();
        std::string scenes;
        for (const auto& n : synth::SequenceNames()) scenes += n + ", ";
        app->add_option("--scene", f->o.scene, "scene: " + scenes + "chessboard")
            ->capture_default_str();
        app->add_option("--seed", f->o.seed,
                        "random seed; the same seed gives byte-identical output")
            ->capture_default_str();
        app->add_option("--hand-scale", f->o.hand_scale,
                        "the hand's size: every length of the default hand times this, 0.6-1.5 "
                        "(0 = the scene's own; gestures: 0.85-1.15 from the seed)")
            ->capture_default_str();
        app->add_option("--random-hand", f->o.random_hand,
                        "play the scene with a seeded random hand (size 0.8-1.2, fingers +-15 %, "
                        "the thumb's base and angle); 0 = the default hand")
            ->capture_default_str();
        app->add_option("--hand", f->o.hand,
                        "right, or left: the scene mirrored, a left hand making the mirrored "
                        "motion")
            ->check(CLI::IsMember({"right", "left"}))
            ->capture_default_str();
        app->add_option("--palm", f->o.palm,
                        "toward: as the scene holds the hand; away: the back of the hand first")
            ->check(CLI::IsMember({"toward", "away"}))
            ->capture_default_str();
        app->add_flag("--mirror", f->o.mirror,
                      "write the images mirrored left to right, and the truth with them, as "
                      "OpenNI does by default");
        app->add_option("--frames,-n", f->o.frames,
                        "depth frames at 30 fps (chessboard: views); 0 = the scene's own length")
            ->capture_default_str();
        app->add_option("--take", f->o.take,
                        "write only the first N of those frames, at the same timing (0 = all)")
            ->capture_default_str();
        app->add_option(flag::kCalibration.Spec(), f->o.calibration,
                        "calibration YAML or preset:NAME to render through")
            ->capture_default_str();
        app->add_option(flag::kOutput.Spec(), f->o.output, "folder to write")->required();
        app->add_flag(flag::kOverwrite.Long(), f->o.overwrite, "replace an existing output folder");
        app->add_flag("--rgb", f->o.rgb, "also render RGB frames (sequences)");
        app->add_flag("--no-noise", f->no_noise, "render without sensor noise and random dropouts");
        app->add_option(flag::kJobs.Spec(), f->o.jobs, "rendering threads (0 = all cores)")
            ->capture_default_str();
        app->add_option(flag::kBoard.Long(), f->board, "chessboard inner corners COLSxROWS")
            ->capture_default_str();
        app->add_option(flag::kSquareMm.Long(), f->square_mm, "chessboard square size")
            ->capture_default_str();
        app->add_option("--distance-m", f->distance_m,
                        "chessboard: board distances MIN MAX (default 0.5 2.0)")
            ->expected(2);
        app->add_option("--tilt-deg", f->o.board.max_tilt_deg,
                        "chessboard: largest tilt about the board's x and y axes")
            ->capture_default_str();
        app->add_option("--wall-views", f->o.board.wall_views,
                        "chessboard: also this many depth-only views of a flat wall")
            ->capture_default_str();
        app->add_option("--disparity-distortion", f->o.disparity_distortion,
                        "render through Herrera's disparity distortion: herrera:CODES (CODES at "
                        "the image corners at raw code 700, about 0.9 m)");
        app->add_option("--baseline-m", f->o.sensor.baseline_m, "projector baseline along +x")
            ->capture_default_str();
        app->add_option("--noise-correlation-px", f->o.sensor.noise_correlation_px,
                        "axial noise correlated over a Gaussian of this sigma, as the sensor's "
                        "block matching shares a window's error (0 = independent pixels)")
            ->capture_default_str();
        app->add_option("--edge-dilation-px", f->o.sensor.edge_dilation_px,
                        "nearer surfaces widen by this many pixels at depth edges, as the "
                        "sensor's block matching widens a hand's outline (0 = none)")
            ->capture_default_str();
        return [f] {
          f->o.sensor.noise = !f->no_noise;
          ParseBoardSize(f->board, &f->o.board.cols, &f->o.board.rows);
          f->o.board.square_m = f->square_mm * 1e-3;
          if (!f->distance_m.empty()) {
            f->o.board.min_distance_m = f->distance_m[0];
            f->o.board.max_distance_m = f->distance_m[1];
          }
          const synth::SynthSummary s = synth::RunSynth(f->o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
