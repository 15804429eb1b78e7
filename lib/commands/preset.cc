#include <cstdio>
#include <memory>

#include "camera/calibration.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "core/output.h"

namespace depthgrasp::commands {

Command PresetCommand() {
  return {
      "preset",
      "Write a built-in calibration preset (paper, rgbdemo, kinect-synth, tum-fr1, tum-fr2, "
      "tum-fr3, tum-ros-default, sr305) as a calibration YAML file",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          std::string name, output;
          bool overwrite = false;
        };
        auto f = std::make_shared<Flags>();
        app->add_option("name", f->name, "preset name")
            ->required()
            ->check(CLI::IsMember({"paper", "rgbdemo", "kinect-synth", "tum-fr1", "tum-fr2",
                                   "tum-fr3", "tum-ros-default", "sr305"}));
        app->add_option(flag::kOutput.Spec(), f->output, "calibration YAML to write")->required();
        app->add_flag(flag::kOverwrite.Long(), f->overwrite, "replace an existing file");
        return [f] {
          CheckOutputFree(f->output, f->overwrite);
          WriteCalibration(f->output, PresetCalibration(f->name));
          std::printf("wrote %s\n", f->output.c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
