// The flags that more than one place spells. The commands add them under these
// names; `batch` builds its children's command lines from them and keeps them
// out of a manifest's options; Python's keyword arguments are their names with
// '_' for '-'. Renaming one here renames it everywhere.
#pragma once

#include <string>
#include <vector>

namespace depthgrasp::commands {

struct Flag {
  const char* name;  // without its dashes: "square-mm"
  char alias = 0;    // the one-letter form ('i' for -i), or 0
  // "--square-mm".
  std::string Long() const { return std::string("--") + name; }
  // CLI11's spelling of both forms: "--input,-i".
  std::string Spec() const { return alias ? Long() + ",-" + std::string(1, alias) : Long(); }
};

namespace flag {
inline constexpr Flag kInput{"input", 'i'};
inline constexpr Flag kOutput{"output", 'o'};
inline constexpr Flag kCalibration{"calibration", 'c'};
inline constexpr Flag kTrack{"track", 't'};
inline constexpr Flag kGroundtruth{"groundtruth", 'g'};
inline constexpr Flag kScenario{"scenario", 's'};
inline constexpr Flag kOverwrite{"overwrite"};
inline constexpr Flag kCaptures{"captures"};
inline constexpr Flag kBoard{"board"};
inline constexpr Flag kSquareMm{"square-mm"};
inline constexpr Flag kLayout{"layout"};
inline constexpr Flag kJobs{"jobs", 'j'};
inline constexpr Flag kShard{"shard"};
}  // namespace flag

// The flags `batch` gives every step of every item itself.
inline const std::vector<Flag>& BatchSetFlags() {
  static const std::vector<Flag> flags = {
      flag::kInput,     flag::kCalibration, flag::kOutput, flag::kTrack,    flag::kGroundtruth,
      flag::kOverwrite, flag::kCaptures,    flag::kBoard,  flag::kSquareMm, flag::kLayout};
  return flags;
}

}  // namespace depthgrasp::commands
