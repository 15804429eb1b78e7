// CommandOutput, the scaffold of every command that writes a folder: what it
// refuses, what it leaves behind, and the summary it writes.
#include "core/output.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/version.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

namespace fs = std::filesystem;

struct Options {
  fs::path output;
  bool overwrite = false;
  int frames = 3;
  bool Check(std::string* error) const {
    if (frames >= 1) return true;
    *error = "demo.frames = " + std::to_string(frames) + ": must be >= 1";
    return false;
  }
  nlohmann::json ToJson() const { return {{"output", output.string()}, {"frames", frames}}; }
};

std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(CommandOutput, WritesTheSummaryAndRenamesTheFolderIntoPlace) {
  test::TempDir tmp;
  Options o;
  o.output = tmp / "out";
  {
    CommandOutput out("demo", o);
    EXPECT_FALSE(fs::exists(o.output));
    std::ofstream(out.dir() / "result.csv") << "a\n1\n";
    EXPECT_FALSE(fs::exists(o.output));  // staged under another name until Commit
    EXPECT_GE(out.seconds(), 0.0);
    out.Commit({{"summary", {{"rows", 1}}}});
  }
  EXPECT_EQ(Entries(tmp.path()), std::vector<std::string>{"out"});
  EXPECT_EQ(Entries(o.output), (std::vector<std::string>{"result.csv", "summary.json"}));
  std::ifstream in(o.output / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("tool"), "depthgrasp demo");
  EXPECT_EQ(j.at("version"), kVersion);
  EXPECT_TRUE(j.contains("created"));
  EXPECT_EQ(j.at("options").at("frames"), 3);
  EXPECT_EQ(j.at("summary").at("rows"), 1);
}

TEST(CommandOutput, ASummaryOfItsOwnNameWithoutTheClock) {
  test::TempDir tmp;
  Options o;
  o.output = tmp / "out";
  CommandOutput out("demo", o, {"demo.json", false});
  out.Commit({{"frames", 3}});
  std::ifstream in(o.output / "demo.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_FALSE(j.contains("created"));
  EXPECT_EQ(j.at("frames"), 3);
  EXPECT_FALSE(fs::exists(o.output / "summary.json"));
}

TEST(CommandOutput, BadOptionsAndATakenFolderAreRefusedBeforeAnythingIsWritten) {
  test::TempDir tmp;
  Options o;
  o.output = tmp / "out";
  o.frames = 0;
  test::ExpectThrowWith<UsageError>([&] { CommandOutput out("demo", o); },
                                    {"demo.frames = 0: must be >= 1"});
  EXPECT_TRUE(Entries(tmp.path()).empty());

  o.frames = 3;
  fs::create_directories(o.output);
  std::ofstream(o.output / "old.csv") << "x\n";
  test::ExpectThrowWith<UsageError>([&] { CommandOutput out("demo", o); },
                                    {o.output.string(), "--overwrite"});
  EXPECT_EQ(Entries(o.output), std::vector<std::string>{"old.csv"});

  o.overwrite = true;
  {
    CommandOutput out("demo", o);
    out.Commit({});
  }
  EXPECT_EQ(Entries(o.output), std::vector<std::string>{"summary.json"});
}

TEST(CommandOutput, AFailureBeforeCommitLeavesNothing) {
  test::TempDir tmp;
  Options o;
  o.output = tmp / "out";
  try {
    CommandOutput out("demo", o);
    std::ofstream(out.dir() / "half.csv") << "a\n";
    throw DataError({"in.csv"}, "line 2: bad");
  } catch (const DataError&) {
  }
  EXPECT_TRUE(Entries(tmp.path()).empty());
}

}  // namespace
}  // namespace depthgrasp
