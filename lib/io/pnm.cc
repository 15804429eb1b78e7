#include "io/pnm.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/error.h"
#include "core/files.h"
#include "core/frame.h"

namespace depthgrasp {
namespace {

DataLocation Loc(const std::string& file, int64_t frame,
                 std::optional<int64_t> offset = std::nullopt) {
  DataLocation where{file, std::nullopt, offset};
  if (frame >= 0) where.frame = frame;
  return where;
}

// Decodes the samples big-endian (the PGM standard) into `dst` and counts the
// samples above 2047 read in each byte order, in one pass: a sample is above
// 2047 exactly when its high byte is above 7. Eight samples at a time.
void DecodeBigAndCount(const unsigned char* data, int64_t n, uint16_t* dst, int64_t* big,
                       int64_t* little) {
  int64_t b = 0, l = 0, i = 0;
#if defined(__SSE2__)
  const __m128i high = _mm_set1_epi16(static_cast<short>(0xF800)), zero = _mm_setzero_si128();
  while (i + 8 <= n) {
    // Per 16-bit lane, counts of samples within range (subtracting the all-ones
    // of a compare), flushed before a lane can overflow.
    __m128i ok_big = zero, ok_little = zero;
    const int64_t end = std::min(n, i + 8 * 32768) & ~int64_t{7};
    int64_t k = i;
    for (; k + 8 <= end; k += 8) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 2 * k));
      const __m128i swapped = _mm_or_si128(_mm_slli_epi16(v, 8), _mm_srli_epi16(v, 8));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + k), swapped);
      ok_big = _mm_sub_epi16(ok_big, _mm_cmpeq_epi16(_mm_and_si128(swapped, high), zero));
      ok_little = _mm_sub_epi16(ok_little, _mm_cmpeq_epi16(_mm_and_si128(v, high), zero));
    }
    alignas(16) uint16_t cb[8], cl[8];
    _mm_store_si128(reinterpret_cast<__m128i*>(cb), ok_big);
    _mm_store_si128(reinterpret_cast<__m128i*>(cl), ok_little);
    int64_t within_big = 0, within_little = 0;
    for (int j = 0; j < 8; ++j) within_big += cb[j], within_little += cl[j];
    b += (k - i) - within_big;
    l += (k - i) - within_little;
    i = k;
  }
#endif
  for (; i < n; ++i) {
    b += data[2 * i] > 7;
    l += data[2 * i + 1] > 7;
    dst[i] = static_cast<uint16_t>(data[2 * i] << 8 | data[2 * i + 1]);
  }
  *big = b, *little = l;
}

// Byte offset of the first sample above 2047 in `order`.
int64_t FirstAbove2047(const unsigned char* data, int64_t n, ByteOrder order) {
  const int hi = order == ByteOrder::kBig ? 0 : 1;
  for (int64_t i = 0; i < n; ++i)
    if (data[2 * i + hi] > 7) return 2 * i;
  return -1;
}

void WriteBytes(const std::filesystem::path& path, const std::string& header, const void* data,
                size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(path.string() + ": cannot open for writing");
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw IoError(path.string() + ": write failed");
}

}  // namespace

const char* ToString(ByteOrder order) { return order == ByteOrder::kBig ? "big" : "little"; }

ByteOrderMode ParseByteOrderMode(const std::string& text) {
  if (text == "auto") return ByteOrderMode::kAuto;
  if (text == "big") return ByteOrderMode::kBig;
  if (text == "little") return ByteOrderMode::kLittle;
  throw UsageError("byte order '" + text + "': expected auto, big or little");
}

PnmHeader ParsePnmHeader(const std::string& bytes, const std::string& file, int64_t frame) {
  PnmHeader h;
  if (bytes.size() < 2 || bytes[0] != 'P' || (bytes[1] != '5' && bytes[1] != '6'))
    throw DataError(Loc(file, frame, 0), "not a binary PGM/PPM file (expected 'P5' or 'P6' magic)");
  h.kind = bytes[1];
  size_t pos = 2;
  int values[3];
  for (int k = 0; k < 3; ++k) {
    // Whitespace and '#' comments between fields.
    for (;;) {
      while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
      if (pos < bytes.size() && bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    if (pos >= bytes.size() || !std::isdigit(static_cast<unsigned char>(bytes[pos])))
      throw DataError(Loc(file, frame, static_cast<int64_t>(pos)),
                      std::string("malformed header: expected ") + (k == 0   ? "width"
                                                                    : k == 1 ? "height"
                                                                             : "maxval"));
    long v = 0;
    while (pos < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[pos]))) {
      v = v * 10 + (bytes[pos] - '0');
      if (v > 1000000)
        throw DataError(Loc(file, frame, static_cast<int64_t>(pos)),
                        "malformed header: number too large");
      ++pos;
    }
    values[k] = static_cast<int>(v);
  }
  if (pos >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[pos])))
    throw DataError(Loc(file, frame, static_cast<int64_t>(pos)),
                    "malformed header: expected one whitespace byte after maxval");
  h.width = values[0];
  h.height = values[1];
  h.maxval = values[2];
  h.data_offset = static_cast<int64_t>(pos + 1);
  return h;
}

namespace {

// The checks of a depth PGM's header against the file's size; the sample count.
int64_t CheckDepthHeader(const PnmHeader& h, int64_t file_size, const std::string& file,
                         int64_t frame, bool expect_kinect_size) {
  if (h.kind != '5')
    throw DataError(Loc(file, frame, 0), "expected a PGM depth image (P5), found P6");
  if (expect_kinect_size && (h.width != kDepthWidth || h.height != kDepthHeight))
    throw DataError(Loc(file, frame), "image is " + std::to_string(h.width) + "x" +
                                          std::to_string(h.height) + ", expected 640x480");
  if (h.width <= 0 || h.height <= 0) throw DataError(Loc(file, frame), "empty image in header");
  if (h.maxval < kRawMax || h.maxval > 65535)
    throw DataError(Loc(file, frame), "maxval " + std::to_string(h.maxval) +
                                          " cannot hold 11-bit raw depth (expected 2047..65535)");
  const int64_t n = static_cast<int64_t>(h.width) * h.height;
  const int64_t need = h.data_offset + 2 * n;
  if (file_size < need)
    throw DataError(Loc(file, frame, file_size), "truncated: " + std::to_string(file_size) +
                                                     " bytes, expected " + std::to_string(need));
  return n;
}

// Decodes the n samples at `data` into `out.depth` (already n samples). `data`
// may be the image's own memory (the file read straight into it).
void DecodeDepthSamples(const unsigned char* data, int64_t n, const PnmHeader& h,
                        ByteOrderMode mode, const std::string& file, int64_t frame, DepthPgm* out) {
  uint16_t* dst = out->depth.ptr<uint16_t>();
  const bool in_place = data == reinterpret_cast<const unsigned char*>(dst);
  int64_t bad_big = 0, bad_little = 0;
  DecodeBigAndCount(data, n, dst, &bad_big, &bad_little);
  ByteOrder order;
  if (mode == ByteOrderMode::kBig || mode == ByteOrderMode::kLittle) {
    order = mode == ByteOrderMode::kBig ? ByteOrder::kBig : ByteOrder::kLittle;
  } else {
    // Samples valid in both orders are rare (both bytes <= 7); ties keep the PGM standard.
    order = bad_little < bad_big ? ByteOrder::kLittle : ByteOrder::kBig;
  }
  const bool bad = (order == ByteOrder::kBig ? bad_big : bad_little) > 0;
  if (in_place && (bad || order == ByteOrder::kLittle)) {
    // The file's bytes again: each decoded sample's two bytes the other way round.
    for (int64_t i = 0; i < n; ++i) dst[i] = static_cast<uint16_t>(dst[i] << 8 | dst[i] >> 8);
  }
  if (bad) {
    const int64_t first_bad = FirstAbove2047(data, n, order);
    const auto* s = data + first_bad;
    const unsigned v = order == ByteOrder::kBig ? (s[0] << 8 | s[1]) : (s[1] << 8 | s[0]);
    throw DataError(Loc(file, frame, h.data_offset + first_bad),
                    "sample value " + std::to_string(v) + " above 2047 (" + ToString(order) +
                        "-endian); not 11-bit raw depth");
  }
  out->order = order;
  if (order == ByteOrder::kLittle) {  // decoded big-endian above: again, the other way round
    for (int64_t i = 0; i < n; ++i)
      dst[i] = static_cast<uint16_t>(data[2 * i + 1] << 8 | data[2 * i]);
  }
}

}  // namespace

DepthPgm ParseDepthPgm(const std::string& bytes, const std::string& file, ByteOrderMode mode,
                       int64_t frame, bool expect_kinect_size) {
  const PnmHeader h = ParsePnmHeader(bytes, file, frame);
  const int64_t n =
      CheckDepthHeader(h, static_cast<int64_t>(bytes.size()), file, frame, expect_kinect_size);
  DepthPgm out;
  out.maxval = h.maxval;
  out.depth.create(h.height, h.width);
  DecodeDepthSamples(reinterpret_cast<const unsigned char*>(bytes.data() + h.data_offset), n, h,
                     mode, file, frame, &out);
  return out;
}

DepthPgm ReadDepthPgm(const std::filesystem::path& path, ByteOrderMode mode, int64_t frame,
                      bool expect_kinect_size) {
  // The header from the file's first bytes, then the samples read straight
  // into the image and decoded there: no copy of the file in memory.
  const InputFile in(path, frame);
  std::string head(static_cast<size_t>(std::min<int64_t>(in.size(), 4096)), '\0');
  head.resize(static_cast<size_t>(in.ReadAt(0, head.data(), static_cast<int64_t>(head.size()))));
  const std::string file = path.string();
  PnmHeader h;
  try {
    h = ParsePnmHeader(head, file, frame);
  } catch (const DataError&) {
    if (static_cast<int64_t>(head.size()) == in.size()) throw;
    // A header longer than the first bytes (long comments): the whole file.
    return ParseDepthPgm(ReadFileBytes(path, frame), file, mode, frame, expect_kinect_size);
  }
  const int64_t n = CheckDepthHeader(h, in.size(), file, frame, expect_kinect_size);
  DepthPgm out;
  out.maxval = h.maxval;
  out.depth.create(h.height, h.width);
  auto* data = reinterpret_cast<unsigned char*>(out.depth.ptr<uint16_t>());
  const int64_t got = in.ReadAt(h.data_offset, data, 2 * n);
  // A file that shrank since it was opened: truncated at what was read.
  if (got < 2 * n) CheckDepthHeader(h, h.data_offset + got, file, frame, expect_kinect_size);
  DecodeDepthSamples(data, n, h, mode, file, frame, &out);
  return out;
}

void WriteDepthPgm(const std::filesystem::path& path, const cv::Mat1w& depth, ByteOrder order,
                   int maxval) {
  DG_CHECK(depth.isContinuous());
  const std::string header = "P5 " + std::to_string(depth.cols) + " " + std::to_string(depth.rows) +
                             " " + std::to_string(maxval) + "\n";
  const size_t n = depth.total();
  std::string data(2 * n, '\0');
  const uint16_t* src = depth.ptr<uint16_t>();
  for (size_t i = 0; i < n; ++i) {
    const uint16_t v = src[i];
    const char hi = static_cast<char>(v >> 8), lo = static_cast<char>(v & 0xff);
    data[2 * i] = order == ByteOrder::kBig ? hi : lo;
    data[2 * i + 1] = order == ByteOrder::kBig ? lo : hi;
  }
  WriteBytes(path, header, data.data(), data.size());
}

cv::Mat3b ReadPpm(const std::filesystem::path& path, int64_t frame) {
  const std::string bytes = ReadFileBytes(path, frame);
  const std::string file = path.string();
  const PnmHeader h = ParsePnmHeader(bytes, file, frame);
  if (h.kind != '6') throw DataError(Loc(file, frame, 0), "expected a PPM colour image (P6)");
  if (h.maxval != 255)
    throw DataError(Loc(file, frame), "maxval " + std::to_string(h.maxval) + ", expected 255");
  if (h.width <= 0 || h.height <= 0) throw DataError(Loc(file, frame), "empty image in header");
  const int64_t need = h.data_offset + 3LL * h.width * h.height;
  if (static_cast<int64_t>(bytes.size()) < need)
    throw DataError(
        Loc(file, frame, static_cast<int64_t>(bytes.size())),
        "truncated: " + std::to_string(bytes.size()) + " bytes, expected " + std::to_string(need));
  cv::Mat3b rgb(h.height, h.width);
  std::memcpy(rgb.data, bytes.data() + h.data_offset, 3ULL * h.width * h.height);
  return rgb;
}

void WritePpm(const std::filesystem::path& path, const cv::Mat3b& rgb) {
  DG_CHECK(rgb.isContinuous());
  const std::string header =
      "P6 " + std::to_string(rgb.cols) + " " + std::to_string(rgb.rows) + " 255\n";
  WriteBytes(path, header, rgb.data, rgb.total() * 3);
}

}  // namespace depthgrasp
