// The source paper's experiment, driven by the synthetic pinch's ground truth
// and by the tracker's output on the same recording.
#include <fstream>

#include "core/csv.h"
#include "pipeline/simulate.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

TEST(PaperExperiment, GroundTruthAndTrackerBothCarryTheCube) {
  TempDir dir;
  synth::SynthOptions s;
  s.scene = "pinch";
  s.output = dir / "rec";
  synth::RunSynth(s);
  const auto scenario =
      std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json";
  SimulateOptions o;
  o.groundtruth = s.output / "groundtruth.csv";
  o.scenario = scenario;
  o.output = dir / "sim-gt";
  const haptics::GraspSummary gt = RunSimulate(o);
  // Up about 12 cm (less the springs' sag), along +x about 20 cm, and down again.
  EXPECT_NEAR(gt.max_lift_m, 0.12, 0.02);
  EXPECT_NEAR(gt.displacement_m[0], 0.20, 0.02);
  EXPECT_NEAR(gt.displacement_m[1], 0.0, 0.005);
  EXPECT_GT(gt.grasp_s, 3.0);
  EXPECT_EQ(gt.gravity_source.rfind("accelerometer", 0), 0u);
  ASSERT_TRUE(gt.follow_error_max_m.has_value());
  EXPECT_GT(gt.carry_s, 2.5);
  // Carried, the cube keeps its place between the fingertips within 1 cm.
  EXPECT_LT(*gt.follow_error_max_m, 0.01);
  // It hangs m g / 2K = 8 mm below where the script carries it, and the closing
  // thumb shifts it a little: within 2 cm of the scripted object.
  ASSERT_TRUE(gt.object_error_max_m.has_value());
  EXPECT_LT(*gt.object_error_max_m, 0.02);
  // The outputs are complete.
  const CsvTable forces = CsvTable::Read(o.output / "forces.csv");
  EXPECT_GT(forces.rows(), 600u);
  EXPECT_TRUE(forces.Has("index_tangent2_n"));

  TrackOptions t;
  t.input = s.output;
  t.calibration = (s.output / "calibration.yaml").string();
  t.output = dir / "track";
  RunTrack(t);
  SimulateOptions ot = o;
  ot.groundtruth.clear();
  ot.track = t.output;
  ot.output = dir / "sim-track";
  const haptics::GraspSummary tr = RunSimulate(ot);
  EXPECT_GT(tr.grasp_s, 3.0);
  EXPECT_NEAR(tr.max_lift_m, 0.12, 0.03);
  EXPECT_NEAR(tr.displacement_m[0], 0.20, 0.03);
}

}  // namespace
}  // namespace depthgrasp
