// `depthgrasp batch`'s manifest (batch.yaml, docs/batch.md): the recordings
// and calibration capture sets, the steps and their options, the output
// folder.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace depthgrasp {

struct BatchRecording {
  std::filesystem::path path;         // absolute
  std::string calibration;            // absolute file or preset:NAME
  std::filesystem::path groundtruth;  // absolute; may be empty
  std::string name;                   // its folder below the output (unique)
  // A calibration capture set (`captures:`): its one step is calibrate.
  bool capture = false;
  std::string board = "8x6", layout = "ir";
  double square_mm = 40;
};

struct BatchManifest {
  std::filesystem::path file;              // absolute
  std::vector<BatchRecording> recordings;  // the recordings, then the capture sets
  std::vector<std::string> steps;          // the recordings' steps, in the order they run
  // Per step, the command's long flags and values from `options:`.
  std::map<std::string, std::vector<std::string>> options;
  std::filesystem::path output;  // absolute

  // Relative paths are taken from the manifest's folder; `path` may be a glob.
  // Throws DataError naming the file and the field.
  static BatchManifest Read(const std::filesystem::path& file);
  // `path` taken from the manifest's folder unless it is absolute (the
  // manifest's paths, and its options' values, where the steps run).
  std::filesystem::path Resolve(const std::string& path) const;
  // The folder of one recording's step.
  std::filesystem::path StepDir(const BatchRecording& r, const std::string& step) const {
    return output / r.name / step;
  }
};

// The steps a manifest may name, in the order they run.
const std::vector<std::string>& BatchSteps();

}  // namespace depthgrasp
