#include <cstdio>
#include <memory>

#include "commands/batch_report.h"
#include "commands/batch_runner.h"
#include "commands/batch_slurm.h"
#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "core/files.h"

namespace depthgrasp::commands {

namespace {
// This program, which runs the steps (and the array's tasks).
std::filesystem::path Self() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? ProgramDir() / "depthgrasp" : exe;
}
}  // namespace

Command BatchCommand() {
  return {
      "batch",
      "Run the commands over every recording of a manifest (batch.yaml), on this machine or as "
      "a Slurm job array",
      [](CLI::App* app) -> std::function<int()> {
        struct Flags {
          BatchRunOptions run;
          std::string shard = "0/1";
          BatchReportOptions report;
          BatchSlurmOptions slurm;
          std::string which;
        };
        auto f = std::make_shared<Flags>();
        app->require_subcommand(1);
        CLI::App* run = app->add_subcommand(
            "run", "run the manifest's steps for the items whose index is I modulo N");
        run->add_option("manifest", f->run.manifest, "batch.yaml")->required();
        run->add_option(flag::kJobs.Spec(), f->run.jobs, "items at a time")->capture_default_str();
        run->add_option(flag::kShard.Long(), f->shard, "I/N: this run's share of the items")
            ->capture_default_str();
        run->callback([f] { f->which = "run"; });
        CLI::App* report = app->add_subcommand(
            "report", "merge every item's summaries into <output>/report (report.csv, report.png)");
        report->add_option("manifest", f->report.manifest, "batch.yaml")->required();
        report->callback([f] { f->which = "report"; });
        CLI::App* slurm = app->add_subcommand(
            "slurm", "write an sbatch job array (a shard per task) and a report job after it");
        slurm->add_option("manifest", f->slurm.manifest, "batch.yaml")->required();
        slurm->add_option("--array-size", f->slurm.array_size, "array tasks (shards)")
            ->capture_default_str();
        slurm->add_option("--partition", f->slurm.partition, "Slurm partition");
        slurm->add_option("--time", f->slurm.time, "time limit per task")->capture_default_str();
        slurm->add_option("--mem", f->slurm.mem, "memory per task")->capture_default_str();
        slurm
            ->add_option("--cpus-per-task", f->slurm.cpus_per_task,
                         "CPUs per task (its batch run --jobs)")
            ->capture_default_str();
        slurm->add_flag("--submit", f->slurm.submit, "submit both jobs with sbatch");
        slurm->callback([f] { f->which = "slurm"; });
        return [f] {
          if (f->which == "run") {
            ParseShard(f->shard, &f->run.shard, &f->run.shards);
            f->run.program = Self();
            const BatchRunSummary s = RunBatch(f->run);
            std::printf("%s\n", s.BriefReport().c_str());
            return s.steps_failed > 0 ? 1 : 0;
          }
          if (f->which == "report") {
            const int64_t n = WriteBatchReport(f->report);
            std::printf("batch report: %lld recordings\n", static_cast<long long>(n));
            return 0;
          }
          f->slurm.program = Self();
          const auto ids = WriteSlurmScripts(f->slurm);
          if (ids.empty()) {
            std::printf("wrote the sbatch scripts (submit with --submit, or sbatch them)\n");
          } else {
            std::printf("submitted job array %s and report job %s\n", ids[0].c_str(),
                        ids[1].c_str());
          }
          return 0;
        };
      }};
}

}  // namespace depthgrasp::commands
