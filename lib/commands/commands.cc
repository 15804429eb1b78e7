#include "commands/command.h"

namespace depthgrasp::commands {

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = [] {
    std::vector<Command> c = {ConvertCommand(),     SynthCommand(), InfoCommand(),
                              PresetCommand(),      TrackCommand(), EvaluateCommand(),
                              PenCommand(),         ArmCommand(),   GesturesCommand(),
                              SimulateCommand(),    DemoCommand(),  CalibrateCommand(),
                              CalibrationCommand(), BatchCommand()};
#ifdef DEPTHGRASP_LIVE
    c.push_back(LiveCommand());
    c.push_back(RecordCommand());
#endif
    return c;
  }();
  return commands;
}

}  // namespace depthgrasp::commands
