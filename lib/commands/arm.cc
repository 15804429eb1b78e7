#include <cstdio>
#include <memory>

#include "commands/app_flags.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "pipeline/arm.h"

namespace depthgrasp::commands {

Command ArmCommand() {
  return {
      "arm",
      "Two-joint servo arm following a tracked point by inverse kinematics (angles.csv, "
      "angles.png; --serial drives an Arduino)",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          ArmRunOptions o;
          RecordingFlags rec;
          ArmFlags arm;
        };
        auto f = std::make_shared<Flags>();
        app->add_option(flag::kTrack.Spec(), f->o.track, "folder written by depthgrasp track");
        app->add_option(flag::kInput.Spec(), f->o.input, "recording to track");
        app->add_option("--joints", f->o.joints,
                        "forward mode: CSV of frame, shoulder_x..z, elbow_x..z, hand_x..z "
                        "(optional neck_*, hip_* for the torso's vertical)");
        app->add_option(flag::kCalibration.Spec(), f->o.calibration, kRecordingCalibrationHelp);
        app->add_option(flag::kOutput.Spec(), f->o.output, "output folder")->required();
        AddArmFlags(app, &f->o.arm, &f->o.point, &f->o.servo_calibration, &f->o.serial, &f->arm);
        app->add_option("--baud", f->o.baud, "serial baud rate")->capture_default_str();
        app->add_flag("--realtime", f->o.realtime,
                      "send at the recording's pace (always so with --serial)");
        app->add_flag(flag::kOverwrite.Long(), f->o.overwrite, "replace an existing output folder");
        AddRecordingFlags(app, &f->rec);
        return [f] {
          f->o.recording = ToRecordingOptions(f->rec);
          ApplyArmFlags(f->arm, &f->o.arm);
          const ArmSummary s = RunArm(f->o);
          std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
