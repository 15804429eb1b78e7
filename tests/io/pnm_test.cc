#include "io/pnm.h"

#include <fstream>

#include "core/error.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::TempDir;

void WriteText(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

TEST(Pnm, DepthRoundTripBothByteOrders) {
  TempDir dir;
  const cv::Mat1w raw = test::RandomRaw(1);
  for (ByteOrder order : {ByteOrder::kBig, ByteOrder::kLittle}) {
    const auto path = dir / (std::string("d-") + ToString(order) + ".pgm");
    WriteDepthPgm(path, raw, order, order == ByteOrder::kBig ? 2048 : 65535);
    const DepthPgm auto_read = ReadDepthPgm(path, ByteOrderMode::kAuto, 0);
    EXPECT_EQ(auto_read.order, order);
    EXPECT_TRUE(test::SameMat(auto_read.depth, raw));
    const DepthPgm forced = ReadDepthPgm(
        path, order == ByteOrder::kBig ? ByteOrderMode::kBig : ByteOrderMode::kLittle, 0);
    EXPECT_TRUE(test::SameMat(forced.depth, raw));
  }
}

// Decoding runs eight samples at a time with a one-by-one tail: sizes that are
// not a multiple of eight, both orders, and a bad sample in the tail.
TEST(Pnm, OddSizesDecodeAndCountInTheTail) {
  TempDir dir;
  cv::RNG rng(4);
  for (const cv::Size size : {cv::Size(13, 7), cv::Size(3, 1), cv::Size(17, 1)}) {
    cv::Mat1w raw(size);
    rng.fill(raw, cv::RNG::UNIFORM, 0, 2048);
    for (ByteOrder order : {ByteOrder::kBig, ByteOrder::kLittle}) {
      const auto path = dir / (std::string("odd-") + ToString(order) + ".pgm");
      WriteDepthPgm(path, raw, order, 65535);
      const DepthPgm read = ReadDepthPgm(path, ByteOrderMode::kAuto, 0, false);
      EXPECT_EQ(read.order, order) << size;
      EXPECT_TRUE(test::SameMat(read.depth, raw)) << size;
    }
  }
  cv::Mat1w raw(7, 13, uint16_t(700));
  raw(6, 12) = 2100;  // the last sample, 90: byte offset 180 past the header
  WriteDepthPgm(dir / "tail.pgm", raw, ByteOrder::kBig, 65535);
  const std::string header = "P5 13 7 65535\n";
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "tail.pgm", ByteOrderMode::kBig, 0, false); },
                             {"tail.pgm", "byte " + std::to_string(header.size() + 180), "2100"});
}

TEST(Pnm, HeaderBytesMatchFakenectAndStandardLayout) {
  TempDir dir;
  WriteDepthPgm(dir / "a.pgm", cv::Mat1w(480, 640, uint16_t(0x0102)), ByteOrder::kBig, 2048);
  const std::string bytes = ReadFileBytes(dir / "a.pgm");
  EXPECT_EQ(bytes.substr(0, 16), "P5 640 480 2048\n");
  EXPECT_EQ(bytes.size(), 16u + 614400u);
  EXPECT_EQ(bytes[16], '\x01');  // big-endian: high byte first
  EXPECT_EQ(bytes[17], '\x02');
}

TEST(Pnm, DetectsOrderOfNearlyEmptyFrames) {
  // Mostly "no depth" (2047 = 0x07ff): swapped it reads 0xff07, far above 2047.
  TempDir dir;
  cv::Mat1w raw(480, 640, uint16_t(2047));
  raw(100, 100) = 600;
  WriteDepthPgm(dir / "le.pgm", raw, ByteOrder::kLittle);
  EXPECT_EQ(ReadDepthPgm(dir / "le.pgm", ByteOrderMode::kAuto, 0).order, ByteOrder::kLittle);
}

TEST(Pnm, ForcingTheWrongOrderNamesTheByteOffset) {
  TempDir dir;
  cv::Mat1w raw(480, 640, uint16_t(900));
  WriteDepthPgm(dir / "le.pgm", raw, ByteOrder::kLittle);
  // 900 = 0x0384, swapped 0x8403 = 33795 > 2047 at the first sample, byte 17.
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "le.pgm", ByteOrderMode::kBig, 3); },
                             {"le.pgm", "frame 3", "byte 17", "33795", "above 2047"});
}

TEST(Pnm, ValueAbove2047) {
  TempDir dir;
  cv::Mat1w raw(480, 640, uint16_t(800));
  raw(1, 2) = 3000;  // sample index 642 -> byte 17 + 1284
  WriteDepthPgm(dir / "v.pgm", raw, ByteOrder::kBig);
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "v.pgm", ByteOrderMode::kAuto, 7); },
                             {"v.pgm", "frame 7", "byte 1301", "3000"});
}

TEST(Pnm, BadInputs) {
  TempDir dir;
  WriteText(dir / "magic.pgm", "P2 640 480 2048\n");
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "magic.pgm", ByteOrderMode::kAuto, 0); },
                             {"magic.pgm", "byte 0", "P5"});
  WriteText(dir / "size.pgm", "P5 320 240 2048\n" + std::string(320 * 240 * 2, '\0'));
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "size.pgm", ByteOrderMode::kAuto, 0); },
                             {"size.pgm", "320x240", "640x480"});
  WriteText(dir / "maxval.pgm", "P5 640 480 255\n" + std::string(640 * 480, '\0'));
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "maxval.pgm", ByteOrderMode::kAuto, 0); },
                             {"maxval.pgm", "maxval 255", "2047..65535"});
  WriteText(dir / "trunc.pgm", "P5 640 480 2048\n" + std::string(1000, '\0'));
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "trunc.pgm", ByteOrderMode::kAuto, 2); },
                             {"trunc.pgm", "frame 2", "byte 1016", "truncated", "expected 614416"});
  WriteText(dir / "header.pgm", "P5 640 x 2048\n");
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "header.pgm", ByteOrderMode::kAuto, 0); },
                             {"header.pgm", "byte 7", "height"});
  ExpectThrowWith<DataError>([&] { ReadDepthPgm(dir / "absent.pgm", ByteOrderMode::kAuto, 4); },
                             {"absent.pgm", "frame 4", "missing"});
}

TEST(Pnm, HeaderCommentsAreSkipped) {
  TempDir dir;
  std::string data(614400, '\0');
  WriteText(dir / "c.pgm", "P5\n# made by hand\n640 480\n2048\n" + data);
  EXPECT_EQ(ReadDepthPgm(dir / "c.pgm", ByteOrderMode::kAuto, 0).depth(0, 0), 0);
}

// The file is read straight into the image after its header's first 4 KB; a
// header longer than that is read with the whole file, to the same image; the
// two readers agree on every file, in both byte orders.
TEST(Pnm, LongHeaderAndInMemoryParseAgree) {
  TempDir dir;
  const cv::Mat1w raw = test::RandomRaw(5);
  for (ByteOrder order : {ByteOrder::kBig, ByteOrder::kLittle}) {
    WriteDepthPgm(dir / "d.pgm", raw, order, 65535);
    const std::string bytes = ReadFileBytes(dir / "d.pgm");
    const std::string samples = bytes.substr(bytes.size() - 614400);
    const std::string long_header = "P5\n#" + std::string(6000, 'c') + "\n640 480 65535\n";
    WriteText(dir / "long.pgm", long_header + samples);
    for (const char* name : {"d.pgm", "long.pgm"}) {
      const DepthPgm read = ReadDepthPgm(dir / name, ByteOrderMode::kAuto, 0);
      const DepthPgm parsed =
          ParseDepthPgm(ReadFileBytes(dir / name), name, ByteOrderMode::kAuto, 0);
      EXPECT_EQ(read.order, order) << name;
      EXPECT_TRUE(test::SameMat(read.depth, raw)) << name;
      EXPECT_TRUE(test::SameMat(parsed.depth, raw)) << name;
    }
    // A bad sample after a long header: its offset counts the header.
    std::string bad = samples;
    bad[2 * 1000 + (order == ByteOrder::kBig ? 0 : 1)] = '\x09';
    WriteText(dir / "bad.pgm", long_header + bad);
    ExpectThrowWith<DataError>(
        [&] { ReadDepthPgm(dir / "bad.pgm", ByteOrderMode::kAuto, 1); },
        {"bad.pgm", "frame 1", "byte " + std::to_string(long_header.size() + 2000), "above 2047"});
  }
}

TEST(Pnm, PpmRoundTrip) {
  TempDir dir;
  cv::Mat3b rgb(480, 640);
  cv::randu(rgb, 0, 255);
  WritePpm(dir / "r.ppm", rgb);
  EXPECT_TRUE(test::SameMat(ReadPpm(dir / "r.ppm", 0), rgb));
  WriteText(dir / "r16.ppm", "P6 640 480 65535\n");
  ExpectThrowWith<DataError>([&] { ReadPpm(dir / "r16.ppm", 1); },
                             {"r16.ppm", "frame 1", "maxval 65535"});
}

}  // namespace
}  // namespace depthgrasp
