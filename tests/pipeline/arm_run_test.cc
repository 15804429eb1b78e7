// `depthgrasp arm` end to end: from a track folder and from a skeleton, its
// packets through a pseudo-terminal, and the firmware in simavr driven over
// its UART, with the servo pulses checked against the commanded angles.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "pipeline/arm.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "synth_track.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

std::filesystem::path Track(const TempDir& dir) {
  synth::SynthOptions s;
  s.scene = "open-hand";
  s.frames = 45;
  return test::SynthAndTrack(s, dir.path()).output;
}

// A skeleton whose arm takes the given (shoulder, elbow) angles, one row per
// pose, `dt` seconds apart: the upper arm `s` degrees up from hanging, the
// forearm at inner angle `e`, in the camera's x-y plane.
std::filesystem::path Joints(const TempDir& dir, const std::vector<ArmAngles>& poses, double dt) {
  const auto path = dir / "joints.csv";
  std::ofstream f(path);
  f.precision(12);
  f << "frame,t_s,shoulder_x,shoulder_y,shoulder_z,elbow_x,elbow_y,elbow_z,hand_x,hand_y,hand_z\n";
  for (size_t k = 0; k < poses.size(); ++k) {
    const double s = poses[k].shoulder_deg * M_PI / 180, e = poses[k].elbow_deg * M_PI / 180;
    const cv::Vec3d sh(0.2, -0.3, 2.0);
    const cv::Vec3d upper(std::sin(s), std::cos(s), 0);  // from hanging (+y) towards +x
    const cv::Vec3d el = sh + 0.3 * upper;
    // The forearm: the upper arm's reverse turned by e within the plane.
    const cv::Vec3d back = -upper;
    const cv::Vec3d fore(back[0] * std::cos(e) - back[1] * std::sin(e),
                         back[0] * std::sin(e) + back[1] * std::cos(e), 0);
    const cv::Vec3d ha = el + 0.25 * fore;
    f << k << "," << k * dt << "," << sh[0] << "," << sh[1] << "," << sh[2] << "," << el[0] << ","
      << el[1] << "," << el[2] << "," << ha[0] << "," << ha[1] << "," << ha[2] << "\n";
  }
  return path;
}

std::filesystem::path ServoYaml(const TempDir& dir) {
  const auto path = dir / "servo.yaml";
  std::ofstream f(path);
  f << "%YAML:1.0\n---\nshoulder: {us_at_0: 600, us_at_90: 1450, us_at_180: 2350}\n"
       "elbow: {us_at_0: 560, us_at_90: 1490, us_at_180: 2420}\n";
  return path;
}

struct Row {
  double shoulder, elbow;
  bool has_target, reachable;
  double x, y;
};

std::vector<Row> ReadAngles(const std::filesystem::path& out) {
  const CsvTable t = CsvTable::Read(out / "angles.csv");
  std::vector<Row> rows;
  for (size_t r = 0; r < t.rows(); ++r) {
    const double x = t.Number(r, t.Column("target_x_m"));
    rows.push_back({t.Number(r, t.Column("shoulder_deg")), t.Number(r, t.Column("elbow_deg")),
                    std::isfinite(x), t.Number(r, t.Column("reachable")) == 1, x,
                    t.Number(r, t.Column("target_y_m"))});
  }
  return rows;
}

TEST(Arm, FollowsTheTrackedPalmByInverseKinematics) {
  TempDir dir;
  ArmRunOptions o;
  o.track = Track(dir);
  o.output = dir / "arm";
  o.arm.max_deg_per_s = 0;
  RunArm(o);
  const CsvTable track = CsvTable::Read(o.track / "track.csv");
  const std::vector<Row> rows = ReadAngles(o.output);
  ASSERT_EQ(rows.size(), track.rows());
  int checked = 0;
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto palm = track.Point3(r, "palm_center");
    ASSERT_EQ(palm.has_value(), rows[r].has_target) << r;
    if (!palm) continue;
    bool inside = false;
    const ArmSolution s = InverseKinematics(ToArmPlane(*palm, o.arm, &inside), o.arm);
    EXPECT_NEAR(rows[r].shoulder, s.angles.shoulder_deg, 1e-4);
    EXPECT_NEAR(rows[r].elbow, s.angles.elbow_deg, 1e-4);
    // Where the row is reachable, the arm's hand is on the target.
    if (rows[r].reachable) {
      const cv::Vec2d hand = ForwardKinematics({rows[r].shoulder, rows[r].elbow}, o.arm);
      EXPECT_LT(cv::norm(hand - cv::Vec2d(rows[r].x, rows[r].y)), 1e-4);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
  // No target is not "out of reach": its reachable field is empty.
  const CsvTable angles = CsvTable::Read(o.output / "angles.csv");
  for (size_t r = 0; r < rows.size(); ++r) {
    if (!rows[r].has_target) {
      EXPECT_TRUE(angles.Text(r, angles.Column("reachable")).empty()) << r;
    }
  }
  EXPECT_TRUE(std::filesystem::exists(o.output / "angles.png"));
  EXPECT_TRUE(std::filesystem::exists(o.output / "summary.json"));
}

// docs/apps.md's example: synth --scene open-hand, its palm through the default
// workspace box: every frame with a palm is met, none clamped at a servo limit.
TEST(Arm, TheDefaultWorkspaceFitsAHandRaisedBeforeTheSensor) {
  TempDir dir;
  synth::SynthOptions so;
  so.scene = "open-hand";
  ArmRunOptions o;
  o.track = test::SynthAndTrack(so, dir.path()).output;
  o.output = dir / "arm";
  const ArmSummary s = RunArm(o);
  const std::vector<Row> rows = ReadAngles(o.output);
  int64_t with_target = 0, reached = 0;
  for (const Row& r : rows) {
    with_target += r.has_target;
    reached += r.has_target && r.reachable;
  }
  EXPECT_GT(with_target, 280);
  EXPECT_EQ(reached, with_target);
  EXPECT_EQ(s.unreachable, 0);
}

TEST(Arm, SendsEveryFramesPacketOverASerialLink) {
  TempDir dir;
  test::PtyReader nxt;
  ASSERT_FALSE(nxt.name().empty());
  ArmRunOptions o;
  o.joints = Joints(dir, {{10, 170}, {45, 120}, {90, 90}, {135, 60}, {170, 20}, {95, 175}}, 0.02);
  o.output = dir / "arm";
  o.serial = nxt.name();
  o.servo_calibration = ServoYaml(dir);
  o.arm.max_deg_per_s = 0;
  const ArmSummary s = RunArm(o);
  const std::vector<uint8_t> got = nxt.Stop();
  EXPECT_EQ(s.packets_sent, 6);
  const std::vector<Row> rows = ReadAngles(o.output);
  ASSERT_EQ(got.size(), 2 * rows.size());
  const ArmCalibration cal = ArmCalibration::Read(o.servo_calibration);
  const std::vector<ArmAngles> want = {{10, 170}, {45, 120}, {90, 90},
                                       {135, 60}, {170, 20}, {95, 175}};
  for (size_t k = 0; k < rows.size(); ++k) {
    // The skeleton's angles come back, and the packet carries them through the calibration.
    EXPECT_NEAR(rows[k].shoulder, want[k].shoulder_deg, 1e-6);
    EXPECT_NEAR(rows[k].elbow, want[k].elbow_deg, 1e-6);
    const auto p = ArmPacket({rows[k].shoulder, rows[k].elbow}, cal);
    EXPECT_EQ(got[2 * k], p[0]) << k;
    EXPECT_EQ(got[2 * k + 1], p[1]) << k;
  }
}

TEST(Arm, BadInputsGiveOneLineErrorsAndNoOutput) {
  TempDir dir;
  ArmRunOptions o;
  o.output = dir / "arm";
  try {
    RunArm(o);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("give exactly one of"), std::string::npos);
  }
  o.track = Track(dir);
  o.point = "elbow_tip";
  try {
    RunArm(o);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no point 'elbow_tip'"), std::string::npos) << e.what();
  }
  o.point = "palm_center";
  o.serial = (dir / "no-such-tty").string();
  try {
    RunArm(o);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("serial " + o.serial + ": cannot open"),
              std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(o.output));
}

// The firmware in simavr: angles from a skeleton go out as packets over the
// simulated UART, and the servo pulse widths are the commanded angles through
// the servo calibration, within 1 degree.
TEST(Arm, FirmwareInSimavrDrivesTheServosToTheCommandedAngles) {
  if (std::string(ARM_SIM_TOOL).empty()) GTEST_SKIP() << "built without avr-gcc and simavr";
  TempDir dir;
  const std::string cmd =
      std::string("'") + ARM_SIM_TOOL + "' '" + ARM_FIRMWARE + "' 4 2>/dev/null";
  FILE* sim = popen(cmd.c_str(), "r");
  ASSERT_NE(sim, nullptr);
  std::string pty;
  char line[256];
  while (pty.empty() && fgets(line, sizeof line, sim))
    if (std::strncmp(line, "pty ", 4) == 0)
      pty = std::string(line + 4, std::strcspn(line + 4, "\n"));
  ASSERT_FALSE(pty.empty());
  const std::vector<ArmAngles> want = {{20, 160}, {60, 100}, {90, 90}, {130, 45}, {165, 10}};
  ArmRunOptions o;
  o.joints = Joints(dir, want, 0.25);
  o.output = dir / "arm";
  o.serial = pty;
  o.servo_calibration = ServoYaml(dir);
  o.arm.max_deg_per_s = 0;
  RunArm(o);
  std::vector<std::pair<int, double>> ocr, pin;
  while (fgets(line, sizeof line, sim)) {
    int p = 0;
    double us = 0, t = 0;
    // Writes during set-up (the first microseconds) are the start-up position.
    if (std::sscanf(line, "ocr %d %lf %lf", &p, &us, &t) == 3 && t > 1e-3) ocr.push_back({p, us});
    if (std::sscanf(line, "pin %d %lf %lf", &p, &us, &t) == 3) pin.push_back({p, us});
  }
  pclose(sim);
  // The pins carry the start-up command (90, 90) as (OCR1x + 1) half-microsecond ticks.
  // simavr changes a pin at the end of the instruction in progress, and the
  // firmware's longest (call, ret) take 4 cycles, so each edge is up to 3
  // cycles late: a width is within 3 cycles (0.1875 us), which still tells
  // OCR1x + 1 ticks from OCR1x (0.5 us apart).
  ASSERT_GE(pin.size(), 2u);
  for (const auto& [p, us] : pin) EXPECT_NEAR(us, 1472.5, 3.0 / 16 + 1e-6) << p;
  // The timer reports each pin's compare register whenever either is written:
  // the commands are each pin's successive distinct values after the start-up one.
  std::vector<double> shoulder, elbow;
  for (const auto& [p, us] : ocr) {
    std::vector<double>& v = p == 9 ? shoulder : elbow;
    if (v.empty() ? us != 1472.5 : us != v.back()) v.push_back(us);
  }
  ASSERT_EQ(shoulder.size(), want.size());
  ASSERT_EQ(elbow.size(), want.size());
  const ArmCalibration cal = ArmCalibration::Read(o.servo_calibration);
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_NEAR(cal.shoulder.Degrees(shoulder[k]), want[k].shoulder_deg, 1.0) << k;
    EXPECT_NEAR(cal.elbow.Degrees(elbow[k]), want[k].elbow_deg, 1.0) << k;
  }
}

}  // namespace
}  // namespace depthgrasp
