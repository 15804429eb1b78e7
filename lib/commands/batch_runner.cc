#include "commands/batch_runner.h"

#include <fcntl.h>
#include <glob.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgproc.hpp>

#include "commands/flag_names.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/output.h"
#include "core/plot.h"
#include "core/progress.h"
#include "core/version.h"

extern char** environ;

namespace fs = std::filesystem;

namespace depthgrasp {

const std::vector<std::string>& BatchSteps() {
  static const std::vector<std::string> steps = {"convert", "track",    "evaluate", "simulate",
                                                 "pen",     "gestures", "arm"};
  return steps;
}

namespace {

// Flags batch sets itself for every step.
namespace flag = commands::flag;

// A flag batch sets itself, by either of its names ("input", "i").
bool SetByBatch(const std::string& name) {
  for (const commands::Flag& f : commands::BatchSetFlags())
    if (name == f.name || (f.alias && name == std::string(1, f.alias))) return true;
  return false;
}

std::string Scalar(const YAML::Node& n, const std::string& file, const std::string& field) {
  if (!n || !n.IsScalar()) throw DataError({file}, field + ": expected a text value");
  return n.as<std::string>();
}

fs::path Resolve(const fs::path& base, const std::string& p) {
  return fs::path(p).is_absolute() ? fs::path(p) : (base / p).lexically_normal();
}

std::vector<fs::path> Expand(const fs::path& base, const std::string& pattern,
                             const std::string& file, const std::string& field) {
  const fs::path full = Resolve(base, pattern);
  if (pattern.find_first_of("*?[") == std::string::npos) return {full};
  glob_t g{};
  const int rc = ::glob(full.c_str(), 0, nullptr, &g);
  std::vector<fs::path> out;
  for (size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (out.empty()) throw DataError({file}, field + " = '" + pattern + "': matches nothing");
  std::sort(out.begin(), out.end());
  return out;
}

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

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// Rows of a CSV file whose cells may be quoted (RFC 4180), as Csv() writes them.
std::vector<std::vector<std::string>> ReadQuotedCsv(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"', ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(cell), cell.clear();
    } else if (c == '\n') {
      rows.back().push_back(cell), cell.clear();
      rows.emplace_back();
    } else {
      cell += c;
    }
  }
  if (!cell.empty() || !rows.back().empty()) rows.back().push_back(cell);
  if (rows.back().empty()) rows.pop_back();
  return rows;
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
std::string StepKey(const fs::path& cwd, const BatchRecording& r, const std::string& step,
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
    AddFingerprint(Resolve(cwd, *(sc + 1)), &h);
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

nlohmann::json ReadJsonOr(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

// `options:`, per step the command's long flags (near_m or near-m) and values;
// true is the flag alone, false leaves it out.
std::map<std::string, std::vector<std::string>> ReadStepOptions(const YAML::Node& opts,
                                                                const std::set<std::string>& named,
                                                                const std::string& file) {
  std::map<std::string, std::vector<std::string>> out;
  if (opts) {
    if (!opts.IsMap()) throw DataError({file}, "options: expected a map of step: {flag: value}");
    for (const auto& kv : opts) {
      const std::string step = kv.first.as<std::string>();
      if (!named.count(step)) throw DataError({file}, "options." + step + ": not one of the steps");
      if (!kv.second.IsMap())
        throw DataError({file}, "options." + step + ": expected a map {flag: value}");
      auto& args = out[step];
      for (const auto& f : kv.second) {
        std::string flag = f.first.as<std::string>();
        std::replace(flag.begin(), flag.end(), '_', '-');
        const std::string field = "options." + step + "." + flag;
        if (SetByBatch(flag)) throw DataError({file}, field + ": set by batch for every item");
        const std::string value = Scalar(f.second, file, field);
        if (value == "true") {
          args.push_back("--" + flag);
        } else if (value != "false") {
          args.push_back("--" + flag);
          args.push_back(value);
        }
      }
    }
  }
  return out;
}

// Per recording (x: its row in report.csv), the tips' median error and the
// detection rate; a recording without a value leaves a gap.
cv::Mat3b DrawReport(const std::vector<double>& median_mm, const std::vector<double>& detection) {
  constexpr int kWidth = 900, kPanel = 260;
  cv::Mat3b img(2 * kPanel + 25, kWidth, cv::Vec3b(255, 255, 255));
  std::vector<double> x(median_mm.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  double top = 10;
  for (double v : median_mm)
    if (std::isfinite(v)) top = std::max(top, 10 * std::ceil(v / 10 + 0.1));
  const double x1 = std::max<double>(1, static_cast<double>(x.size()) - 1);
  TracePlot a(img(cv::Rect(0, 0, kWidth, kPanel)), 0, x1, 0, top,
              "thumb+index median 3D error (mm) per recording; gaps: missing or failed", "");
  a.YTicks(top / 5, "%.0f");
  a.Line(x, median_mm, {200, 100, 30}, 2);
  TracePlot b(img(cv::Rect(0, kPanel, kWidth, kPanel + 25)), 0, x1, 0, 100,
              "both tips detected (% of the frames where both are visible)",
              "recording (row of report.csv, from 0)");
  b.YTicks(20, "%.0f");
  b.XTicks(std::min<int>(10, std::max<int>(1, static_cast<int>(x.size()) - 1)), "%.0f");
  b.Line(x, detection, {40, 150, 40}, 2);
  for (size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(median_mm[i]))
      cv::circle(img, {a.X(x[i]), a.Y(median_mm[i])}, 4, {200, 100, 30}, cv::FILLED);
    if (std::isfinite(detection[i]))
      cv::circle(img, {b.X(x[i]), kPanel + b.Y(detection[i])}, 4, {40, 150, 40}, cv::FILLED);
  }
  return img;
}

}  // namespace

namespace {

// The manifest's YAML: a map of the known fields.
YAML::Node LoadManifest(const fs::path& path, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::BadFile&) {
    throw DataError({file}, "cannot read the manifest");
  } catch (const YAML::Exception& e) {
    throw DataError({file}, std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw DataError({file}, "expected a map with recordings, steps and output");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "recordings" && key != "captures" && key != "steps" && key != "options" &&
        key != "output")
      throw DataError({file}, key +
                                  ": unknown field (expected recordings, captures, steps, options, "
                                  "output)");
  }
  return root;
}

// The steps the manifest names, with calibrate (capture sets are calibrated
// whether or not the list names it); into `steps` in the order they run.
std::set<std::string> ReadSteps(const YAML::Node& root, const std::string& file,
                                std::vector<std::string>* steps_in_order) {
  const YAML::Node steps = root["steps"];
  const bool has_recordings = static_cast<bool>(root["recordings"]);
  if (has_recordings && (!steps || !steps.IsSequence() || steps.size() == 0))
    throw DataError({file}, "steps: expected a list, e.g. [track, evaluate]");
  if (!has_recordings && !root["captures"])
    throw DataError({file}, "recordings: expected a list of {path, calibration, groundtruth}");
  std::set<std::string> named = {"calibrate"};
  for (size_t i = 0; steps && steps.IsSequence() && i < steps.size(); ++i) {
    const std::string s = Scalar(steps[i], file, "steps[" + std::to_string(i) + "]");
    if (s == "calibrate") continue;
    if (std::find(BatchSteps().begin(), BatchSteps().end(), s) == BatchSteps().end())
      throw DataError({file}, "steps[" + std::to_string(i) + "] = '" + s +
                                  "': expected convert, track, evaluate, simulate, pen, gestures, "
                                  "arm or calibrate");
    named.insert(s);
  }
  for (const auto& s : BatchSteps())
    if (named.count(s)) steps_in_order->push_back(s);
  if (named.count("evaluate") && !named.count("track"))
    throw DataError({file}, "steps: evaluate scores the track step's output: add track");
  return named;
}

// A capture set's board, layout and square size (`field`: its place in the manifest).
BatchRecording CaptureSpec(const YAML::Node& c, const std::string& file, const std::string& field) {
  if (!c.IsMap()) throw DataError({file}, field + ": expected {path, board, square_mm, layout}");
  BatchRecording b;
  b.capture = true;
  if (c["board"]) b.board = Scalar(c["board"], file, field + ".board");
  if (c["layout"]) b.layout = Scalar(c["layout"], file, field + ".layout");
  if (c["square_mm"]) {
    const std::string v = Scalar(c["square_mm"], file, field + ".square_mm");
    char* end = nullptr;
    b.square_mm = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(b.square_mm > 0))
      throw DataError({file}, field + ".square_mm = '" + v + "': expected a size in mm > 0");
  }
  return b;
}

}  // namespace

BatchManifest BatchManifest::Read(const fs::path& file_in) {
  BatchManifest m;
  m.file = fs::absolute(file_in).lexically_normal();
  const std::string file = file_in.string();
  const fs::path base = m.file.parent_path();
  const YAML::Node root = LoadManifest(m.file, file);
  const std::set<std::string> named = ReadSteps(root, file, &m.steps);
  m.options = ReadStepOptions(root["options"], named, file);
  // Recordings.
  const YAML::Node recs = root["recordings"];
  if (recs && (!recs.IsSequence() || recs.size() == 0))
    throw DataError({file}, "recordings: expected a list of {path, calibration, groundtruth}");
  std::set<std::string> names;
  auto add = [&](BatchRecording b, const std::string& field) {
    b.name = b.path.filename().string();
    if (b.name.empty()) b.name = b.path.parent_path().filename().string();
    if (!names.insert(b.name).second)
      throw DataError({file}, field + ".path: a second entry named '" + b.name +
                                  "' (their outputs would share a folder)");
    m.recordings.push_back(b);
  };
  for (size_t i = 0; recs && i < recs.size(); ++i) {
    const std::string field = "recordings[" + std::to_string(i) + "]";
    const YAML::Node r = recs[i];
    if (!r.IsMap()) throw DataError({file}, field + ": expected {path, calibration}");
    const std::string cal = Scalar(r["calibration"], file, field + ".calibration");
    const std::string calibration =
        cal.rfind("preset:", 0) == 0 ? cal : Resolve(base, cal).string();
    for (const fs::path& p :
         Expand(base, Scalar(r["path"], file, field + ".path"), file, field + ".path")) {
      BatchRecording b;
      b.path = p;
      b.calibration = calibration;
      if (r["groundtruth"]) {
        b.groundtruth = Resolve(base, Scalar(r["groundtruth"], file, field + ".groundtruth"));
      } else if (fs::exists(p / "groundtruth.csv")) {
        b.groundtruth = p / "groundtruth.csv";
      }
      add(b, field);
    }
  }
  const YAML::Node caps = root["captures"];
  if (caps && (!caps.IsSequence() || caps.size() == 0))
    throw DataError({file}, "captures: expected a list of {path, board, square_mm, layout}");
  for (size_t i = 0; caps && i < caps.size(); ++i) {
    const std::string field = "captures[" + std::to_string(i) + "]";
    const YAML::Node c = caps[i];
    BatchRecording b = CaptureSpec(c, file, field);
    for (const fs::path& p :
         Expand(base, Scalar(c["path"], file, field + ".path"), file, field + ".path")) {
      b.path = p;
      add(b, field);
    }
  }
  m.output = Resolve(base, Scalar(root["output"], file, "output"));
  return m;
}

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
      const std::string key = StepKey(cwd, r, step, args, keys.count("track") ? keys["track"] : "");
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

int64_t WriteBatchReport(const BatchReportOptions& o) {
  const BatchManifest m = BatchManifest::Read(o.manifest);
  // Failures of every shard.
  std::map<std::pair<std::string, std::string>, std::string> failed;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(m.output, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("failures", 0) != 0 || e.path().extension() != ".csv") continue;
    for (const auto& row : ReadQuotedCsv(e.path()))
      if (row.size() == 3 && row[0] != "recording") failed[{row[0], row[1]}] = row[2];
  }
  auto status = [&](const BatchRecording& r, const std::string& step) -> std::string {
    if (failed.count({r.name, step})) return "failed";
    return fs::exists(m.StepDir(r, step) / "batch.json") ? "done" : "missing";
  };
  auto num = [](const nlohmann::json& j, std::initializer_list<const char*> path) -> std::string {
    const nlohmann::json* p = &j;
    for (const char* k : path) {
      if (!p->is_object() || !p->contains(k)) return "";
      p = &(*p)[k];
    }
    if (!p->is_number()) return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", p->get<double>());
    return buf;
  };
  std::string header = "recording";
  for (const auto& s : m.steps) header += "," + s;
  header +=
      ",frames,tracked_share,tracker_cpu_ms_median,tips_median_mm,tips_p95_mm,detection_rate,"
      "identity_swaps,max_force_thumb_n,max_force_index_n,max_lift_m";
  const bool captures = std::any_of(m.recordings.begin(), m.recordings.end(),
                                    [](const BatchRecording& r) { return r.capture; });
  if (captures) header += ",calibrate,reprojection_rms_px,depth_rms_mm";
  std::string csv = header + "\n";
  std::vector<std::string> labels;
  std::vector<double> medians, detection;
  for (const auto& r : m.recordings) {
    std::string row = Csv(r.name);
    if (r.capture) {  // a capture set: only its calibration's columns
      row += std::string(m.steps.size() + 10, ',');
      const std::string st = status(r, "calibrate");
      nlohmann::json rep;
      if (st == "done") rep = ReadJsonOr(m.StepDir(r, "calibrate") / "calibration_report.json");
      const std::string depth = num(rep, {"report", "depth_model", "rms_m"});
      row += "," + st + "," + num(rep, {"report", "intrinsics", "rms_px"}) + "," +
             (depth.empty() ? "" : std::to_string(1000 * std::stod(depth)));
      csv += row + "\n";
      continue;
    }
    for (const auto& s : m.steps) row += "," + status(r, s);
    nlohmann::json track, eval, sim;
    if (status(r, "track") == "done") track = ReadJsonOr(m.StepDir(r, "track") / "summary.json");
    if (status(r, "evaluate") == "done")
      eval = ReadJsonOr(m.StepDir(r, "evaluate") / "evaluation.json");
    if (status(r, "simulate") == "done")
      sim = ReadJsonOr(m.StepDir(r, "simulate") / "summary.json");
    std::string tracked_share;
    if (track.is_object()) {
      const auto& s = track["summary"];
      const double frames = s.value("frames", 0.0);
      const double tracked =
          s.contains("status_counts") ? s["status_counts"].value("tracked", 0.0) : 0.0;
      if (frames > 0) tracked_share = std::to_string(tracked / frames);
    }
    std::string detection_rate;
    if (eval.is_object()) {
      const auto& e = eval["evaluation"];
      const double v = e.value("frames_both_tips_visible", 0.0);
      if (v > 0) detection_rate = std::to_string(e.value("frames_both_tips_detected", 0.0) / v);
    }
    row += "," + num(track, {"summary", "frames"}) + "," + tracked_share + "," +
           num(track, {"summary", "cpu_ms_median"}) + "," +
           num(eval, {"evaluation", "tips_error_3d_mm", "median"}) + "," +
           num(eval, {"evaluation", "tips_error_3d_mm", "p95"}) + "," + detection_rate + "," +
           num(eval, {"evaluation", "identity_swaps"}) + "," +
           num(sim, {"summary", "max_force_thumb_n"}) + "," +
           num(sim, {"summary", "max_force_index_n"}) + "," + num(sim, {"summary", "max_lift_m"});
    if (captures) row += ",,,";
    csv += row + "\n";
    const std::string med = num(eval, {"evaluation", "tips_error_3d_mm", "median"});
    labels.push_back(r.name);
    medians.push_back(med.empty() ? std::nan("") : std::stod(med));
    detection.push_back(detection_rate.empty() ? std::nan("") : 100 * std::stod(detection_rate));
  }
  StagedOutputDir out(m.output / "report", true);
  WriteFileAtomic(out.staging() / "report.csv", csv);
  if (std::find(m.steps.begin(), m.steps.end(), "evaluate") != m.steps.end()) {
    if (!media::WriteImage(out.staging() / "report.png", DrawReport(medians, detection)))
      throw IoError((m.output / "report" / "report.png").string() + ": cannot write PNG");
  }
  nlohmann::json j = SummaryHeader("batch report", {{"manifest", m.file.string()}});
  j["recordings"] = labels;
  j["steps"] = m.steps;
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return static_cast<int64_t>(m.recordings.size());
}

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
