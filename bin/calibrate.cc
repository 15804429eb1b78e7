#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "core/error.h"
#include "pipeline/calibrate.h"

namespace depthgrasp::cli {

Command CalibrateCommand() {
  return {"calibrate",
          "Calibrate the cameras, the depth-from-RGB pose and the depth model from chessboard "
          "captures (layouts ir, rgb, images)",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              CalibrateOptions o;
              std::string board = "8x6";
              double square_mm = 40;
            };
            auto f = std::make_shared<Flags>();
            app->add_option("--captures", f->o.captures, "folder of captures")->required();
            app->add_option("--board", f->board, "inner corners COLSxROWS")->capture_default_str();
            app->add_option("--square-mm", f->square_mm, "square size")->capture_default_str();
            app->add_option(
                   "--layout", f->o.layout,
                   "ir (NNNN-ir.png + NNNN-d.pgm), rgb (NNNN-c1.png|jpg + NNNN-d.pgm) or images")
                ->check(CLI::IsMember({"ir", "rgb", "images"}))
                ->capture_default_str();
            app->add_option("--depth-model", f->o.depth_model, "inverse_disparity or tangent")
                ->capture_default_str();
            app->add_option("--initial", f->o.initial,
                            "rgb layout: starting calibration for the depth camera")
                ->capture_default_str();
            app->add_flag("--robust", f->o.intrinsics.robust_loss,
                          "Huber loss on corner residuals");
            app->add_flag("--fix-k3", f->o.intrinsics.fix_k3, "keep k3 at zero");
            app->add_option("--output,-o", f->o.output, "calibration YAML to write")->required();
            app->add_flag("--overwrite", f->o.overwrite, "replace an existing file");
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
              std::printf("wrote %s\n", f->o.output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::cli
