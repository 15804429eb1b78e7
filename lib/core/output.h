// Outputs are staged in a sibling temporary folder and renamed into place when
// complete, so a failure or Ctrl-C never leaves a half-written result, and an
// existing result is replaced only with overwrite = true.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace depthgrasp {

// Removes the staging folders and files of `final_path` that processes of this
// host left behind when they were killed (SIGKILL, the OOM killer, a Slurm time
// limit), saying so in one line each on stderr. The staged outputs below call it
// on start. Returns what it removed.
std::vector<std::filesystem::path> RemoveStalePartials(const std::filesystem::path& final_path);

class StagedOutputDir {
 public:
  // Throws UsageError if `final_dir` exists and is not empty while overwrite is false.
  StagedOutputDir(std::filesystem::path final_dir, bool overwrite);
  // Removes the staging folder unless Commit() ran.
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  // Folder to write into until Commit().
  const std::filesystem::path& staging() const { return staging_; }
  // Moves the staged folder to its final name (replacing an older one).
  void Commit();

 private:
  std::filesystem::path final_, staging_;
  bool overwrite_;
  bool committed_ = false;
};

// Files that appear together or not at all (a result file and its report
// beside it): each is written to a hidden sibling name, and Commit() renames
// them all into place. Refuses existing files without overwrite.
class StagedFiles {
 public:
  StagedFiles(std::vector<std::filesystem::path> finals, bool overwrite);
  // Removes the staged files unless Commit() ran.
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  // Where to write the k-th file until Commit().
  const std::filesystem::path& staging(size_t k) const { return staged_.at(k); }
  void Commit();

 private:
  std::vector<std::filesystem::path> finals_, staged_;
  bool overwrite_, committed_ = false;
};

// Refuses an existing non-empty output without overwrite (UsageError).
void CheckOutputFree(const std::filesystem::path& path, bool overwrite);

// Writes `text` to `path` through a temporary file and rename.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& text);
void WriteJsonAtomic(const std::filesystem::path& path, const nlohmann::json& value);

// The header every summary JSON starts with: {"tool": "depthgrasp <command>",
// "version", "created" (UTC; left out where outputs must be byte-identical for
// the same inputs), "options"}; callers add their own sections.
nlohmann::json SummaryHeader(const std::string& command, nlohmann::json options,
                             bool timestamped = true);
// What every command that writes a folder does, in this order: its options
// checked (a UsageError with the check's message), the folder refused while it
// holds a result and overwrite is false, the work written under a staging
// name, then the summary (SummaryHeader and the command's own sections)
// written into it and the folder renamed into place. Destroyed before Commit,
// it leaves nothing behind. `Options` has Check(std::string*), ToJson(),
// `output` and `overwrite`.
class CommandOutput {
 public:
  // Where the summary goes in the folder, and whether it says when it was
  // written (not where the same inputs must give the same bytes).
  struct Summary {
    std::string file;
    bool timestamped;
  };

  template <class Options>
  CommandOutput(std::string command, const Options& options,
                Summary summary = {"summary.json", true})
      : CommandOutput(std::move(command), Checked(options), options.output, options.overwrite,
                      std::move(summary)) {}
  CommandOutput(const CommandOutput&) = delete;
  CommandOutput& operator=(const CommandOutput&) = delete;

  // The folder to write into until Commit; it is staged by the first call, so
  // that inputs can be opened (and refused) before anything is created.
  const std::filesystem::path& dir();
  // Seconds since the options were checked.
  double seconds() const;
  // Writes the summary (the header, then `sections`: an object, or null for
  // none) and renames the folder into place.
  void Commit(const nlohmann::json& sections);

 private:
  CommandOutput(std::string command, nlohmann::json options, std::filesystem::path output,
                bool overwrite, Summary summary);
  template <class Options>
  static nlohmann::json Checked(const Options& options) {
    std::string why;
    if (!options.Check(&why)) throw UsageError(why);
    return options.ToJson();
  }

  std::string command_;
  nlohmann::json options_;
  std::filesystem::path output_;
  bool overwrite_;
  Summary summary_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::optional<StagedOutputDir> staged_;
};

// An optional path or text option as a summary records it: null when not given.
nlohmann::json OptionalJson(const std::string& value);
// ISO 8601 UTC time stamp for summaries.
std::string IsoTimestampUtc();

}  // namespace depthgrasp
