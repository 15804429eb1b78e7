// `depthgrasp pen` on the synthetic pen scene, whose truth is known: the
// drawn path, its strokes and its latency, near and far; and what the
// background model is for.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "pipeline/pen.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

struct PenScene {
  std::filesystem::path folder;
  double near_m, far_m;
};

PenScene Render(const TempDir& dir, uint64_t seed, int64_t frames = 0) {
  synth::SynthOptions o;
  o.scene = "pen";
  o.seed = seed;
  o.frames = frames;
  o.output = dir / ("pen" + std::to_string(seed));
  synth::RunSynth(o);
  std::ifstream f(o.output / "synth.json");
  const auto j = nlohmann::json::parse(f);
  const auto band = j["scene_facts"]["pen_band_m"];
  return {o.output, band[0].get<double>(), band[1].get<double>()};
}

PenRunOptions Options(const PenScene& s, const std::filesystem::path& out, int background = 25) {
  PenRunOptions o;
  o.input = s.folder;
  o.calibration = (s.folder / "calibration.yaml").string();
  o.output = out;
  o.truth = s.folder / "pen-truth.csv";
  o.pen.near_m = s.near_m;
  o.pen.far_m = s.far_m;
  o.tracker.background.frames = background;
  return o;
}

// The targets: within 4 mm mean and 10 mm p95 of the truth, at most one
// spurious stroke, at most 2 frames late; at 0.61 m (seed 2) and 1.16 m (seed 23).
TEST(Pen, DrawsTheWrittenPathNearAndFar) {
  DG_RELEASE_ONLY();
  TempDir dir;
  for (uint64_t seed : {2, 23}) {
    const PenScene s = Render(dir, seed);
    const PenSummary r = RunPen(Options(s, dir / ("out" + std::to_string(seed))));
    ASSERT_TRUE(r.score);
    EXPECT_EQ(r.score->truth_strokes, 2) << seed;
    EXPECT_LE(r.score->spurious_strokes, 1) << seed;
    EXPECT_GE(r.strokes, 2) << seed;
    EXPECT_LE(r.score->path_mean_mm, 4.0) << seed;
    EXPECT_LE(r.score->path_p95_mm, 10.0) << seed;
    EXPECT_LE(r.score->latency_frames, 2) << seed;
    // Most of the written path is drawn.
    EXPECT_GT(r.pen_points, 0.9 * r.score->truth_points) << seed;
  }
}

// Without the background model the table's edge, nearer than the writing
// plane, is the pen: the drawing is not the written path.
TEST(Pen, WithoutTheBackgroundTheTableEdgeIsThePen) {
  DG_RELEASE_ONLY();  // two 150-frame runs; under the sanitizers the other pen tests cover the code
  TempDir dir;
  const PenScene s = Render(dir, 2, 150);
  const PenSummary with = RunPen(Options(s, dir / "with"));
  const PenSummary without = RunPen(Options(s, dir / "without", 0));
  ASSERT_TRUE(with.score && without.score);
  EXPECT_LT(with.score->path_mean_mm, 4.0);
  EXPECT_GT(without.score->path_mean_mm, 50.0);
}

TEST(Pen, WritesItsOutputsAndRefusesToOverwrite) {
  TempDir dir;
  const PenScene s = Render(dir, 2, 60);
  PenRunOptions o = Options(s, dir / "out");
  o.pen.zones = {ParseZone("-0.3,-0.3,0.4,0.3,0.3,0.8", 0)};
  RunPen(o);
  for (const char* f : {"track.csv", "strokes.csv", "zones.csv", "drawing.svg", "drawing.png",
                        "background.png", "summary.json", "calibration.yaml"})
    EXPECT_TRUE(std::filesystem::exists(o.output / f)) << f;
  std::ifstream sj(o.output / "summary.json");
  const auto j = nlohmann::json::parse(sj);
  EXPECT_EQ(j["tool"], "depthgrasp pen");
  EXPECT_EQ(j["options"]["tracker"]["background"]["frames"], 25);
  EXPECT_EQ(j["options"]["pen"]["zones"][0]["name"], "zone0");
  std::ifstream svg(o.output / "drawing.svg");
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("background.png"), std::string::npos);
  EXPECT_THROW(RunPen(o), UsageError);
  o.overwrite = true;
  EXPECT_NO_THROW(RunPen(o));
}

TEST(Pen, RejectsBadOptions) {
  TempDir dir;
  PenRunOptions o;
  o.input = dir / "in";
  o.calibration = "preset:paper";
  o.output = dir / "out";
  o.pen.far_m = 0.4;
  try {
    RunPen(o);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "pen.far_m = 0.4: must be > near_m");
  }
  EXPECT_FALSE(std::filesystem::exists(o.output));
}

}  // namespace
}  // namespace depthgrasp
