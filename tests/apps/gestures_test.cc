// The gesture recogniser on constructed palm trajectories with known
// gestures, DTW's invariances, the scoring, and the NXT's telegrams.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "apps/gestures.h"
#include "core/error.h"
#include "test_util.h"
#include "tracking/session.h"

namespace depthgrasp {
namespace {

double Smooth(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

double MinimumJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}

// Palm positions of one gesture (relative to its start) at phase u in [0, 1];
// `minimum_jerk`: each stroke on a minimum-jerk profile, which leaves rest more
// slowly (a push goes out, turns at rest and comes back).
cv::Vec3d Gesture(const std::string& g, double u, double size, double phase,
                  bool minimum_jerk = false) {
  const double bump = minimum_jerk ? MinimumJerk(2 * u) - MinimumJerk(2 * u - 1)
                                   : 0.5 * (1 - std::cos(2 * M_PI * u));
  const double sweep = minimum_jerk ? MinimumJerk(u) : Smooth(u);
  if (g == "forward") return {0, 0, -size * bump};
  if (g == "backward") return {0, 0, size * bump};
  if (g == "sideways") return {size * bump, 0, 0};
  if (g == "travel") return cv::Vec3d(0.2, 0.05, 0.1) * Smooth(u);
  // Clockwise for the user: top -> image left -> bottom -> image right.
  const double sign = g == "rotate_cw" ? -1 : 1;
  auto on = [&](double a) { return cv::Vec3d(sign * size * std::sin(a), -size * std::cos(a), 0); };
  return on(phase + 2 * M_PI * sweep) - on(phase);
}

// A stream of frames at 30 fps: rests and gestures, with 2 mm noise; records the
// frame each gesture ends at.
struct Stream {
  std::vector<GestureInput> frames;
  std::vector<std::pair<std::string, int64_t>> ends;
  cv::Vec3d at{0.0, 0.0, 0.9};
  std::mt19937 rng{7};
  bool minimum_jerk = false;
  void Rest(double s, int tips = 2) { Add("rest", s, 0, 0, tips); }
  void Add(const std::string& g, double s, double size, double phase, int tips = 2) {
    std::normal_distribution<double> noise(0, 0.002);
    const auto n = static_cast<int64_t>(std::lround(s * 30));
    cv::Vec3d end = at;
    for (int64_t k = 1; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      const cv::Vec3d p = g == "rest" ? at : at + Gesture(g, u, size, phase, minimum_jerk);
      end = p;
      GestureInput in;
      in.frame = static_cast<int64_t>(frames.size());
      in.t_s = in.frame / 30.0;
      in.device_ts = static_cast<uint32_t>(in.frame * 2002155);
      in.palm_m = p + cv::Vec3d(noise(rng), noise(rng), noise(rng));
      in.tips = tips;
      in.measured = true;
      frames.push_back(in);
    }
    at = end;
    if (g != "rest") ends.push_back({g, static_cast<int64_t>(frames.size()) - 1});
  }
};

TEST(Gestures, DtwIgnoresTimingButNotShape) {
  std::vector<cv::Vec3d> a, warped, other;
  for (int k = 0; k < 32; ++k) {
    const double u = k / 31.0, w = Smooth(u);
    a.push_back({std::sin(2 * M_PI * u), std::cos(2 * M_PI * u), 0});
    warped.push_back({std::sin(2 * M_PI * w), std::cos(2 * M_PI * w), 0});
    other.push_back({0, 0, u});
  }
  EXPECT_EQ(DtwDistance(a, a, 8), 0.0);
  EXPECT_LT(DtwDistance(a, warped, 10), 0.08);
  EXPECT_GT(DtwDistance(a, warped, 0), 0.2);  // without warping the timing costs
  EXPECT_GT(DtwDistance(a, other, 10), 0.5);
}

TEST(Gestures, ClassifiesEachGestureWhateverItsSizeSpeedAndStart) {
  GestureRecognizer r({});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> noise(0, 0.002);
  for (const std::string g : {"forward", "backward", "rotate_cw", "rotate_ccw"})
    for (int trial = 0; trial < 20; ++trial) {
      const double size = 0.08 + 0.1 * uni(rng), duration = 0.8 + 1.4 * uni(rng),
                   phase = 2 * M_PI * uni(rng);
      std::vector<double> t;
      std::vector<cv::Vec3d> p;
      for (int k = 0; k <= duration * 30; ++k) {
        t.push_back(k / 30.0);
        p.push_back(cv::Vec3d(0.1, 0, 1.0) + Gesture(g, t.back() / duration, size, phase) +
                    cv::Vec3d(noise(rng), noise(rng), noise(rng)));
      }
      const GestureMatch m = r.Classify(t, p);
      EXPECT_EQ(m.command, g) << trial << " " << m.reason << " " << m.distance;
    }
}

TEST(Gestures, RejectsMotionThatIsNoGesture) {
  GestureRecognizer r({});
  auto judge = [&](const std::string& g, double size, double duration) {
    std::vector<double> t;
    std::vector<cv::Vec3d> p;
    for (int k = 0; k <= duration * 30; ++k) {
      t.push_back(k / 30.0);
      p.push_back(cv::Vec3d(0, 0, 1) + Gesture(g, t.back() / duration, size, 0));
    }
    return r.Classify(t, p);
  };
  EXPECT_EQ(judge("travel", 0, 0.8).reason, "does not return");
  EXPECT_EQ(judge("sideways", 0.15, 1.0).reason, "matches no template");
  EXPECT_EQ(judge("forward", 0.03, 1.0).reason, "too small");
  EXPECT_EQ(judge("forward", 0.15, 0.2).reason, "too short");
  EXPECT_EQ(judge("rotate_cw", 0.1, 5.0).reason, "too long");
}

TEST(Gestures, ClockwiseIsAsTheUserFacingTheSensorSeesIt) {
  // Top -> image left -> bottom -> image right, in image coordinates (x right, y down).
  GestureRecognizer r({});
  std::vector<double> t;
  std::vector<cv::Vec3d> p;
  for (int k = 0; k <= 45; ++k) {
    const double a = 2 * M_PI * k / 45;
    t.push_back(k / 30.0);
    p.push_back({-0.1 * std::sin(a), -0.1 * std::cos(a), 1.0});  // (0,-r), (-r,0), (0,r), (r,0)
  }
  EXPECT_EQ(r.Classify(t, p).command, "rotate_cw");
  for (cv::Vec3d& q : p) q[0] = -q[0];
  EXPECT_EQ(r.Classify(t, p).command, "rotate_ccw");
}

TEST(Gestures, OneCommandPerGestureSoonAfterItEnds) {
  Stream s;
  s.Rest(0.6);
  s.Add("forward", 1.0, 0.14, 0);
  s.Rest(0.5);
  s.Add("rotate_cw", 1.6, 0.1, 1.0);
  s.Rest(0.4);
  s.Add("travel", 0.7, 0, 0);  // no gesture
  s.Rest(0.4);
  s.Add("backward", 1.2, 0.12, 0);
  s.Rest(0.4);
  s.Add("rotate_ccw", 1.8, 0.09, 4.0);
  s.Rest(2.0);  // an open hand held still: stop, once
  s.Add("travel", 0.7, 0, 0);
  s.Rest(0.5);
  GestureRecognizer r({});
  for (const GestureInput& in : s.frames) r.Add(in);
  const auto& e = r.events();
  const std::vector<std::string> want = {"forward", "rotate_cw", "backward", "rotate_ccw", "stop"};
  ASSERT_EQ(e.size(), want.size());
  const std::vector<int64_t> ends = {s.ends[0].second, s.ends[1].second, s.ends[3].second,
                                     s.ends[4].second};
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(e[k].command, want[k]) << k;
    if (k < 4) {
      EXPECT_GE(e[k].frame, ends[k] - 3) << k;
      EXPECT_LE((e[k].frame - ends[k]) / 30.0, 0.3) << k;  // within 300 ms of the end
    }
  }
  // The stop comes one hold (1.6 s) after the hand came to rest.
  EXPECT_NEAR(e[4].t_s - s.frames[static_cast<size_t>(ends[3])].t_s, 1.6, 0.25);
}

// People rest before and after each gesture (0.3-0.6 s each, so up to 1.2 s
// between two) and leave rest slowly: a minimum-jerk circle moves 5 mm in its
// first 0.2 s. Neither is a stop; a hold longer than both is, once.
TEST(Gestures, AGestureLeavingRestIsNoStop) {
  for (const double rest : {0.6, 0.9, 1.2}) {
    Stream s;
    s.minimum_jerk = true;
    s.Rest(0.6);
    s.Add("rotate_cw", 2.2, 0.1, 0.5);
    s.Rest(rest);
    s.Add("forward", 1.4, 0.14, 0);
    s.Rest(rest);
    s.Add("rotate_ccw", 2.2, 0.09, 2.0);
    s.Rest(rest);
    s.Add("backward", 1.4, 0.12, 0);
    s.Rest(2.2);  // held still: stop
    GestureRecognizer r({});
    for (const GestureInput& in : s.frames) r.Add(in);
    std::vector<std::string> got;
    for (const GestureEvent& e : r.events()) got.push_back(e.command);
    EXPECT_EQ(got,
              (std::vector<std::string>{"rotate_cw", "forward", "rotate_ccw", "backward", "stop"}))
        << "rests of " << rest << " s";
  }
  // With the hold at 1 s the rests and slow starts were taken for stops.
  Stream s;
  s.minimum_jerk = true;
  s.Rest(0.6);
  s.Add("forward", 1.4, 0.14, 0);
  s.Rest(1.2);
  s.Add("rotate_cw", 2.2, 0.1, 0.5);
  s.Rest(0.6);
  GestureOptions short_hold;
  short_hold.stop_hold_s = 1.0;
  GestureRecognizer r(short_hold);
  for (const GestureInput& in : s.frames) r.Add(in);
  ASSERT_GE(r.events().size(), 2u);
  EXPECT_EQ(r.events()[1].command, "stop");
}

TEST(Gestures, StopNeedsTheHandStillAndOpen) {
  for (int tips : {0, 2}) {
    Stream s;
    s.Rest(0.3);
    s.Add("forward", 1.0, 0.14, 0);
    s.Rest(2.0, tips);
    GestureRecognizer r({});
    for (const GestureInput& in : s.frames) r.Add(in);
    ASSERT_GE(r.events().size(), 1u);
    EXPECT_EQ(r.events().back().command, tips >= 2 ? "stop" : "forward") << tips;
  }
}

TEST(Gestures, ScoresAgainstLabels) {
  test::TempDir dir;
  {
    std::ofstream f(dir / "labels.csv");
    f << "start_frame,end_frame,command\n10,40,forward\n60,100,rotate_cw\n120,200,none\n"
         "220,260,stop\n";
  }
  const std::vector<GestureEvent> events = {{45, 0, 0, "forward", 1},      // 5 frames late
                                            {101, 0, 0, "rotate_ccw", 1},  // wrong command
                                            {150, 0, 0, "stop", 1},        // during none
                                            {290, 0, 0, "stop", 1}};       // too late
  const GestureScore s = ScoreGestures(events, CsvTable::Read(dir / "labels.csv"), 300, 30.0);
  EXPECT_EQ(s.gestures, 3);
  EXPECT_EQ(s.correct, 1);
  EXPECT_EQ(s.false_commands, 2);
  EXPECT_EQ(s.confusion.at("rotate_cw").at("rotate_ccw"), 1);
  EXPECT_EQ(s.confusion.at("stop").at("missed"), 1);
  EXPECT_EQ(s.confusion.at("none").at("stop"), 2);
  EXPECT_NEAR(s.latency_max_ms, 5 * 1000 / 30.0, 1e-9);
  EXPECT_NEAR(s.non_gesture_minutes, (300 - 31 - 41 - 41) / 30.0 / 60.0, 1e-12);
  {
    std::ofstream f(dir / "bad.csv");
    f << "start_frame,end_frame,command\n10,40,jump\n";
  }
  try {
    ScoreGestures(events, CsvTable::Read(dir / "bad.csv"), 300, 30.0);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: command 'jump'"), std::string::npos);
  }
}

TEST(Gestures, NxtTelegramsFollowTheDirectCommandLayout) {
  NxtOptions o;  // B and C, power 60
  const std::vector<uint8_t> forward = NxtCommandTelegrams("forward", o);
  const std::vector<uint8_t> left = {12, 0, 0x80, 0x04, 1, 60, 0x05, 1, 0, 0x20, 0, 0, 0, 0};
  const std::vector<uint8_t> right = {12, 0, 0x80, 0x04, 2, 60, 0x05, 1, 0, 0x20, 0, 0, 0, 0};
  ASSERT_EQ(forward.size(), 28u);
  EXPECT_EQ(std::vector<uint8_t>(forward.begin(), forward.begin() + 14), left);
  EXPECT_EQ(std::vector<uint8_t>(forward.begin() + 14, forward.end()), right);
  const auto cw = NxtCommandTelegrams("rotate_cw", o);
  EXPECT_EQ(static_cast<int8_t>(cw[5]), 60);
  EXPECT_EQ(static_cast<int8_t>(cw[14 + 5]), -60);
  const auto back = NxtCommandTelegrams("backward", o);
  EXPECT_EQ(back[5], 0xC4);  // -60 as int8
  const auto stop = NxtCommandTelegrams("stop", o);
  EXPECT_EQ(stop[5], 0);
  EXPECT_EQ(stop[6], kNxtMotorOn | kNxtBrake | kNxtRegulated);
  const auto t = NxtSetOutputState(0xFF, -100, 0, 0, 50, 0, 0x01020304);
  EXPECT_EQ(t, (std::vector<uint8_t>{12, 0, 0x80, 0x04, 0xFF, 0x9C, 0, 0, 50, 0, 4, 3, 2, 1}));
  o.right_port = 1;
  EXPECT_THROW(NxtCommandTelegrams("forward", o), UsageError);
}

}  // namespace
}  // namespace depthgrasp

namespace depthgrasp {
namespace {

// A hand whose fingers closed (`palm`) moves its palm measured, with no
// fingertips; a lost hand gives nothing. From track.csv as from the tracker.
TEST(Gestures, AClosedHandsPalmIsMeasured) {
  test::TempDir dir;
  std::ofstream(dir / "t.csv")
      << "frame,device_ts,t_s,status,palm_center_x,palm_center_y,palm_center_z,"
         "raw_palm_center_x,raw_palm_center_y,raw_palm_center_z,raw_thumb_tip_x,"
         "raw_thumb_tip_y,raw_thumb_tip_z\n"
      << "0,0,0,palm,0.1,0.2,0.7,0.11,0.21,0.71,,,\n"
      << "1,1,0.033,lost,,,,0.11,0.21,0.71,,,\n";
  const CsvTable track = CsvTable::Read(dir / "t.csv");
  const GestureInput palm = GestureInputFrom(track, 0), lost = GestureInputFrom(track, 1);
  ASSERT_TRUE(palm.palm_m);
  EXPECT_TRUE(palm.measured);
  EXPECT_EQ(palm.tips, 0);
  EXPECT_NEAR(cv::norm(*palm.palm_m - cv::Vec3d(0.11, 0.21, 0.71)), 0, 1e-12);
  EXPECT_FALSE(lost.palm_m);
  EXPECT_FALSE(lost.measured);
  TrackFrame f;
  f.status = TrackStatus::kPalm;
  f.points["palm_center"].raw_m = cv::Vec3d(0.11, 0.21, 0.71);
  f.points["palm_center"].filtered = PointState{0, cv::Vec3d(0.1, 0.2, 0.7), {}};
  const GestureInput live = GestureInputFrom(f);
  ASSERT_TRUE(live.palm_m);
  EXPECT_TRUE(live.measured);
  EXPECT_NEAR(cv::norm(*live.palm_m - *palm.palm_m), 0, 1e-12);
  f.status = TrackStatus::kLost;
  EXPECT_FALSE(GestureInputFrom(f).palm_m);
}

// Frame numbers and device clock ticks read from tables are whole numbers in
// range, or a located error (an infinite frame was found by the CSV fuzz target).
TEST(Gestures, LabelFramesMustBeWholeNumbers) {
  test::TempDir dir;
  for (const char* bad : {"-inf", "1e300", "2.5", "-1", ""}) {
    std::ofstream(dir / "l.csv") << "start_frame,end_frame,command\n" << bad << ",40,forward\n";
    const CsvTable labels = CsvTable::Read(dir / "l.csv");
    test::ExpectThrowWith<DataError>([&] { ScoreGestures({}, labels, 100, 30.0); },
                                     {"l.csv", "line 2, column start_frame", "whole number"});
  }
  std::ofstream(dir / "t.csv") << "frame,device_ts,t_s,status\n3,4294967296,0.1,tracked\n";
  const CsvTable track = CsvTable::Read(dir / "t.csv");
  test::ExpectThrowWith<DataError>([&] { GestureInputFrom(track, 0); },
                                   {"t.csv", "line 2, column device_ts", "4294967295"});
}

// A track.csv row's status is one of the tracker's, or a located error (a
// misspelt one was once read as a frame without a hand).
TEST(Gestures, ATrackRowsStatusMustBeAStatus) {
  test::TempDir dir;
  std::ofstream(dir / "t.csv") << "frame,device_ts,t_s,status\n0,0,0,tracked\n1,1,0.03,Tracked\n";
  const CsvTable track = CsvTable::Read(dir / "t.csv");
  EXPECT_EQ(TrackCsvStatus(track, 0), TrackStatus::kTracked);
  test::ExpectThrowWith<DataError>([&] { GestureInputFrom(track, 1); },
                                   {"t.csv", "line 3, column status: 'Tracked'",
                                    "expected tracked, coasting, palm, lost or no_hand"});
  for (const TrackStatus s : kTrackStatuses) EXPECT_EQ(ParseTrackStatus(ToString(s)), s);
}

}  // namespace
}  // namespace depthgrasp
