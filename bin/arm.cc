#include <cstdio>
#include <memory>

#include "bin/command.h"
#include "bin/recording_flags.h"
#include "core/error.h"
#include "pipeline/arm.h"

namespace depthgrasp::cli {

namespace {

cv::Vec3d ParseVec3(const std::string& flag, const std::string& text) {
  double a = 0, b = 0, c = 0;
  char end = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &a, &b, &c, &end) != 3 ||
      !std::isfinite(a + b + c))
    throw UsageError(flag + " '" + text + "': expected x,y,z in metres");
  return {a, b, c};
}

}  // namespace

Command ArmCommand() {
  return {"arm",
          "Two-joint servo arm following a tracked point by inverse kinematics (angles.csv, "
          "angles.png; --serial drives an Arduino)",
          [](CLI::App* app) -> std::function<int()> {
            struct Flags {
              ArmRunOptions o;
              RecordingFlags rec;
              std::string ws_min, ws_max;
              bool elbow_down = false;
            };
            auto f = std::make_shared<Flags>();
            auto& a = f->o.arm;
            app->add_option("--track,-t", f->o.track, "folder written by depthgrasp track");
            app->add_option("--input,-i", f->o.input, "recording to track (with -c)");
            app->add_option("--joints", f->o.joints,
                            "forward mode: CSV of frame, shoulder_x..z, elbow_x..z, hand_x..z "
                            "(optional neck_*, hip_* for the torso's vertical)");
            app->add_option("--calibration,-c", f->o.calibration,
                            "calibration YAML or preset:NAME (with -i)");
            app->add_option("--output,-o", f->o.output, "output folder")->required();
            app->add_option("--point", f->o.point,
                            "tracked point to follow: palm_center, index_tip, ... or closest")
                ->capture_default_str();
            app->add_option("--upper-m", a.upper_m, "shoulder to elbow")->capture_default_str();
            app->add_option("--lower-m", a.lower_m, "elbow to hand")->capture_default_str();
            app->add_flag("--elbow-down", f->elbow_down, "bend the elbow the other way");
            app->add_option("--workspace-min", f->ws_min,
                            "workspace box corner x,y,z (m, depth camera frame)");
            app->add_option("--workspace-max", f->ws_max, "the opposite corner");
            app->add_option("--max-deg-per-s", a.max_deg_per_s,
                            "servo command rate limit (0 = none)")
                ->capture_default_str();
            app->add_option("--servo-calibration", f->o.servo_calibration,
                            "YAML with each servo's pulse widths at 0, 90 and 180 degrees");
            app->add_option("--serial", f->o.serial,
                            "serial device of the Arduino (e.g. /dev/ttyACM0): 2-byte packets");
            app->add_option("--baud", f->o.baud, "serial baud rate")->capture_default_str();
            app->add_flag("--realtime", f->o.realtime,
                          "send at the recording's pace (always so with --serial)");
            app->add_flag("--overwrite", f->o.overwrite, "replace an existing output folder");
            AddRecordingFlags(app, &f->rec);
            return [f] {
              f->o.recording = ToRecordingOptions(f->rec);
              f->o.arm.elbow_up = !f->elbow_down;
              if (!f->ws_min.empty())
                f->o.arm.workspace_min_m = ParseVec3("--workspace-min", f->ws_min);
              if (!f->ws_max.empty())
                f->o.arm.workspace_max_m = ParseVec3("--workspace-max", f->ws_max);
              const ArmSummary s = RunArm(f->o);
              std::printf("%s\nwrote %s\n", s.BriefReport().c_str(), f->o.output.string().c_str());
              return 0;
            };
          }};
}

}  // namespace depthgrasp::cli
