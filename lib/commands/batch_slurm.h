// `depthgrasp batch slurm`: a manifest as a Slurm job array, a shard per task,
// and its report as a job after them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace depthgrasp {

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
