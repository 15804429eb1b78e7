// depthgrasp: one binary, many subcommands. Exit codes: 0 success, 1 bad input
// or failure, 2 bad usage, 130 interrupted.

#include <cstdio>
#include <iostream>
#include <vector>

#include "bin/command.h"
#include "core/error.h"
#include "core/files.h"
#include "core/interrupt.h"
#include "core/version.h"

int main(int argc, char** argv) {
  using namespace depthgrasp;
  KeepFrameBuffersInHeap();
  CLI::App app{
      "depthgrasp: Kinect v1 depth recordings to calibrated clouds, hand tracks and grasp forces"};
  app.set_version_flag("--version", std::string("depthgrasp ") + kVersion);
  app.require_subcommand(1);
  std::function<int()> action;
  std::vector<cli::Command> commands = {
      cli::ConvertCommand(),     cli::SynthCommand(), cli::InfoCommand(),
      cli::PresetCommand(),      cli::TrackCommand(), cli::EvaluateCommand(),
      cli::PenCommand(),         cli::ArmCommand(),   cli::GesturesCommand(),
      cli::SimulateCommand(),    cli::DemoCommand(),  cli::CalibrateCommand(),
      cli::CalibrationCommand(), cli::BatchCommand()};
#ifdef DEPTHGRASP_LIVE
  commands.push_back(cli::LiveCommand());
  commands.push_back(cli::RecordCommand());
#endif
  for (const cli::Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    auto run = c.setup(sub);
    sub->callback([&action, run] { action = run; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  InstallInterruptHandlers();
  try {
    return action ? action() : 2;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "depthgrasp: interrupted; %s\n",
                 e.kept().empty() ? "no partial output was kept" : e.kept().c_str());
    return 130;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", e.what());
    return 2;
  } catch (const DataError& e) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", e.what());
    return 1;
  }
}
