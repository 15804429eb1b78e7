#include "commands/batch_runner.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include "commands/batch_files.h"
#include "commands/flag_names.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/progress.h"
#include "core/version.h"

extern char** environ;

namespace fs = std::filesystem;

namespace depthgrasp {

namespace {

namespace flag = commands::flag;

// FNV-1a, 64 bits: the content key of a step.
struct Hasher {
  uint64_t h = 1469598103934665603ull;
  void Add(const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xff) * 1099511628211ull;  // separator
  }
  std::string Hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

// Names, sizes and modification times of a file or of every file below a folder.
void AddFingerprint(const fs::path& p, Hasher* h) {
  std::error_code ec;
  auto add = [&](const fs::path& f) {
    struct stat st {};
    if (::stat(f.c_str(), &st) != 0) return;
    h->Add(f.lexically_relative(p).string() + ":" + std::to_string(st.st_size) + ":" +
           std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec));
  };
  if (fs::is_directory(p, ec)) {
    std::vector<fs::path> files;
    for (fs::recursive_directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
      if (it->is_regular_file(ec)) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) add(f);
  } else {
    h->Add(p.filename().string());
    add(p);
  }
}

std::string ShardSuffix(int shard, int shards) {
  return shards == 1 ? "" : "-" + std::to_string(shard) + "of" + std::to_string(shards);
}

// The last "depthgrasp: error: ..." line of a step's log, or what ended it.
std::string FailureMessage(const fs::path& log, int status) {
  std::ifstream in(log);
  std::string line, found;
  while (std::getline(in, line))
    if (line.rfind("depthgrasp: error: ", 0) == 0) found = line.substr(19);
  if (!found.empty()) return found;
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exit code " + std::to_string(WEXITSTATUS(status)) + " (see " + log.string() + ")";
}

// What a step writes: its folder, or for calibrate the calibration file in it
// (the report beside it).
fs::path StepOutput(const BatchManifest& m, const BatchRecording& r, const std::string& step) {
  const fs::path dir = m.StepDir(r, step);
  return step == "calibrate" ? dir / "calibration.yaml" : dir;
}

// The content key of a step: the software version, its arguments and the
// fingerprints of what it reads (for evaluate and simulate, the track's key).
std::string StepKey(const BatchManifest& m, const BatchRecording& r, const std::string& step,
                    const std::vector<std::string>& args, const std::string& track_key) {
  Hasher h;
  h.Add(std::string("depthgrasp ") + kVersion);
  for (const auto& a : args) h.Add(a);
  if (step == "evaluate" || step == "simulate") {
    h.Add(track_key);
    if (!r.groundtruth.empty()) AddFingerprint(r.groundtruth, &h);
  } else {
    AddFingerprint(r.path, &h);
    if (!r.capture && r.calibration.rfind("preset:", 0) != 0) AddFingerprint(r.calibration, &h);
  }
  if (const auto sc = std::find(args.begin(), args.end(), flag::kScenario.Long());
      sc != args.end() && sc + 1 != args.end())
    AddFingerprint(m.Resolve(*(sc + 1)), &h);
  return h.Hex();
}

struct StepResult {
  int status = 0;
  double wall_s = 0, cpu_s = 0;  // the step's process: elapsed, user + system
};

// Runs `program args...` in `cwd` with stdout and stderr to `log`.
StepResult Spawn(const fs::path& program, const std::vector<std::string>& args, const fs::path& cwd,
                 const fs::path& log) {
  const auto start = std::chrono::steady_clock::now();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
  std::vector<std::string> all = {program.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, program.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw IoError(program.string() + ": cannot start: " + std::strerror(rc));
  StepResult r;
  struct rusage ru {};
  while (wait4(pid, &r.status, 0, &ru) < 0 && errno == EINTR) {
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s =
      ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  return r;
}

struct Failure {
  std::string recording, step, error;
};

}  // namespace

void ParseShard(const std::string& text, int* shard, int* shards) {
  int i = -1, n = -1;
  char slash = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", &i, &slash, &n) != 3 || slash != '/' || n < 1 || i < 0 ||
      i >= n)
    throw UsageError("shard = '" + text + "': expected I/N with 0 <= I < N, e.g. 0/4");
  *shard = i, *shards = n;
}

bool BatchRunOptions::Check(std::string* error) const {
  return OptionCheck("batch run", error)
      .Required("manifest", manifest.string())
      .That(jobs >= 1, "jobs", std::to_string(jobs), "must be at least 1")
      .That(shards >= 1 && shard >= 0 && shard < shards, "shard",
            std::to_string(shard) + "/" + std::to_string(shards), "expected 0 <= I < N")
      .ok();
}

nlohmann::json BatchRunOptions::ToJson() const {
  return {{"manifest", manifest.string()}, {"jobs", jobs}, {"shard", shard}, {"shards", shards}};
}

nlohmann::json BatchRunSummary::ToJson() const {
  return {{"items", items},
          {"steps_run", steps_run},
          {"steps_skipped", steps_skipped},
          {"steps_failed", steps_failed},
          {"steps_not_run", steps_not_run},
          {"seconds", seconds}};
}

std::string BatchRunSummary::BriefReport() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "batch: %lld recordings, %lld steps run, %lld up to date, %lld failed, %lld not "
                "run after a failure, %.1f s",
                static_cast<long long>(items), static_cast<long long>(steps_run),
                static_cast<long long>(steps_skipped), static_cast<long long>(steps_failed),
                static_cast<long long>(steps_not_run), seconds);
  return buf;
}

std::vector<std::string> BatchStepArguments(const BatchManifest& m, const BatchRecording& r,
                                            const std::string& step, bool with_track) {
  std::vector<std::string> args = {step};
  const fs::path track = m.StepDir(r, "track");
  if (step == "calibrate") {
    char square[32];
    std::snprintf(square, sizeof square, "%.17g", r.square_mm);
    args.insert(args.end(), {flag::kCaptures.Long(), r.path.string(), flag::kBoard.Long(), r.board,
                             flag::kSquareMm.Long(), square, flag::kLayout.Long(), r.layout});
  } else if (step == "evaluate") {
    args.insert(args.end(), {flag::kTrack.Long(), track.string(), flag::kGroundtruth.Long(),
                             r.groundtruth.string()});
  } else if (step == "simulate") {
    if (with_track) {
      args.insert(args.end(), {flag::kTrack.Long(), track.string()});
    } else {
      args.insert(args.end(), {flag::kGroundtruth.Long(), r.groundtruth.string()});
    }
  } else {
    args.insert(args.end(),
                {flag::kInput.Long(), r.path.string(), flag::kCalibration.Long(), r.calibration});
  }
  args.insert(args.end(), {flag::kOutput.Long(), StepOutput(m, r, step).string()});
  const auto opt = m.options.find(step);
  if (opt != m.options.end()) args.insert(args.end(), opt->second.begin(), opt->second.end());
  return args;
}

BatchRunSummary RunBatch(const BatchRunOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  const BatchManifest m = BatchManifest::Read(o.manifest);
  const fs::path cwd = m.file.parent_path();
  std::vector<size_t> mine;
  for (size_t i = 0; i < m.recordings.size(); ++i)
    if (static_cast<int>(i % static_cast<size_t>(o.shards)) == o.shard) mine.push_back(i);
  fs::create_directories(m.output);

  BatchRunSummary summary;
  summary.items = static_cast<int64_t>(mine.size());
  std::vector<Failure> failures;
  std::mutex mu;
  std::atomic<size_t> next{0};
  Progress progress("batch", summary.items);

  const std::vector<std::string> calibrate_only = {"calibrate"};
  auto run_item = [&](const BatchRecording& r) {
    std::map<std::string, std::string> keys;  // step -> content key
    std::string failed;                       // the step that failed
    for (const std::string& step : r.capture ? calibrate_only : m.steps) {
      const fs::path dir = m.StepDir(r, step);
      if (!failed.empty()) {
        std::lock_guard<std::mutex> lock(mu);
        ++summary.steps_not_run;
        failures.push_back({r.name, step, "not run: " + failed + " failed"});
        continue;
      }
      const fs::path written = StepOutput(m, r, step);
      std::vector<std::string> args = BatchStepArguments(m, r, step, keys.count("track") > 0);
      const std::string key = StepKey(m, r, step, args, keys.count("track") ? keys["track"] : "");
      keys[step] = key;
      const nlohmann::json done = ReadJsonOr(dir / "batch.json");
      if (done.is_object() && done.value("key", "") == key) {
        std::lock_guard<std::mutex> lock(mu);
        ++summary.steps_skipped;
        continue;
      }
      if (InterruptRequested()) return;
      if (fs::exists(written)) args.push_back(flag::kOverwrite.Long());
      fs::create_directories(step == "calibrate" ? dir : m.output / r.name);
      const fs::path log = m.output / r.name / (step + ".log");
      const StepResult result = Spawn(o.program, args, cwd, log);
      const int status = result.status;
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        WriteJsonAtomic(dir / "batch.json", {{"key", key},
                                             {"step", step},
                                             {"recording", r.path.string()},
                                             {"arguments", args},
                                             {"version", kVersion},
                                             {"wall_s", result.wall_s},
                                             {"cpu_s", result.cpu_s},
                                             {"created", IsoTimestampUtc()}});
        std::lock_guard<std::mutex> lock(mu);
        ++summary.steps_run;
      } else {
        if (InterruptRequested()) return;
        failed = step;
        std::lock_guard<std::mutex> lock(mu);
        ++summary.steps_failed;
        failures.push_back({r.name, step, FailureMessage(log, status)});
      }
    }
  };
  auto worker = [&] {
    for (size_t k = next++; k < mine.size() && !InterruptRequested(); k = next++) {
      run_item(m.recordings[mine[k]]);
      progress.Advance();
    }
  };
  std::vector<std::thread> threads;
  const int n = std::max(1, std::min<int>(o.jobs, static_cast<int>(mine.size())));
  for (int t = 1; t < n; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  progress.Finish();
  ThrowIfInterrupted();

  std::string csv = "recording,step,error\n";
  for (const auto& f : failures) csv += Csv(f.recording) + "," + f.step + "," + Csv(f.error) + "\n";
  const std::string suffix = ShardSuffix(o.shard, o.shards);
  WriteFileAtomic(m.output / ("failures" + suffix + ".csv"), csv);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json j = SummaryHeader("batch run", o.ToJson());
  j["summary"] = summary.ToJson();
  j["steps"] = m.steps;
  WriteJsonAtomic(m.output / ("batch_run" + suffix + ".json"), j);
  return summary;
}

}  // namespace depthgrasp
