#include <cstdio>
#include <memory>

#include "camera/calibration_export.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "pipeline/calibrate.h"

namespace depthgrasp::commands {

Command CalibrateCommand() {
  return {
      "calibrate",
      "Calibrate the cameras, the depth-from-RGB pose and the depth model from chessboard "
      "captures (layouts ir, rgb, images)",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          CalibrateOptions o;
          std::string board = "8x6";
          double square_mm = 40;
        };
        auto f = std::make_shared<Flags>();
        app->add_option(flag::kCaptures.Long(), f->o.captures, "folder of captures")->required();
        app->add_option(flag::kBoard.Long(), f->board, "inner corners COLSxROWS")
            ->capture_default_str();
        app->add_option(flag::kSquareMm.Long(), f->square_mm, "square size")->capture_default_str();
        app->add_option(
               flag::kLayout.Long(), f->o.layout,
               "ir (NNNN-ir.png + NNNN-d.pgm), rgb (NNNN-c1.png|jpg + NNNN-d.pgm) or images")
            ->check(CLI::IsMember({"ir", "rgb", "images"}))
            ->capture_default_str();
        app->add_option("--depth-model", f->o.depth_model, "inverse_disparity or tangent")
            ->capture_default_str();
        app->add_option("--initial", f->o.initial,
                        "rgb layout: starting calibration for the depth camera")
            ->capture_default_str();
        app->add_option("--disparity-distortion", f->o.disparity_distortion,
                        "rgb layout: Herrera's per-pixel disparity distortion: auto (kept "
                        "when it lowers the residual on held-out views), on or off")
            ->check(CLI::IsMember({"auto", "on", "off"}))
            ->capture_default_str();
        app->add_option("--depth-prior", f->o.depth_prior,
                        "rgb layout: hold the depth intrinsics near this calibration's "
                        "(preset:rgbdemo is a nominal Kinect v1), fused with the planes");
        app->add_option("--depth-prior-sigma-px", f->o.depth_prior_sigma_px,
                        "standard deviation of the prior's fx, fy, cx, cy")
            ->capture_default_str();
        app->add_flag("--robust", f->o.intrinsics.robust_loss, "Huber loss on corner residuals");
        app->add_flag("--fix-k3", f->o.intrinsics.fix_k3, "keep k3 at zero");
        app->add_option(flag::kOutput.Spec(), f->o.output, "calibration YAML to write")->required();
        app->add_flag(flag::kOverwrite.Long(), f->o.overwrite, "replace an existing file");
        return [f] {
          ParseBoardSize(f->board, &f->o.board.cols, &f->o.board.rows);
          f->o.board.square_m = f->square_mm * 1e-3;
          const CalibrateReport r = RunCalibrate(f->o);
          std::printf("%s\n", r.BriefReport().c_str());
          for (const auto& v : r.intrinsics.views)
            if (!v.used)
              std::printf("  view %s not used for the intrinsics: %s%s\n", v.name.c_str(),
                          v.rejected_because.c_str(),
                          v.pose_only ? "; its pose is used for the depth fit" : "");
          for (const auto& n : r.notes) std::printf("  %s\n", n.c_str());
          std::printf("wrote %s\n", f->o.output.string().c_str());
          return 0;
        };
      }};
}

Command CalibrationCommand() {
  return {"calibration",
          "Calibration files: export one for other tools (RGBDemo, ROS camera_info, OpenCV)",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              std::string input, format = "rgbdemo";
              std::filesystem::path output;
              bool overwrite = false;
            };
            auto f = std::make_shared<Flags>();
            app->require_subcommand(1);
            CLI::App* ex = app->add_subcommand(
                "export",
                "write a calibration (a file, preset:NAME, or RGBDemo's file) in another "
                "tool's format");
            ex->add_option("calibration", f->input, "calibration YAML or preset:NAME")->required();
            ex->add_option("--format", f->format,
                           "rgbdemo (kinect_calibration.yml), ros (a folder of camera_info YAML, "
                           "one per camera) or opencv (FileStorage matrices)")
                ->check(CLI::IsMember(ExportFormats()))
                ->capture_default_str();
            ex->add_option(flag::kOutput.Spec(), f->output, "file to write (a folder for ros)")
                ->required();
            ex->add_flag(flag::kOverwrite.Long(), f->overwrite, "replace an existing output");
            return [f] {
              const Calibration c = LoadCalibration(f->input);
              const std::vector<std::string> lost =
                  ExportCalibration(c, f->format, f->output, f->overwrite);
              for (const std::string& w : lost) std::fprintf(stderr, "warning: %s\n", w.c_str());
              std::printf("wrote %s (%s)\n", f->output.string().c_str(), f->format.c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::commands
