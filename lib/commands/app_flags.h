// Flags of the applications (pen, gestures, arm), shared by their offline
// commands and `live --app`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/app_run.h"

namespace depthgrasp::commands {

// The pen's band, region, strokes and zones; --truth.
struct PenFlags {
  std::string region;
  std::vector<std::string> zones;
};
void AddPenFlags(CLI::App* app, PenOptions* pen, std::filesystem::path* truth, PenFlags* flags);
// Parses the region and zones into `pen` (UsageError naming the flag).
void ApplyPenFlags(const PenFlags& flags, PenOptions* pen);

// The recogniser's parameters, the NXT link and its motors (not --baud); --labels.
void AddGestureFlags(CLI::App* app, GestureOptions* gestures, NxtOptions* motors, std::string* nxt,
                     std::filesystem::path* labels);

// The arm's geometry, limits, servo calibration, followed point and serial link (not --baud).
struct ArmFlags {
  std::string ws_min, ws_max;
  bool elbow_down = false;
};
void AddArmFlags(CLI::App* app, ArmOptions* arm, std::string* point,
                 std::filesystem::path* servo_calibration, std::string* serial, ArmFlags* flags);
void ApplyArmFlags(const ArmFlags& flags, ArmOptions* arm);

}  // namespace depthgrasp::commands
