#include "io/raw_stream.h"

#include <fstream>
#include <random>

#include "core/error.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::TempDir;

// Bit-by-bit reference: pixel i occupies bits [i*w, (i+1)*w) of an MSB-first stream.
std::vector<uint16_t> ReferenceUnpack(const std::vector<uint8_t>& bytes, int w, size_t n) {
  std::vector<uint16_t> out(n, 0);
  for (size_t i = 0; i < n; ++i)
    for (int b = 0; b < w; ++b) {
      const size_t bit = i * w + b;
      const int value = (bytes[bit / 8] >> (7 - bit % 8)) & 1;
      out[i] = static_cast<uint16_t>((out[i] << 1) | value);
    }
  return out;
}

// Bit-by-bit reference packer, ReferenceUnpack's inverse: the low w bits of each value.
std::vector<uint8_t> ReferencePack(const uint16_t* v, size_t n, int w) {
  std::vector<uint8_t> bytes((n * w + 7) / 8, 0);
  for (size_t i = 0; i < n; ++i)
    for (int b = 0; b < w; ++b) {
      const size_t bit = i * w + b;
      if ((v[i] >> (w - 1 - b)) & 1) bytes[bit / 8] |= static_cast<uint8_t>(0x80 >> (bit % 8));
    }
  return bytes;
}

// A frame appended to a raw stream file in `layout`, as the Kinect tools write
// it (unpacked: little-endian 16-bit words).
void AppendRawFrame(const std::filesystem::path& path, const cv::Mat1w& raw, RawLayout layout) {
  ASSERT_TRUE(raw.isContinuous());
  const uint16_t* v = raw.ptr<uint16_t>();
  const size_t n = raw.total();
  std::vector<uint8_t> bytes;
  if (layout == RawLayout::kUnpacked11) {
    for (size_t i = 0; i < n; ++i) {
      bytes.push_back(static_cast<uint8_t>(v[i] & 0xff));
      bytes.push_back(static_cast<uint8_t>(v[i] >> 8));
    }
  } else {
    bytes = ReferencePack(v, n, layout == RawLayout::kPacked11 ? 11 : 10);
  }
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::vector<uint8_t> RandomBytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  return b;
}

TEST(RawStream, Packed11MatchesBitReference) {
  const size_t n = 640 * 480;
  const auto bytes = RandomBytes(n * 11 / 8, 5);
  std::vector<uint16_t> out(n);
  UnpackPacked11(bytes.data(), out.data(), static_cast<int64_t>(n));
  EXPECT_EQ(out, ReferenceUnpack(bytes, 11, n));
}

TEST(RawStream, Packed10MatchesBitReference) {
  const size_t n = 640 * 480;
  const auto bytes = RandomBytes(n * 10 / 8, 6);
  std::vector<uint16_t> out(n);
  UnpackPacked10(bytes.data(), out.data(), static_cast<int64_t>(n));
  EXPECT_EQ(out, ReferenceUnpack(bytes, 10, n));
}

TEST(RawStream, KnownPacked11Pattern) {
  // Eight pixels 0x7ff, 0, 0x7ff, 0, ...: bits 11111111111 00000000000 ...
  const uint16_t px[8] = {0x7ff, 0, 0x7ff, 0, 0x7ff, 0, 0x7ff, 0};
  const std::vector<uint8_t> packed = ReferencePack(px, 8, 11);
  ASSERT_EQ(packed.size(), 11u);
  EXPECT_EQ(packed[0], 0xff);
  EXPECT_EQ(packed[1], 0xe0);
  uint16_t back[8];
  UnpackPacked11(packed.data(), back, 8);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(back[i], px[i]);
}

TEST(RawStream, AllLayoutsRoundTripThroughFiles) {
  TempDir dir;
  const cv::Mat1w a = test::RandomRaw(11, 0, 2046), b = test::RandomRaw(12, 0, 2046);
  for (RawLayout layout : {RawLayout::kUnpacked11, RawLayout::kPacked11, RawLayout::kPacked10}) {
    const auto path = dir / (std::string("s.") + ToString(layout));
    cv::Mat1w a10 = a.clone(), b10 = b.clone();
    if (layout == RawLayout::kPacked10) {  // 10-bit codes; 1023 means no depth
      for (int i = 0; i < 640 * 480; ++i) {
        a10(i) = a(i) == 2047 ? 1023 : a(i) & 0x3ff;
        if (a10(i) == 1023) a10(i) = 1022;
        b10(i) = b(i) == 2047 ? 1023 : b(i) & 0x3ff;
      }
    }
    AppendRawFrame(path, a10, layout);
    AppendRawFrame(path, b10, layout);
    EXPECT_EQ(static_cast<int64_t>(std::filesystem::file_size(path)), 2 * FrameBytes(layout));
    RawStreamSource src(path, {layout, 30.0});
    ASSERT_EQ(src.FrameCount(), 2);
    EXPECT_TRUE(test::SameMat(src.Read(0).depth, a10)) << ToString(layout);
    cv::Mat1w b_expect = b10.clone();
    if (layout == RawLayout::kPacked10) b_expect.setTo(2047, b10 == 1023);
    EXPECT_TRUE(test::SameMat(src.Read(1).depth, b_expect)) << ToString(layout);
    EXPECT_NEAR(src.Read(1).host_s, 1 / 30.0, 1e-12);
  }
  EXPECT_EQ(FrameBytes(RawLayout::kUnpacked11), 614400);
  EXPECT_EQ(FrameBytes(RawLayout::kPacked11), 422400);
  EXPECT_EQ(FrameBytes(RawLayout::kPacked10), 384000);
}

TEST(RawStream, LayoutFromSizeOrExtension) {
  TempDir dir;
  AppendRawFrame(dir / "one.bin", test::RandomRaw(1), RawLayout::kPacked11);
  EXPECT_EQ(RawStreamSource(dir / "one.bin", {}).layout(), RawLayout::kPacked11);
  AppendRawFrame(dir / "one.p10", test::RandomRaw(1, 0, 1000), RawLayout::kPacked10);
  EXPECT_EQ(RawStreamSource(dir / "one.p10", {}).layout(), RawLayout::kPacked10);
}

TEST(RawStream, BadStreams) {
  TempDir dir;
  AppendRawFrame(dir / "t.raw11", test::RandomRaw(1), RawLayout::kUnpacked11);
  std::ofstream(dir / "t.raw11", std::ios::app | std::ios::binary) << std::string(100, '\0');
  ExpectThrowWith<DataError>([&] { RawStreamSource(dir / "t.raw11", {}); },
                             {"t.raw11", "frame 1", "byte 614400", "truncated", "unpacked11"});
  std::ofstream(dir / "odd.bin", std::ios::binary) << std::string(1000, '\0');
  ExpectThrowWith<DataError>([&] { RawStreamSource(dir / "odd.bin", {}); },
                             {"odd.bin", "1000 bytes", "--raw-layout"});
  std::ofstream(dir / "empty.bin", std::ios::binary);
  ExpectThrowWith<DataError>([&] { RawStreamSource(dir / "empty.bin", {}); },
                             {"empty.bin", "empty"});
  cv::Mat1w big(480, 640, uint16_t(900));
  big(0, 5) = 4000;
  AppendRawFrame(dir / "v.raw11", big, RawLayout::kUnpacked11);
  ExpectThrowWith<DataError>([&] { RawStreamSource(dir / "v.raw11", {}).Read(0); },
                             {"v.raw11", "frame 0", "byte 10", "4000"});
}

}  // namespace
}  // namespace depthgrasp
