// `depthgrasp batch`: the commands over every recording of a manifest
// (batch.yaml, see README "Batch runs"), on one machine or as a Slurm job array.
// Each step of each recording runs as its own `depthgrasp` process, so a bad
// recording fails only its own item, and its output folder is staged and
// renamed by the command as always. A step whose output holds a batch.json with
// the same content key (manifest entry, options, inputs, software version) is
// skipped: a killed run started again redoes only what is missing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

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
  // The folder of one recording's step.
  std::filesystem::path StepDir(const BatchRecording& r, const std::string& step) const {
    return output / r.name / step;
  }
};

// The steps a manifest may name, in the order they run.
const std::vector<std::string>& BatchSteps();

struct BatchRunOptions {
  std::filesystem::path manifest;
  int jobs = 1;                   // items at a time
  int shard = 0, shards = 1;      // this run takes the items whose index is shard modulo shards
  std::filesystem::path program;  // the depthgrasp binary the steps run with
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct BatchRunSummary {
  int64_t items = 0;  // recordings in this shard
  int64_t steps_run = 0, steps_skipped = 0, steps_failed = 0, steps_not_run = 0;
  double seconds = 0;
  nlohmann::json ToJson() const;
  std::string BriefReport() const;
};

// The command line of one step of one item, without the program and without
// --overwrite (given when the step's output exists): the step's inputs and
// output, then the manifest's options for it. `with_track`: simulate reads the
// item's track, not its ground truth.
std::vector<std::string> BatchStepArguments(const BatchManifest& m, const BatchRecording& r,
                                            const std::string& step, bool with_track);

// "I/N" -> shard I of N; throws UsageError otherwise.
void ParseShard(const std::string& text, int* shard, int* shards);

// Runs this shard's items; writes failures.csv (failures-IofN.csv for a shard)
// and batch_run.json (batch_run-IofN.json) in the output folder.
BatchRunSummary RunBatch(const BatchRunOptions& options);

struct BatchReportOptions {
  std::filesystem::path manifest;  // the report is derived: it is always rewritten
};

// Merges every item's summaries into <output>/report/: report.csv (one row per
// recording; a step that did not complete is "missing" or "failed", never
// averaged in), report.png and summary.json. Returns the rows written.
int64_t WriteBatchReport(const BatchReportOptions& options);

struct BatchSlurmOptions {
  std::filesystem::path manifest;
  std::filesystem::path program;
  int array_size = 4;
  std::string partition, time = "01:00:00", mem = "4G";
  int cpus_per_task = 1;
  bool submit = false;
  bool Check(std::string* error) const;
};

// Writes <output>/slurm/batch.sbatch (the job array, a shard per task) and
// report.sbatch (the report, after the array); with `submit`, submits both
// (the report with --dependency=afterany on the array: it runs whatever the tasks' exit codes) and
// returns the job ids.
std::vector<std::string> WriteSlurmScripts(const BatchSlurmOptions& options);

}  // namespace depthgrasp
