// Seeded synthetic recordings written as fakenect folders, with the calibration
// they were rendered through (calibration.yaml) and a summary (synth.json).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "synth/scene.h"

namespace depthgrasp::synth {

struct SynthOptions {
  std::string scene = "planes";              // scene name (see SceneNames())
  uint64_t seed = 1;                         // same seed -> byte-identical output
  int64_t frames = 30;                       // depth frames at 30 fps
  std::string calibration = "preset:paper";  // calibration YAML or preset:NAME
  std::filesystem::path output;              // fakenect folder to create
  bool overwrite = false;                    // replace an existing output
  bool noise = true;                         // axial sensor noise

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct SynthSummary {
  int64_t frames = 0;
  double seconds = 0.0;
  std::string BriefReport() const;
};

// "planes": a wall, the floor, a box sliding across at about 1.2 m and a ball.
std::vector<std::string> SceneNames();
// The scene of frame `index` of a sequence of `frames`.
Scene MakeScene(const std::string& name, int64_t index, int64_t frames);

// Throws UsageError for bad options or an occupied output.
SynthSummary RunSynth(const SynthOptions& options);

}  // namespace depthgrasp::synth
