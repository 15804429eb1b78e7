// batch's children's command lines, parsed by the commands they run: every
// flag batch spells comes from the commands' own table.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands/batch_runner.h"
#include "commands/command.h"
#include "commands/flag_names.h"
#include "core/error.h"
#include "test_util.h"

namespace depthgrasp::commands {
namespace {

const Command& Named(const std::string& name) {
  for (const Command& c : Commands())
    if (c.name == name) return c;
  throw std::runtime_error("no command " + name);
}

// `args` (the command's name first) parsed by that command's flags; the values
// of the flags asked for, by long name.
std::map<std::string, std::string> ParseAs(std::vector<std::string> args,
                                           const std::vector<Flag>& asked) {
  CLI::App app;
  const Command& c = Named(args.front());
  CLI::App* sub = app.add_subcommand(c.name, c.help);
  const auto action = c.setup(sub);        // holds the fields the flags write to
  std::reverse(args.begin(), args.end());  // CLI11 parses a reversed vector
  app.parse(args);
  std::map<std::string, std::string> values;
  for (const Flag& f : asked) values[f.name] = sub->get_option(f.Long())->as<std::string>();
  return values;
}

TEST(BatchCommandLines, EveryStepsArgumentsParseWithItsCommandsFlags) {
  test::TempDir dir;
  const auto root = dir.path();
  std::filesystem::create_directories(root / "seq01");
  std::filesystem::create_directories(root / "boards");
  std::ofstream(root / "seq01" / "groundtruth.csv") << "t_s\n";
  std::ofstream(root / "scenario.json") << "{}";
  std::ofstream(root / "batch.yaml")
      << "recordings:\n  - {path: seq01, calibration: preset:rgbdemo}\n"
         "steps: [convert, track, evaluate, simulate, pen, gestures, arm]\n"
         "options:\n  track: {near_m: 0.3, mirrored: true}\n"
         "  simulate: {scenario: scenario.json}\n"
         "captures:\n  - {path: boards, board: 10x7, square_mm: 25.5, layout: rgb}\n"
         "output: out\n";
  const BatchManifest m = BatchManifest::Read(root / "batch.yaml");
  ASSERT_EQ(m.recordings.size(), 2u);
  const BatchRecording& rec = m.recordings[0];
  const BatchRecording& cap = m.recordings[1];
  ASSERT_TRUE(cap.capture);

  for (const char* step : {"convert", "track", "pen", "gestures"}) {
    const auto v = ParseAs(BatchStepArguments(m, rec, step, true),
                           {flag::kInput, flag::kCalibration, flag::kOutput});
    EXPECT_EQ(v.at("input"), rec.path.string()) << step;
    EXPECT_EQ(v.at("calibration"), "preset:rgbdemo") << step;
    EXPECT_EQ(v.at("output"), m.StepDir(rec, step).string()) << step;
  }
  // The manifest's options reach the step as its own flags.
  const auto track = BatchStepArguments(m, rec, "track", true);
  EXPECT_NE(std::find(track.begin(), track.end(), "--near-m"), track.end());
  EXPECT_NE(std::find(track.begin(), track.end(), "--mirrored"), track.end());

  const auto ev = ParseAs(BatchStepArguments(m, rec, "evaluate", true),
                          {flag::kTrack, flag::kGroundtruth, flag::kOutput});
  EXPECT_EQ(ev.at("track"), m.StepDir(rec, "track").string());
  EXPECT_EQ(ev.at("groundtruth"), rec.groundtruth.string());
  // simulate: the track's fingertips with a track step, else the ground truth.
  EXPECT_EQ(ParseAs(BatchStepArguments(m, rec, "simulate", true), {flag::kTrack}).at("track"),
            m.StepDir(rec, "track").string());
  EXPECT_EQ(ParseAs(BatchStepArguments(m, rec, "simulate", false), {flag::kGroundtruth})
                .at("groundtruth"),
            rec.groundtruth.string());
  const auto cal = ParseAs(BatchStepArguments(m, cap, "calibrate", false),
                           {flag::kCaptures, flag::kBoard, flag::kSquareMm, flag::kLayout});
  EXPECT_EQ(cal.at("captures"), cap.path.string());
  EXPECT_EQ(cal.at("board"), "10x7");
  EXPECT_EQ(std::stod(cal.at("square-mm")), 25.5);
  EXPECT_EQ(cal.at("layout"), "rgb");
}

TEST(BatchCommandLines, AManifestMayNotSetWhatBatchSetsByEitherName) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "seq01");
  for (const Flag& f : BatchSetFlags()) {
    std::vector<std::string> names = {f.name};
    if (f.alias) names.push_back(std::string(1, f.alias));
    for (const std::string& name : names) {
      std::ofstream(dir.path() / "batch.yaml")
          << "recordings:\n  - {path: seq01, calibration: preset:rgbdemo}\nsteps: [track]\n"
             "options:\n  track: {"
          << name << ": x}\noutput: out\n";
      try {
        BatchManifest::Read(dir.path() / "batch.yaml");
        ADD_FAILURE() << name << " was taken";
      } catch (const DataError& e) {
        EXPECT_NE(std::string(e.what()).find("options.track." + name + ": set by batch"),
                  std::string::npos)
            << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace depthgrasp::commands
