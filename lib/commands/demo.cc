// `depthgrasp demo`: the whole pipeline on built-in synthetic data.
#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/demo.h"

namespace depthgrasp::commands {

Command DemoCommand() {
  return {
      "demo",
      "Run the whole pipeline on built-in synthetic data: chessboards, calibrate, synth, "
      "convert, track, evaluate, simulate, figures",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<DemoOptions>();
        app->add_option(flag::kOutput.Spec(), o->output, "output folder")->capture_default_str();
        app->add_flag(flag::kOverwrite.Long(), o->overwrite, "replace an existing output folder");
        app->add_flag("!--no-figures", o->figures, "skip the Python figures");
        return [o] {
          o->on_stage = [](const std::string& what) {
            std::printf("demo: %s ...\n", what.c_str());
          };
          const DemoSummary d = RunDemo(*o);
          std::printf("\n%s", d.Report().c_str());
          std::printf("demo: done; summary in %s\n", (o->output / "summary.json").string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
