#include "io/fakenect.h"

#include <algorithm>
#include <fstream>

#include "core/error.h"
#include "io/open_recording.h"
#include "io/pgm_source.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::TempDir;

RawFrame MakeFrame(int64_t i, bool rgb) {
  RawFrame f;
  f.index = i;
  f.depth = test::RandomRaw(static_cast<uint32_t>(100 + i));
  f.host_s = 1313194329.195837 + i / 30.0;
  f.device_ts = static_cast<uint32_t>(3881455087u + i * kDeviceTicksPerFrame);
  if (rgb) {
    f.rgb.create(480, 640);
    cv::randu(f.rgb, 0, 255);
  }
  AccelSample a;
  a.x = static_cast<int16_t>(-6 + i);
  a.y = 800;
  a.z = 143;
  a.tilt_angle = 20;
  a.tilt_status = 0;
  a.host_s = f.host_s - 0.01;
  f.accel = a;
  return f;
}

TEST(Fakenect, NameParsing) {
  FakenectEntry e;
  ASSERT_TRUE(ParseFakenectName("d-1513096835.219278-2320228015.pgm", &e));
  EXPECT_EQ(e.type, 'd');
  EXPECT_DOUBLE_EQ(e.host_s, 1513096835.219278);
  EXPECT_EQ(e.device_ts, 2320228015u);
  EXPECT_TRUE(ParseFakenectName("a-1.5-7.dump", &e));
  EXPECT_FALSE(ParseFakenectName("d-1.5-7.ppm", &e));
  EXPECT_FALSE(ParseFakenectName("x-1.5-7.pgm", &e));
  EXPECT_FALSE(ParseFakenectName("d-1.5-99999999999.pgm", &e));
}

TEST(Fakenect, WriteReadRoundTrip) {
  TempDir dir;
  std::vector<RawFrame> frames;
  {
    FakenectWriter w(dir.path());
    for (int i = 0; i < 4; ++i) {
      frames.push_back(MakeFrame(i, i != 2));
      w.AddFrame(frames.back());
    }
    w.SetDeviceJson({{"const_shift", 200}});
    w.Close();
  }
  FakenectSource src(dir.path());
  ASSERT_EQ(src.FrameCount(), 4);
  EXPECT_EQ(src.rgb_count(), 3);
  ASSERT_TRUE(src.device_json().has_value());
  for (int i = 0; i < 4; ++i) {
    const RawFrame f = src.Read(i);
    EXPECT_TRUE(test::SameMat(f.depth, frames[i].depth)) << i;
    EXPECT_EQ(f.device_ts, frames[i].device_ts);
    EXPECT_NEAR(f.host_s, frames[i].host_s, 1e-6);
    // Frame 2 has no RGB of its own: it carries frame 1's, the latest before it.
    EXPECT_TRUE(test::SameMat(f.rgb, frames[i == 2 ? 1 : i].rgb)) << i;
    ASSERT_TRUE(f.accel.has_value());
    EXPECT_EQ(f.accel->x, frames[i].accel->x);
    EXPECT_EQ(f.accel->y, 800);
    EXPECT_EQ(f.accel->tilt_angle, 20);
  }
  // Files as record.c writes them: little-endian depth with maxval 65535.
  std::ifstream index(dir / "INDEX.txt");
  std::string line;
  while (std::getline(index, line) && line[0] != 'd') {
  }
  const std::string first = ReadFileBytes(dir / line);
  EXPECT_EQ(first.substr(0, 17), "P5 640 480 65535\n");
  EXPECT_EQ(static_cast<unsigned char>(first[17]), frames[0].depth(0) & 0xff);
}

TEST(Fakenect, SequentialNextMatchesRandomAccess) {
  TempDir dir;
  FakenectWriter w(dir.path());
  for (int i = 0; i < 3; ++i) w.AddFrame(MakeFrame(i, false));
  w.Close();
  FakenectSource src(dir.path());
  RawFrame f;
  int n = 0;
  while (src.Next(&f)) {
    EXPECT_EQ(f.index, n);
    EXPECT_TRUE(test::SameMat(f.depth, src.Read(n).depth));
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST(Fakenect, MissingFileNamedInIndex) {
  TempDir dir;
  std::ofstream(dir / "INDEX.txt") << "d-1.000000-10.pgm\nd-1.033000-20.pgm\n";
  WriteDepthPgm(dir / "d-1.000000-10.pgm", test::RandomRaw(3), ByteOrder::kLittle);
  FakenectSource src(dir.path());
  EXPECT_NO_THROW(src.Read(0));
  ExpectThrowWith<DataError>([&] { src.Read(1); },
                             {"d-1.033000-20.pgm", "frame 1", "missing", "INDEX.txt line 2"});
}

// An INDEX.txt line naming a directory, an INDEX.txt or device.json that is a
// directory: one located line each, never a std::ios or filesystem message.
TEST(Fakenect, DirectoriesWhereFilesBelongAreNamed) {
  TempDir dir;
  std::ofstream(dir / "INDEX.txt") << "d-1.000000-10.pgm\nd-1.033000-20.pgm\na-1.034000-20.dump\n";
  WriteDepthPgm(dir / "d-1.000000-10.pgm", test::RandomRaw(3), ByteOrder::kLittle);
  std::filesystem::create_directories(dir / "d-1.033000-20.pgm");
  FakenectSource src(dir.path());
  EXPECT_NO_THROW(src.Read(0));
  ExpectThrowWith<DataError>([&] { src.Read(1); },
                             {"d-1.033000-20.pgm", "frame 1", "is a directory, expected a file"});
  // The accelerometer reading of frame 1 (after it on INDEX.txt: frame 1 has none).
  std::filesystem::remove(dir / "d-1.033000-20.pgm");
  WriteDepthPgm(dir / "d-1.033000-20.pgm", test::RandomRaw(4), ByteOrder::kLittle);
  std::ofstream(dir / "INDEX.txt") << "a-1.034000-20.dump\nd-1.000000-10.pgm\n";
  std::filesystem::create_directories(dir / "a-1.034000-20.dump");
  ExpectThrowWith<DataError>([&] { FakenectSource(dir.path()).Read(0); },
                             {"a-1.034000-20.dump", "frame 0", "is a directory"});

  TempDir d2;
  std::filesystem::create_directories(d2 / "INDEX.txt");
  ExpectThrowWith<DataError>([&] { FakenectSource s(d2.path()); }, {"INDEX.txt", "is a directory"});
  TempDir d3;
  std::ofstream(d3 / "INDEX.txt") << "d-1.000000-10.pgm\n";
  WriteDepthPgm(d3 / "d-1.000000-10.pgm", test::RandomRaw(3), ByteOrder::kLittle);
  std::filesystem::create_directories(d3 / "device.json");
  ExpectThrowWith<DataError>([&] { FakenectSource s(d3.path()); },
                             {"device.json", "is a directory"});
}

TEST(Fakenect, BadFolders) {
  TempDir dir;
  std::filesystem::create_directories(dir / "empty");
  ExpectThrowWith<DataError>([&] { OpenRecording(dir / "empty"); }, {"empty", "no recording"});
  ExpectThrowWith<DataError>([&] { FakenectSource(dir / "empty"); }, {"INDEX.txt", "missing"});
  std::filesystem::create_directories(dir / "noframes");
  std::ofstream(dir / "noframes" / "INDEX.txt") << "a-1.000000-10.dump\n";
  ExpectThrowWith<DataError>([&] { FakenectSource(dir / "noframes"); },
                             {"INDEX.txt", "no depth frames"});
  std::filesystem::create_directories(dir / "badline");
  std::ofstream(dir / "badline" / "INDEX.txt") << "d-1.000000-10.pgm\nhello.txt\n";
  ExpectThrowWith<DataError>([&] { FakenectSource(dir / "badline"); },
                             {"INDEX.txt", "line 2", "hello.txt"});
  std::filesystem::create_directories(dir / "accel");
  std::ofstream(dir / "accel" / "INDEX.txt") << "a-1.000000-10.dump\nd-1.000000-10.pgm\n";
  std::ofstream(dir / "accel" / "a-1.000000-10.dump") << "short";
  WriteDepthPgm(dir / "accel" / "d-1.000000-10.pgm", test::RandomRaw(3), ByteOrder::kLittle);
  ExpectThrowWith<DataError>([&] { FakenectSource(dir / "accel").Read(0); },
                             {"a-1.000000-10.dump", "frame 0", "5 bytes", "12"});
}

// Published recordings: counts and ranges from ../shared/datasets/README.md. The
// README gives the range of the bulk of the pixels, so 99.8 % of valid samples
// must lie in it (a few saturated pixels read 2046 in real frames).
struct DatasetFacts {
  const char* name;
  int64_t depth_frames;
  int lo, hi;       // README's raw range
  double no_depth;  // README's no-depth share
};

void CheckDataset(const std::filesystem::path& path, const DatasetFacts& facts) {
  auto source = OpenRecording(path);
  ASSERT_EQ(source->FrameCount(), facts.depth_frames);
  int64_t holes = 0, pixels = 0, inside = 0, valid = 0;
  int lo = 4096;
  RawFrame f;
  while (source->Next(&f)) {
    ASSERT_EQ(f.depth.rows, 480);
    ASSERT_EQ(f.depth.cols, 640);
    for (int i = 0; i < f.depth.rows * f.depth.cols; ++i) {
      const uint16_t v = f.depth(i);
      ASSERT_LE(v, 2047);
      ++pixels;
      if (v == 2047) {
        ++holes;
        continue;
      }
      ++valid;
      lo = std::min<int>(lo, v);
      if (v >= facts.lo - 3 && v <= facts.hi + 3) ++inside;
    }
  }
  EXPECT_NEAR(lo, facts.lo, 4) << facts.name;
  EXPECT_GT(static_cast<double>(inside) / valid, 0.998) << facts.name;
  EXPECT_NEAR(static_cast<double>(holes) / pixels, facts.no_depth, 0.01) << facts.name;
}

TEST(Datasets, FakenectOfficePlanes) {
  DG_REQUIRE_DATASET(path, "fakenect-office-planes");
  CheckDataset(path, {"office-planes", 36, 909, 1019, 0.055});
  FakenectSource src(path);
  EXPECT_EQ(src.rgb_count(), 38);
  EXPECT_EQ(src.accel_count(), 587);
  RawFrame last = src.Read(35), first = src.Read(0);
  EXPECT_NEAR(last.host_s - first.host_s, 8.7, 0.1);
}

TEST(Datasets, FakenectOfficeShort) {
  DG_REQUIRE_DATASET(path, "fakenect-office-short");
  FakenectSource src(path);
  EXPECT_EQ(src.FrameCount(), 4);
  EXPECT_EQ(src.rgb_count(), 5);
  EXPECT_EQ(src.accel_count(), 53);
  // The first depth frame precedes every RGB image; the others carry one.
  EXPECT_TRUE(src.Read(0).rgb.empty());
  EXPECT_EQ(src.Read(1).rgb.size(), cv::Size(640, 480));
}

TEST(Datasets, FakenectTableHands) {
  DG_REQUIRE_DATASET(path, "fakenect-table-hands");
  CheckDataset(path, {"table-hands", 96, 405, 1040, 0.35});
  FakenectSource src(path);
  ASSERT_TRUE(src.device_json().has_value());
  EXPECT_EQ((*src.device_json())["const_shift"], 200);
  const RawFrame a = src.Read(0), b = src.Read(1);
  // Consecutive depth frames ~2,002,155 device ticks apart (README).
  EXPECT_NEAR(static_cast<double>(b.device_ts - a.device_ts), 2002155.0, 20000.0);
  // Frame 0 comes before the first accelerometer line; frame 1 carries one.
  EXPECT_FALSE(a.accel.has_value());
  ASSERT_TRUE(b.accel.has_value());
  EXPECT_NEAR(std::hypot(b.accel->x, b.accel->y, b.accel->z), AccelSample::kCountsPerG, 80);
}

TEST(Datasets, HerreraBigEndianPgms) {
  DG_REQUIRE_DATASET(path, "herrera-dcct-original");
  auto source = OpenRecording(path);
  EXPECT_EQ(source->Format(), "pgm");
  EXPECT_EQ(source->FrameCount(), 55);
  const DepthPgm pgm = ReadDepthPgm(path / "0000-d.pgm", ByteOrderMode::kAuto, 0);
  EXPECT_EQ(pgm.order, ByteOrder::kBig);
  EXPECT_EQ(pgm.maxval, 2048);
}

}  // namespace
}  // namespace depthgrasp
