// Live mode with Debian's fakenect library standing in for libfreenect: the
// shared table-hands recording streams as a "live" Kinect at its recorded pace.
#include <fstream>
#include <optional>

#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>

#include "core/csv.h"
#include "io/fakenect.h"
#include "pipeline/arm.h"
#include "pipeline/gestures.h"
#include "pipeline/pen.h"
#include "pipeline/simulate.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

// The depthgrasp command with fakenect playing `recording`.
test::CommandResult RunOnFakenect(const std::filesystem::path& recording, const std::string& args) {
  return test::RunCommand(std::string("LD_LIBRARY_PATH=") + test::kFakenectLib +
                          " FAKENECT_PATH='" + recording.string() + "' timeout 120 '" +
                          DEPTHGRASP_BIN + "' " + args);
}

nlohmann::json ReadJson(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Rows of two track.csv files agree in every column but the frame number, the
// host clock, the CPU time and when a haptic loop took the row up; rows are
// matched by the device clock.
size_t ExpectSameTracks(const CsvTable& live, const CsvTable& offline) {
  EXPECT_EQ(live.header(), offline.header());
  std::map<std::string, size_t> by_ts;
  for (size_t i = 0; i < offline.rows(); ++i)
    by_ts[offline.Text(i, offline.Column("device_ts"))] = i;
  size_t compared = 0;
  for (size_t i = 0; i < live.rows(); ++i) {
    const auto it = by_ts.find(live.Text(i, live.Column("device_ts")));
    if (it == by_ts.end()) {
      ADD_FAILURE() << "live frame " << i << " is not in the recording";
      continue;
    }
    for (size_t c = 0; c < live.header().size(); ++c) {
      const std::string& name = live.header()[c];
      if (name == "frame" || name == "host_s" || name == "cpu_ms" || name == "haptic_s") continue;
      if (live.Text(i, static_cast<int>(c)) != offline.Text(it->second, static_cast<int>(c))) {
        ADD_FAILURE() << name << " differs at device_ts " << it->first;
        return compared;
      }
    }
    ++compared;
  }
  return compared;
}

// A synthetic pinch's first 90 frames (a hand, and the accelerometer) as the device.
std::filesystem::path RenderPinch(const TempDir& dir) {
  synth::SynthOptions so;
  so.scene = "pinch";
  so.take = 90;
  so.output = dir / "pinch";
  synth::RunSynth(so);
  return so.output;
}

TEST(Live, HeadlessGivesTheOfflineTracksAndRecordsTheSession) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  TempDir dir;
  const std::filesystem::path rec = RenderPinch(dir);
  const std::string calibration = "preset:kinect-synth";
  // The paper's cube, placed where the recording's tracked thumb is (3 cm beside
  // its tip, so the tip is inside): the haptic loop renders contact forces.
  TrackOptions first;
  first.input = rec;
  first.calibration = calibration;
  first.output = dir / "where";
  RunTrack(first);
  const CsvTable where = CsvTable::Read(dir / "where" / "track.csv");
  std::optional<cv::Vec3d> thumb;
  for (size_t i = 0; i < where.rows() && !thumb; ++i) thumb = where.Point3(i, "thumb_tip");
  ASSERT_TRUE(thumb);
  const cv::Vec3d cube = *thumb + cv::Vec3d(0.03, 0, 0);
  nlohmann::json sj =
      ReadJson(std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json");
  sj["cube"]["start_m"] = {cube[0], cube[1], cube[2]};
  sj["floor"]["point_m"] = {cube[0], cube[1] + 0.05, cube[2]};
  const auto scenario = dir / "scenario.json";
  std::ofstream(scenario) << sj.dump(2);
  // 80 frames of the recording played three times over (270 frames): a
  // tracker slower than the playback's 30 fps (a sanitized build beside other
  // tests) drops frames, and still receives 80 before the playback ends.
  const std::filesystem::path looped = dir / "looped";
  test::LoopFakenect(rec, looped, 3);
  const auto r =
      RunOnFakenect(looped, "live --headless --realtime -c " + calibration + " -s '" +
                                scenario.string() + "' --frames 80 -o '" + (dir / "live").string() +
                                "' --record '" + (dir / "session").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  const CsvTable live = CsvTable::Read(dir / "live" / "track.csv");
  const nlohmann::json summary = ReadJson(dir / "live" / "summary.json")["summary"];
  ASSERT_EQ(live.rows(), 80u);
  ASSERT_EQ(summary["frames"].get<size_t>(), 80u);
  // --realtime: SCHED_FIFO where permitted, and said plainly where not.
  const std::string scheduling = summary["haptic_scheduling"];
  if (scheduling.rfind("SCHED_FIFO priority", 0) != 0) {
    EXPECT_EQ(scheduling.rfind("normal (SCHED_FIFO not permitted: ", 0), 0u) << scheduling;
    EXPECT_NE(r.out.find("--realtime: the haptic loop runs at normal"), std::string::npos) << r.out;
  }
  const int64_t dropped =
      summary["dropped_by_consumer"].get<int64_t>() + summary["dropped_by_device"].get<int64_t>();

  // The session's recording holds exactly the frames the tracker received, and
  // offline `track` over it gives the live tracks, filtered values included.
  auto offline = [&](const std::filesystem::path& input, const std::string& name) {
    TrackOptions t;
    t.input = input;
    t.calibration = calibration;
    t.output = dir / name;
    RunTrack(t);
    return CsvTable::Read(dir / name / "track.csv");
  };
  EXPECT_EQ(ExpectSameTracks(live, offline(dir / "session", "offline-session")), 80u);
  // With no frame dropped, they are also the played recording's tracks.
  if (dropped == 0) {
    EXPECT_EQ(ExpectSameTracks(live, offline(looped, "offline-original")), 80u);
  }

  // The haptic loop ran beside the tracker and wrote the offline files.
  const CsvTable forces = CsvTable::Read(dir / "live" / "forces.csv");
  EXPECT_GT(forces.rows(), 10u);
  EXPECT_GT(summary["simulate"]["steps"].get<int64_t>(), 100);
  EXPECT_EQ(CsvTable::Read(dir / "live" / "loop_timing.csv").rows(),
            summary["simulate"]["steps"].get<size_t>());
  EXPECT_EQ(summary["simulate"]["gravity_source"], "accelerometer");

  // Offline `simulate` on the session's own track.csv replays the forces live
  // wrote, sample for sample: one filter state, one clock, the same steps.
  SimulateOptions so;
  so.track = dir / "live";
  so.scenario = scenario;
  so.output = dir / "replay";
  const haptics::GraspSummary replay = RunSimulate(so);
  EXPECT_EQ(replay.gravity_source.rfind("accelerometer", 0), 0u) << replay.gravity_source;
  const CsvTable replayed_forces = CsvTable::Read(dir / "replay" / "forces.csv");
  const size_t common = std::min(forces.rows(), replayed_forces.rows());
  // The replay ends at the last frame the haptic loop took up; live ran on until it stopped.
  EXPECT_GT(common, forces.rows() * 8 / 10)
      << forces.rows() << " live rows, " << replayed_forces.rows() << " replayed";
  ASSERT_EQ(forces.header(), replayed_forces.header());
  double max_force_n = 0;
  for (size_t r = 0; r < common; ++r)
    for (int c = 0; c < static_cast<int>(forces.header().size()); ++c) {
      ASSERT_NEAR(forces.Number(r, c), replayed_forces.Number(r, c), 1e-6)
          << forces.header()[static_cast<size_t>(c)] << " row " << r;
      const std::string& name = forces.header()[static_cast<size_t>(c)];
      if (name.size() > 2 && name.compare(name.size() - 2, 2, "_n") == 0)
        max_force_n = std::max(max_force_n, std::abs(forces.Number(r, c)));
    }
  // Not a replay of nothing: the thumb presses into the cube.
  EXPECT_GT(max_force_n, 0.01);

  // The session's recording reads back as the frames that were received:
  // through the project's reader and through libfreenect (fakenect) alike.
  FakenectSource original(looped), recorded(dir / "session");
  ASSERT_EQ(*recorded.FrameCount(), 80);
  std::map<uint32_t, int64_t> original_by_ts;
  for (int64_t i = 0; i < *original.FrameCount(); ++i)
    original_by_ts[original.Read(i).device_ts] = i;
  int64_t with_accel = 0;
  for (int64_t i = 0; i < *recorded.FrameCount(); ++i) {
    const RawFrame f = recorded.Read(i);
    const RawFrame g = original.Read(original_by_ts.at(f.device_ts));
    ASSERT_TRUE(test::SameMat(f.depth, g.depth)) << "frame " << i;
    // The accelerometer is polled beside the depth stream (every 30 ms), so a
    // frame may carry the reading just before or after the one the recording
    // pairs it with: both about 1 g (819 counts) along +y, within its noise.
    if (f.accel) {
      ++with_accel;
      ASSERT_TRUE(g.accel);
      EXPECT_NEAR(f.accel->y, g.accel->y, 30) << "frame " << i;
    }
  }
  EXPECT_GE(with_accel, *recorded.FrameCount() - 3);
  const auto replayed = test::Replay(dir / "session", 5, dir);
  ASSERT_GE(replayed.size(), 3u);
  for (const auto& [ts, depth] : replayed)
    EXPECT_TRUE(test::SameMat(depth, original.Read(original_by_ts.at(ts)).depth)) << ts;
  EXPECT_TRUE(std::filesystem::exists(dir / "session" / "calibration.yaml"));
}

std::string FileText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Each application run live writes, byte for byte, what its offline command
// writes over the session's recording (which holds exactly the frames live
// mode received), and sends its serial device the same bytes.
TEST(Live, ApplicationsWriteTheOfflineRowsAndBytes) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  auto live_on = [&](const std::filesystem::path& recording, const std::string& calibration,
                     int frames, const std::string& name, const std::string& args) {
    const auto r = RunOnFakenect(recording, "live --headless -c " + calibration + " --frames " +
                                                std::to_string(frames) + " -o '" +
                                                (dir / name).string() + "' --record '" +
                                                (dir / (name + "-rec")).string() + "' " + args);
    EXPECT_EQ(r.code, 0) << r.out;
    return ReadJson(dir / name / "summary.json")["summary"];
  };
  // The recordings played over and over (see HeadlessGivesTheOfflineTracks...):
  // frames a slow tracker drops do not end the playback before it has its 80.
  const std::filesystem::path looped = dir / "looped";
  test::LoopFakenect(rec, looped, 3);
  auto live = [&](const std::string& name, const std::string& args) {
    return live_on(looped, "preset:rgbdemo", 80, name, args);
  };
  auto same_file = [&](const std::string& a, const std::string& b, const std::string& file) {
    const std::string x = FileText(dir / a / file), y = FileText(dir / b / file);
    EXPECT_FALSE(x.empty()) << a << "/" << file;
    EXPECT_EQ(x, y) << file << ": live and offline differ";
    return std::count(x.begin(), x.end(), '\n') - 1;  // rows below the header
  };

  {  // The pen, with the background model learnt from the first 10 frames.
    const nlohmann::json s = live("pen", "--app pen --background 10");
    PenRunOptions o;
    o.input = dir / "pen-rec";
    o.calibration = "preset:rgbdemo";
    o.output = dir / "pen-offline";
    o.tracker.background.frames = 10;
    const PenSummary off = RunPen(o);
    EXPECT_GT(same_file("pen", "pen-offline", "strokes.csv"), 20);
    EXPECT_EQ(s["app"]["strokes"], off.strokes);
    EXPECT_EQ(ReadJson(dir / "pen" / "summary.json")["options"]["tracker"]["kind"], "closest");
  }
  {  // Gestures, commanding an NXT on a pseudo-terminal, over the first 130
     // frames of the synthetic gestures scene (the real recording shows no
     // hand, only a table's corner): its first command ends at frame 111.
    synth::SynthOptions so;
    so.scene = "gestures";
    so.take = 130;
    so.output = dir / "synth-gestures";
    synth::RunSynth(so);
    test::LoopFakenect(so.output, dir / "synth-gestures-looped", 2);
    test::PtyReader nxt_live, nxt_offline;
    const nlohmann::json s = live_on(dir / "synth-gestures-looped", "preset:kinect-synth", 130,
                                     "gestures", "--app gestures --nxt " + nxt_live.name());
    GesturesRunOptions o;
    o.input = dir / "gestures-rec";
    o.calibration = "preset:kinect-synth";
    o.output = dir / "gestures-offline";
    o.nxt = nxt_offline.name();
    const GesturesSummary off = RunGestures(o);
    EXPECT_GE(same_file("gestures", "gestures-offline", "events.csv"), 1);
    same_file("gestures", "gestures-offline", "motions.csv");
    EXPECT_EQ(s["app"]["commands"], nlohmann::json(off.commands));
    const std::vector<uint8_t> sent = nxt_live.Stop();
    EXPECT_FALSE(sent.empty());
    EXPECT_EQ(sent, nxt_offline.Stop());
  }
  {  // The arm following the index fingertip of a synthetic pinch, driving an
     // Arduino on a pty.
    test::LoopFakenect(RenderPinch(dir), dir / "pinch-looped", 3);
    test::PtyReader arduino_live, arduino_offline;
    const nlohmann::json s = live_on(dir / "pinch-looped", "preset:kinect-synth", 80, "arm",
                                     "--app arm --point index_tip --serial " + arduino_live.name());
    ArmRunOptions o;
    o.input = dir / "arm-rec";
    o.calibration = "preset:kinect-synth";
    o.output = dir / "arm-offline";
    o.point = "index_tip";
    o.serial = arduino_offline.name();
    const ArmSummary off = RunArm(o);
    EXPECT_EQ(same_file("arm", "arm-offline", "angles.csv"), 80);
    EXPECT_EQ(s["app"]["with_point"], off.with_point);
    EXPECT_GT(off.with_point, 70);
    EXPECT_LT(off.unreachable, off.frames);  // the arm moves, not only clamped
    EXPECT_GT(off.shoulder_max_deg - off.shoulder_min_deg, 2.0);
    const std::vector<uint8_t> sent = arduino_live.Stop();
    EXPECT_EQ(sent.size(), 160u);  // a 2-byte packet per frame
    EXPECT_EQ(sent, arduino_offline.Stop());
  }
}

// An application's flags are checked before the device opens: nothing is written.
TEST(Live, ApplicationMisuseIsAUsageError) {
  TempDir dir;
  const std::string bin = std::string("'") + DEPTHGRASP_BIN +
                          "' live --headless -c preset:rgbdemo -o '" + (dir / "live").string() +
                          "' ";
  const auto tracker = test::RunCommand(bin + "--app pen --tracker hand");
  EXPECT_EQ(tracker.code, 2) << tracker.out;
  EXPECT_NE(tracker.out.find("--app pen chooses its tracker"), std::string::npos) << tracker.out;
  const auto point = test::RunCommand(bin + "--app arm --point elbow");
  EXPECT_EQ(point.code, 2) << point.out;
  EXPECT_NE(point.out.find("--point 'elbow'"), std::string::npos) << point.out;
  const auto port =
      test::RunCommand(bin + "--app gestures --nxt '" + (dir / "no-such-tty").string() + "'");
  EXPECT_EQ(port.code, 1) << port.out;
  EXPECT_NE(port.out.find("no-such-tty"), std::string::npos) << port.out;
  const auto both = test::RunCommand(
      bin + "--app pen -s '" +
      (std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json").string() +
      "'");
  EXPECT_EQ(both.code, 2) << both.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "live"));
}

// The haptic loop beside the tracker while stress-ng loads every core: the run
// stops by itself and accounts for every frame (tracked, or dropped and
// counted). benchmarks/live_under_load.sh measures the timing.
TEST(Live, UnderLoadEveryFrameIsAccountedFor) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  if (test::RunCommand("command -v stress-ng").code != 0) GTEST_SKIP() << "stress-ng absent";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  const auto scenario =
      std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json";
  const auto r = test::RunCommand(
      "stress-ng --cpu 0 --timeout 8s >/dev/null 2>&1 & s=$!; LD_LIBRARY_PATH=" +
      std::string(test::kFakenectLib) + " FAKENECT_PATH='" + rec.string() + "' timeout 60 '" +
      DEPTHGRASP_BIN + "' live --headless --realtime -c preset:rgbdemo -s '" + scenario.string() +
      "' --frames 500 --stall-timeout 1.5 -o '" + (dir / "live").string() +
      "' 2>&1; rc=$?; kill $s 2>/dev/null; wait $s 2>/dev/null; exit $rc");
  // The recording's end stops the device (exit 1, outputs complete).
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("stopped streaming"), std::string::npos) << r.out;
  const nlohmann::json summary = ReadJson(dir / "live" / "summary.json")["summary"];
  const size_t rows = CsvTable::Read(dir / "live" / "track.csv").rows();
  EXPECT_EQ(summary["frames"].get<size_t>(), rows);
  EXPECT_EQ(rows + summary["dropped_by_consumer"].get<size_t>(), 96u);
  EXPECT_GT(rows, 48u);  // at least half the frames tracked under full load
  EXPECT_GT(summary["simulate"]["steps"].get<int64_t>(), 1000);
  EXPECT_GT(summary["haptic_period_us"]["p99"].get<double>(), 0.0);
  EXPECT_EQ(CsvTable::Read(dir / "live" / "loop_timing.csv").rows(),
            summary["simulate"]["steps"].get<size_t>());
}

TEST(Live, RecordWritesWhatTheDeviceStreams) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  const auto r = RunOnFakenect(
      rec, "record --frames 12 -c preset:rgbdemo -o '" + (dir / "rec").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  FakenectSource original(rec), recorded(dir / "rec");
  ASSERT_EQ(*recorded.FrameCount(), 12);
  for (int64_t i = 0; i < *recorded.FrameCount(); ++i) {
    const RawFrame f = recorded.Read(i), g = original.Read(i);
    EXPECT_EQ(f.device_ts, g.device_ts);
    EXPECT_TRUE(test::SameMat(f.depth, g.depth)) << i;
  }
  // An existing folder is not replaced without --overwrite.
  const auto again = RunOnFakenect(rec, "record --frames 2 -o '" + (dir / "rec").string() + "'");
  EXPECT_EQ(again.code, 2) << again.out;
}

TEST(Live, DeviceThatStopsStreamingEndsWithCompleteOutputs) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  // Debian's fakenect stops at the end of the 96-frame recording.
  const auto r =
      RunOnFakenect(rec, "live --headless -c preset:rgbdemo --frames 500 --stall-timeout 1.5 -o '" +
                             (dir / "live").string() + "'");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("stopped streaming"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames written"), std::string::npos) << r.out;
  // Every frame the recording holds was either tracked and written or counted as dropped.
  const nlohmann::json summary = ReadJson(dir / "live" / "summary.json")["summary"];
  const size_t rows = CsvTable::Read(dir / "live" / "track.csv").rows();
  EXPECT_EQ(summary["frames"].get<size_t>(), rows);
  EXPECT_EQ(rows + summary["dropped_by_consumer"].get<size_t>(), 96u);
}

TEST(Live, StallTimeoutMustBePositive) {
  TempDir dir;
  const auto r = test::RunCommand(std::string("'") + DEPTHGRASP_BIN +
                                  "' live --headless -c preset:rgbdemo --stall-timeout 0 -o '" +
                                  (dir / "live").string() + "'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("live.stall_timeout_s = 0: must be > 0"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "live"));
}

TEST(Live, CtrlCFlushesAndExits130) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  const std::string cmd =
      std::string("LD_LIBRARY_PATH=") + test::kFakenectLib + " FAKENECT_PATH='" + rec.string() +
      "' '" + DEPTHGRASP_BIN + "' live --headless -c preset:rgbdemo -o '" +
      (dir / "live").string() +
      "' & pid=\\$!; "
      // Ctrl-C once frames are flowing: the staged track.csv has rows.
      "for i in \\$(seq 200); do [ \\$(cat '" +
      dir.path().string() +
      "'/.live.partial-*/track.csv 2>/dev/null | wc -l) -gt 12 ] && break; sleep 0.05; done; "
      "kill -INT \\$pid; wait \\$pid";
  const auto r = test::RunCommand("bash -c \"" + cmd + "\"");
  EXPECT_EQ(r.code, 130) << r.out;
  const CsvTable t = CsvTable::Read(dir / "live" / "track.csv");
  EXPECT_GT(t.rows(), 10u);
  EXPECT_EQ(ReadJson(dir / "live" / "summary.json")["summary"]["stopped_because"], "interrupted");
  // The message says what was kept (other commands keep nothing on Ctrl-C).
  EXPECT_NE(r.out.find("interrupted; "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames written to " + (dir / "live").string()), std::string::npos) << r.out;
}

TEST(Live, NoDeviceIsAClearError) {
  TempDir dir;
  // The real libfreenect on a machine without a Kinect (or without USB access).
  const auto r =
      test::RunCommand(std::string("'") + DEPTHGRASP_BIN +
                       "' live --headless -c preset:rgbdemo -o '" + (dir / "live").string() + "'");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("libfreenect:"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "live"));
}

// The window (tracking overlay beside the simulated scene) on a virtual X
// display: a screenshot of the display holds both halves.
TEST(Live, WindowRendersUnderXvfb) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  if (test::RunCommand("command -v xvfb-run && command -v xwd && command -v xwdtopnm && command -v "
                       "ppmhist && command -v pnmdepth")
          .code != 0)
    GTEST_SKIP() << "xvfb-run, xwd, xwdtopnm or ppmhist absent (packages xvfb, x11-apps, netpbm)";
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  TempDir dir;
  const auto scenario =
      std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json";
  // Qt's font and D-Bus libraries keep allocations to exit: not ours to report
  // (under LeakSanitizer).
  const std::string lsan =
      "LSAN_OPTIONS=suppressions=" +
      (std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "tests" / "lsan.supp").string();
  const std::string shot = (dir / "shot.ppm").string();
  const auto script =
      std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "tests" / "live" / "screenshot_window.sh";
  const auto r = test::RunCommand(
      "xvfb-run -a -s '-screen 0 1400x600x24' bash '" + script.string() + "' '" + shot + "' env " +
      lsan + " LD_LIBRARY_PATH=" + test::kFakenectLib + " FAKENECT_PATH='" + rec.string() + "' '" +
      DEPTHGRASP_BIN + "' live -c preset:rgbdemo -s '" + scenario.string() +
      "' --duration 2.8 -o '" + (dir / "live").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << "no screenshot";
  // Not blank: the depth overlay (greys and the hand's orange) and the scene view
  // (its dark background and the cube's yellow edges) are both on screen.
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 60.0);
  int yellow = 0, dark_scene = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);  // BGR
      if (p[2] > 200 && p[1] > 170 && p[0] < 120) ++yellow;
      if (p == cv::Vec3b(40, 30, 30)) ++dark_scene;
    }
  EXPECT_GT(yellow, 200) << "cube edges not on screen";
  EXPECT_GT(dark_scene, 100000) << "scene view not on screen";
}

}  // namespace
}  // namespace depthgrasp
