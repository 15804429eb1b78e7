#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/simulate.h"

namespace depthgrasp::commands {

Command SimulateCommand() {
  return {
      "simulate",
      "Drive the ODE two-finger grasp of a cube with tracked or true fingertips; write forces",
      [](CLI::App* app) -> std::function<int()> {
        auto o = std::make_shared<SimulateOptions>();
        auto* src = app->add_option_group("source", "fingertip trajectories");
        src->add_option(flag::kTrack.Spec(), o->track, "folder written by depthgrasp track");
        src->add_option(flag::kGroundtruth.Spec(), o->groundtruth,
                        "groundtruth.csv of a synthetic recording");
        src->require_option(1);
        app->add_option(flag::kScenario.Spec(), o->scenario,
                        "scenario JSON (scenarios/paper-pinch.json)")
            ->required();
        app->add_option(flag::kOutput.Spec(), o->output, "output folder")->required();
        app->add_option("--decimation", o->decimation, "object.csv/forces.csv row every N-th step")
            ->capture_default_str();
        app->add_option("--udp", o->udp, "also stream datagrams to HOST:PORT (IPv4)");
        app->add_option("--stiffness", o->stiffness_n_per_m, "override K (N/m)");
        app->add_option("--friction", o->friction, "override mu");
        app->add_flag(flag::kOverwrite.Long(), o->overwrite, "replace an existing output folder");
        return [o] {
          const haptics::GraspSummary s = RunSimulate(*o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), o->output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
