#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "synth/recording.h"

namespace depthgrasp::cli {

Command SynthCommand() {
  return {"synth", "Write a seeded synthetic Kinect v1 recording (fakenect folder) with its calibration",
          [](CLI::App* app) -> std::function<int()> {
            auto o = std::make_shared<synth::SynthOptions>();
            bool no_noise = false;
            auto nn = std::make_shared<bool>(no_noise);
            app->add_option("--scene", o->scene, "scene: planes")->capture_default_str();
            app->add_option("--seed", o->seed, "random seed; the same seed gives byte-identical output")->capture_default_str();
            app->add_option("--frames,-n", o->frames, "number of depth frames (30 fps)")->capture_default_str();
            app->add_option("--calibration,-c", o->calibration, "calibration YAML or preset:NAME to render through")
                ->capture_default_str();
            app->add_option("--output,-o", o->output, "fakenect folder to write")->required();
            app->add_flag("--overwrite", o->overwrite, "replace an existing output folder");
            app->add_flag("--no-noise", *nn, "render without sensor noise");
            return [o, nn] {
              o->noise = !*nn;
              const synth::SynthSummary s = synth::RunSynth(*o);
              std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), o->output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::cli
