// Recordings written by FakenectWriter replay through libfreenect's own API:
// Debian's fakenect library stands in for libfreenect and streams the folder.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include "io/fakenect.h"
#include "synth/recording.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::TempDir;

using test::kFakenectLib;
using test::Replay;

TEST(FakenectPlayback, WrittenFolderReplaysBitExact) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  TempDir dir;
  std::map<uint32_t, cv::Mat1w> written;
  {
    FakenectWriter w(dir / "rec");
    for (int i = 0; i < 4; ++i) {
      RawFrame f;
      f.depth = test::RandomRaw(40 + i);
      f.host_s = 100.0 + i / 30.0;
      f.device_ts = 1000u + 2002155u * i;
      AccelSample a;
      a.y = 819;
      f.accel = a;
      w.AddFrame(f);
      written[f.device_ts] = f.depth;
    }
  }
  const auto got = Replay(dir / "rec", 3, dir);
  ASSERT_GE(got.size(), 2u);
  for (const auto& [ts, frame] : got) {
    ASSERT_TRUE(written.count(ts)) << "unexpected timestamp " << ts;
    EXPECT_TRUE(test::SameMat(frame, written[ts])) << ts;
  }
}

TEST(FakenectPlayback, SharedRecordingReadsAsLibfreenectDeliversIt) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  DG_REQUIRE_DATASET(path, "fakenect-table-hands");
  TempDir dir;
  const auto got = Replay(path, 2, dir);
  ASSERT_GE(got.size(), 1u);
  FakenectSource src(path);
  std::map<uint32_t, int64_t> by_ts;
  for (int64_t i = 0; i < 5; ++i) by_ts[src.Read(i).device_ts] = i;
  for (const auto& [ts, frame] : got) {
    ASSERT_TRUE(by_ts.count(ts)) << ts;
    EXPECT_TRUE(test::SameMat(frame, src.Read(by_ts[ts]).depth)) << ts;
  }
}

TEST(FakenectPlayback, SyntheticRecordingReplays) {
  if (!test::HaveFakenect()) GTEST_SKIP() << "fakenect library absent";
  TempDir dir;
  synth::SynthOptions o;
  o.scene = "open-hand";
  o.frames = 4;
  o.output = dir / "rec";
  synth::RunSynth(o);
  const auto got = Replay(dir / "rec", 3, dir);
  ASSERT_GE(got.size(), 2u);
  FakenectSource src(dir / "rec");
  std::map<uint32_t, int64_t> by_ts;
  for (int64_t i = 0; i < 4; ++i) by_ts[src.Read(i).device_ts] = i;
  for (const auto& [ts, frame] : got) {
    ASSERT_TRUE(by_ts.count(ts)) << ts;
    EXPECT_TRUE(test::SameMat(frame, src.Read(by_ts[ts]).depth)) << ts;
  }
}

}  // namespace
}  // namespace depthgrasp
