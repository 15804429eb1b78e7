#include "commands/batch_slurm.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>

#include "commands/batch_manifest.h"
#include "commands/flag_names.h"
#include "core/check.h"
#include "core/error.h"
#include "core/output.h"
#include "core/version.h"

namespace fs = std::filesystem;

namespace depthgrasp {

namespace {
namespace flag = commands::flag;
}  // namespace

bool BatchSlurmOptions::Check(std::string* error) const {
  return OptionCheck("batch slurm", error)
      .Required("manifest", manifest.string())
      .That(array_size >= 1, "array-size", std::to_string(array_size), "must be at least 1")
      .That(cpus_per_task >= 1, "cpus-per-task", std::to_string(cpus_per_task),
            "must be at least 1")
      .ok();
}

std::vector<std::string> WriteSlurmScripts(const BatchSlurmOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const BatchManifest m = BatchManifest::Read(o.manifest);
  const fs::path dir = m.output / "slurm";
  fs::create_directories(dir);
  const int tasks = std::min<int>(o.array_size, static_cast<int>(m.recordings.size()));
  auto q = [](const std::string& s) {
    std::string r = "'";
    for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return r + "'";
  };
  auto head = [&](const std::string& name, const std::string& log) {
    std::string s = "#!/bin/bash\n#SBATCH --job-name=" + name + "\n";
    if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
    s += "#SBATCH --time=" + o.time + "\n#SBATCH --mem=" + o.mem + "\n";
    s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
    s += "#SBATCH --output=" + (dir / log).string() + "\n";
    return s;
  };
  std::string array = head("depthgrasp-batch", "task-%a.log");
  array += "#SBATCH --array=0-" + std::to_string(tasks - 1) + "\n";
  array += "# One shard of " + m.file.string() + " per array task (depthgrasp " + kVersion +
           ").\nset -euo pipefail\nexec " + q(o.program.string()) + " batch run " +
           q(m.file.string()) + " " + flag::kJobs.Long() + " " + std::to_string(o.cpus_per_task) +
           " " + flag::kShard.Long() + " \"${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}\"\n";
  std::string report = head("depthgrasp-report", "report.log");
  report += "# The report of " + m.file.string() + ", after every array task.\nset -euo " +
            "pipefail\nexec " + q(o.program.string()) + " batch report " + q(m.file.string()) +
            "\n";
  WriteFileAtomic(dir / "batch.sbatch", array);
  WriteFileAtomic(dir / "report.sbatch", report);
  ::chmod((dir / "batch.sbatch").c_str(), 0755);
  ::chmod((dir / "report.sbatch").c_str(), 0755);
  if (!o.submit) return {};
  auto sbatch = [&](const std::string& args) {
    const std::string cmd = "sbatch --parsable " + args;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) throw IoError("sbatch: cannot run");
    char buf[128] = {0};
    const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
    const int rc = ::pclose(p);
    std::string id = got ? std::string(buf) : "";
    id = id.substr(0, id.find_first_of(";\n"));
    if (rc != 0 || id.empty()) throw IoError("sbatch " + args + ": submission failed");
    return id;
  };
  const std::string job = sbatch(q((dir / "batch.sbatch").string()));
  const std::string rep =
      // afterany: the report exists to show the failures, so it runs whatever the tasks' exit
      // codes.
      sbatch("--dependency=afterany:" + job + " " + q((dir / "report.sbatch").string()));
  return {job, rep};
}

}  // namespace depthgrasp
