// `depthgrasp gestures` end to end: labelled synthetic gesture scenes through
// the tracker, and the commands to a LEGO NXT through a pseudo-terminal,
// decoded by a test-side NXT from the documented telegram layout.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "core/csv.h"
#include "core/error.h"
#include "pipeline/gestures.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

// A track folder (track.csv as `track` writes it, palm and tips only) of a
// palm that rests, pushes, circles clockwise and holds still.
std::filesystem::path ScriptedTrack(const TempDir& dir) {
  const auto folder = dir / "track";
  std::filesystem::create_directories(folder);
  std::ofstream f(folder / "track.csv");
  f << "frame,device_ts,host_s,t_s,status,palm_center_x,palm_center_y,palm_center_z,"
       "raw_thumb_tip_x,raw_thumb_tip_y,raw_thumb_tip_z,raw_index_tip_x,raw_index_tip_y,"
       "raw_index_tip_z\n";
  int frame = 0;
  auto row = [&](const cv::Vec3d& p) {
    f << frame << "," << frame * 2002155u << ",0," << frame / 30.0 << ",tracked," << p[0] << ","
      << p[1] << "," << p[2] << ",0,0,0.8,0,0,0.8\n";
    ++frame;
  };
  const cv::Vec3d at(0.0, 0.0, 0.8);
  for (int k = 0; k < 15; ++k) row(at);
  for (int k = 1; k <= 30; ++k)
    row(at - cv::Vec3d(0, 0, 0.14 * 0.5 * (1 - std::cos(2 * M_PI * k / 30.0))));
  for (int k = 0; k < 15; ++k) row(at);
  for (int k = 1; k <= 45; ++k) {
    const double a = 2 * M_PI * (k / 45.0);
    row(at + cv::Vec3d(-0.1 * std::sin(a), 0.1 - 0.1 * std::cos(a), 0) - cv::Vec3d(0, 0, 0));
  }
  for (int k = 0; k < 60; ++k) row(at);  // held still for 2 s: a stop after 1.6 s
  return folder;
}

TEST(Gestures, CommandsReachAnNxtAsDirectCommandTelegrams) {
  TempDir dir;
  test::PtyReader nxt;
  ASSERT_FALSE(nxt.name().empty());
  GesturesRunOptions o;
  o.track = ScriptedTrack(dir);
  o.output = dir / "out";
  o.nxt = nxt.name();
  o.motors.left_port = 0, o.motors.right_port = 2, o.motors.power = 75;
  const GesturesSummary s = RunGestures(o);
  const std::vector<uint8_t> got = nxt.Stop();
  ASSERT_EQ(s.commands.size(), 3u);
  // The test-side NXT: telegrams of a 2-byte little-endian length and a body.
  struct Motor {
    int port, power, mode;
  };
  std::vector<Motor> motors;
  for (size_t k = 0; k + 2 <= got.size();) {
    const size_t len = got[k] | (got[k + 1] << 8);
    ASSERT_EQ(len, 12u);
    ASSERT_LE(k + 2 + len, got.size());
    const uint8_t* b = &got[k + 2];
    EXPECT_EQ(b[0], 0x80);                      // no reply wanted
    EXPECT_EQ(b[1], 0x04);                      // SETOUTPUTSTATE
    EXPECT_EQ(b[5], 1);                         // speed regulation
    EXPECT_EQ(b[6], 0);                         // turn ratio
    EXPECT_EQ(b[7], 0x20);                      // running
    EXPECT_EQ(b[8] | b[9] | b[10] | b[11], 0);  // no tacho limit
    motors.push_back({b[2], static_cast<int8_t>(b[3]), b[4]});
    k += 2 + len;
  }
  const CsvTable events = CsvTable::Read(o.output / "events.csv");
  ASSERT_EQ(events.rows(), 3u);
  ASSERT_EQ(motors.size(), 6u);
  const std::vector<std::string> want = {"forward", "rotate_cw", "stop"};
  const std::vector<std::pair<int, int>> powers = {{75, 75}, {75, -75}, {0, 0}};
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(events.Text(k, events.Column("command")), want[k]);
    EXPECT_EQ(motors[2 * k].port, 0);
    EXPECT_EQ(motors[2 * k + 1].port, 2);
    EXPECT_EQ(motors[2 * k].power, powers[k].first) << k;
    EXPECT_EQ(motors[2 * k + 1].power, powers[k].second) << k;
    EXPECT_EQ(motors[2 * k].mode, k == 2 ? 0x07 : 0x05) << k;
  }
}

// timeline.png: each command drawn in its colour at the frame it fired, the
// labels as bars under the trace.
TEST(Gestures, TimelineDrawsEachCommandWhereItFired) {
  TempDir dir;
  GesturesRunOptions o;
  o.track = ScriptedTrack(dir);
  o.output = dir / "out";
  {
    std::ofstream labels(dir / "labels.csv");
    labels << "start_frame,end_frame,command\n15,45,forward\n60,105,rotate_cw\n120,160,stop\n";
  }
  o.labels = dir / "labels.csv";
  RunGestures(o);
  const cv::Mat img = cv::imread((o.output / "timeline.png").string());
  ASSERT_FALSE(img.empty());
  const CsvTable events = CsvTable::Read(o.output / "events.csv");
  ASSERT_EQ(events.rows(), 3u);
  // The plot's frame spans x 60..(width - 20) for frames 0..(frames - 1) (core/plot.cc).
  const int frames = 165;  // ScriptedTrack's
  auto column_has = [&](int frame, cv::Vec3b colour, int y0, int y1) {
    const double u = 60 + (img.cols - 80) * frame / double(frames - 1);
    for (int du = -2; du <= 2; ++du)
      for (int v = y0; v < y1; ++v)
        if (cv::norm(img.at<cv::Vec3b>(v, static_cast<int>(std::lround(u)) + du), colour) < 30)
          return true;
    return false;
  };
  const std::map<std::string, cv::Vec3b> colour = {
      {"forward", {200, 110, 30}}, {"rotate_cw", {60, 160, 40}}, {"stop", {40, 40, 210}}};
  for (size_t k = 0; k < events.rows(); ++k) {
    const int f = static_cast<int>(events.Integer(k, events.Column("frame"), 0, frames));
    const std::string c = events.Text(k, events.Column("command"));
    EXPECT_TRUE(column_has(f, colour.at(c), 60, 280)) << c << " at frame " << f;
  }
  EXPECT_TRUE(column_has(30, colour.at("forward"), 318, 332));  // the label's bar
  EXPECT_FALSE(column_has(5, colour.at("forward"), 318, 332));
}

TEST(Gestures, BadInputsGiveOneLineErrors) {
  TempDir dir;
  GesturesRunOptions o;
  o.track = ScriptedTrack(dir);
  o.output = dir / "out";
  o.nxt = (dir / "rfcomm9").string();
  try {
    RunGestures(o);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("serial " + o.nxt + ": cannot open"), std::string::npos);
  }
  o.nxt.clear();
  {
    std::ofstream f(dir / "labels.csv");
    f << "start_frame,end_frame,command\n10,x,forward\n";
  }
  o.labels = dir / "labels.csv";
  try {
    RunGestures(o);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("labels.csv"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(o.output));
  o.labels.clear();
  o.motors.power = 0;
  EXPECT_THROW(RunGestures(o), UsageError);
}

// The targets on seeds not used for tuning: at least 97 % of the
// gestures recognised with the right command, at most one false command per
// minute of other motion, each command within 300 ms of its gesture's end.
TEST(Gestures, RecognisesLabelledGesturesThroughTheTracker) {
  DG_RELEASE_ONLY();
  TempDir dir;
  int64_t gestures = 0, correct = 0, false_commands = 0;
  double minutes = 0, latency_max = 0;
  for (uint64_t seed : {11, 12, 13}) {
    synth::SynthOptions s;
    s.scene = "gestures";
    s.seed = seed;
    s.output = dir / ("rec" + std::to_string(seed));
    synth::RunSynth(s);
    GesturesRunOptions o;
    o.input = s.output;
    o.calibration = (s.output / "calibration.yaml").string();
    o.labels = s.output / "gestures.csv";
    o.output = dir / ("out" + std::to_string(seed));
    const GesturesSummary r = RunGestures(o);
    ASSERT_TRUE(r.score);
    gestures += r.score->gestures;
    correct += r.score->correct;
    false_commands += r.score->false_commands;
    minutes += r.score->non_gesture_minutes;
    latency_max = std::max(latency_max, r.score->latency_max_ms);
  }
  EXPECT_GE(correct, 0.97 * gestures) << correct << " of " << gestures;
  EXPECT_LE(false_commands, minutes) << false_commands << " in " << minutes << " min";
  EXPECT_LE(latency_max, 300.0);
}

// The five commands as people make them, each from rest and back to rest for
// 0.3-0.6 s on minimum-jerk strokes, over random hands of either chirality:
// no gesture's slow start, nor the rests around it, is taken for a stop.
// Seeds 1-4 set the stop's hold; these are others.
TEST(Gestures, CommandsFromRestThroughTheTrackerOverRandomHands) {
  DG_RELEASE_ONLY();
  TempDir dir;
  int64_t gestures = 0, correct = 0, false_commands = 0, stops_in_gestures = 0;
  double latency_max = 0;
  for (uint64_t seed : {121, 122})
    for (const char* hand : {"right", "left"}) {
      synth::SynthOptions s;
      s.scene = "gesture-commands";
      s.seed = seed;
      s.random_hand = seed;
      s.hand = hand;
      s.output = dir / ("rec" + std::to_string(seed) + hand);
      synth::RunSynth(s);
      GesturesRunOptions o;
      o.input = s.output;
      o.calibration = (s.output / "calibration.yaml").string();
      o.labels = s.output / "gestures.csv";
      o.output = dir / ("out" + std::to_string(seed) + hand);
      const GesturesSummary r = RunGestures(o);
      ASSERT_TRUE(r.score);
      gestures += r.score->gestures;
      correct += r.score->correct;
      false_commands += r.score->false_commands;
      for (const auto& [truth, row] : r.score->confusion)
        if (truth != "stop" && row.count("stop")) stops_in_gestures += row.at("stop");
      latency_max = std::max(latency_max, r.score->latency_max_ms);
    }
  EXPECT_EQ(gestures, 20);
  EXPECT_GE(correct, 0.97 * gestures) << correct << " of " << gestures;
  EXPECT_EQ(stops_in_gestures, 0);
  EXPECT_LE(false_commands, 0);
  EXPECT_LE(latency_max, 300.0);
}

}  // namespace
}  // namespace depthgrasp
