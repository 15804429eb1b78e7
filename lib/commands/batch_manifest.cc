#include "commands/batch_manifest.h"

#include <glob.h>

#include <algorithm>
#include <cstdlib>
#include <set>

#include <yaml-cpp/yaml.h>

#include "commands/flag_names.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace depthgrasp {

const std::vector<std::string>& BatchSteps() {
  static const std::vector<std::string> steps = {"convert", "track",    "evaluate", "simulate",
                                                 "pen",     "gestures", "arm"};
  return steps;
}

namespace {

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

fs::path ResolveFrom(const fs::path& base, const std::string& p) {
  return fs::path(p).is_absolute() ? fs::path(p) : (base / p).lexically_normal();
}

std::vector<fs::path> Expand(const fs::path& base, const std::string& pattern,
                             const std::string& file, const std::string& field) {
  const fs::path full = ResolveFrom(base, pattern);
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

fs::path BatchManifest::Resolve(const std::string& path) const {
  return ResolveFrom(file.parent_path(), path);
}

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
        cal.rfind("preset:", 0) == 0 ? cal : ResolveFrom(base, cal).string();
    for (const fs::path& p :
         Expand(base, Scalar(r["path"], file, field + ".path"), file, field + ".path")) {
      BatchRecording b;
      b.path = p;
      b.calibration = calibration;
      if (r["groundtruth"]) {
        b.groundtruth = ResolveFrom(base, Scalar(r["groundtruth"], file, field + ".groundtruth"));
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
  m.output = ResolveFrom(base, Scalar(root["output"], file, "output"));
  return m;
}

}  // namespace depthgrasp
