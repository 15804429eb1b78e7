// The `depthgrasp` commands: each parses its flags into an Options struct and
// calls one library function. The program (bin/main.cc) runs them from this
// table; the flags they share are in flags.h.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace depthgrasp::commands {

struct Command {
  std::string name;
  std::string help;
  // Adds the subcommand's flags to `app` and returns the action to run after parsing.
  std::function<std::function<int()>(CLI::App* app)> setup;
};

// Every command, in the order `depthgrasp --help` lists them (live and record
// when built with live mode).
const std::vector<Command>& Commands();

Command ConvertCommand();
Command SynthCommand();
Command InfoCommand();
Command PresetCommand();
Command TrackCommand();
Command EvaluateCommand();
Command PenCommand();
Command ArmCommand();
Command GesturesCommand();
Command SimulateCommand();
Command DemoCommand();
Command CalibrateCommand();
Command CalibrationCommand();
Command LiveCommand();
Command RecordCommand();
Command BatchCommand();

}  // namespace depthgrasp::commands
