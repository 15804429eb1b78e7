// `depthgrasp batch run`: the commands over every recording of a manifest
// (batch_manifest.h), the items of one shard at a time.
// Each step of each recording runs as its own `depthgrasp` process, so a bad
// recording fails only its own item, and its output folder is staged and
// renamed by the command as always. A step whose output holds a batch.json with
// the same content key (manifest entry, options, inputs, software version) is
// skipped: a killed run started again redoes only what is missing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands/batch_manifest.h"

namespace depthgrasp {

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

}  // namespace depthgrasp
