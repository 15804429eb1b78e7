#include "io/raw_stream.h"

#include <fstream>
#include <vector>

#include "core/error.h"
#include "io/pgm_source.h"

namespace fs = std::filesystem;

namespace depthgrasp {
namespace {
constexpr int64_t kPixels = static_cast<int64_t>(kDepthWidth) * kDepthHeight;
}

const char* ToString(RawLayout layout) {
  switch (layout) {
    case RawLayout::kUnpacked11:
      return "unpacked11";
    case RawLayout::kPacked11:
      return "packed11";
    case RawLayout::kPacked10:
      return "packed10";
  }
  return "?";
}

RawLayout ParseRawLayout(const std::string& text) {
  if (text == "unpacked11") return RawLayout::kUnpacked11;
  if (text == "packed11") return RawLayout::kPacked11;
  if (text == "packed10") return RawLayout::kPacked10;
  throw UsageError("raw layout '" + text + "': expected unpacked11, packed11 or packed10");
}

int64_t FrameBytes(RawLayout layout) {
  switch (layout) {
    case RawLayout::kUnpacked11:
      return kPixels * 2;
    case RawLayout::kPacked11:
      return kPixels * 11 / 8;
    case RawLayout::kPacked10:
      return kPixels * 10 / 8;
  }
  return 0;
}

void UnpackPacked11(const uint8_t* raw, uint16_t* frame, int64_t n) {
  constexpr uint16_t kMask = (1 << 11) - 1;
  for (; n >= 8; n -= 8, raw += 11, frame += 8) {
    const unsigned r0 = raw[0], r1 = raw[1], r2 = raw[2], r3 = raw[3], r4 = raw[4], r5 = raw[5],
                   r6 = raw[6], r7 = raw[7], r8 = raw[8], r9 = raw[9], r10 = raw[10];
    frame[0] = static_cast<uint16_t>(((r0 << 3) | (r1 >> 5)) & kMask);
    frame[1] = static_cast<uint16_t>(((r1 << 6) | (r2 >> 2)) & kMask);
    frame[2] = static_cast<uint16_t>(((r2 << 9) | (r3 << 1) | (r4 >> 7)) & kMask);
    frame[3] = static_cast<uint16_t>(((r4 << 4) | (r5 >> 4)) & kMask);
    frame[4] = static_cast<uint16_t>(((r5 << 7) | (r6 >> 1)) & kMask);
    frame[5] = static_cast<uint16_t>(((r6 << 10) | (r7 << 2) | (r8 >> 6)) & kMask);
    frame[6] = static_cast<uint16_t>(((r8 << 5) | (r9 >> 3)) & kMask);
    frame[7] = static_cast<uint16_t>(((r9 << 8) | r10) & kMask);
  }
}

void UnpackPacked10(const uint8_t* src, uint16_t* dest, int64_t n) {
  constexpr uint32_t kMask = (1u << 10) - 1;
  uint32_t buffer = 0;
  int bits_in = 0;
  while (n--) {
    while (bits_in < 10) {
      buffer = (buffer << 8) | *(src++);
      bits_in += 8;
    }
    bits_in -= 10;
    *(dest++) = static_cast<uint16_t>((buffer >> bits_in) & kMask);
  }
}

RawStreamSource::RawStreamSource(fs::path path, Options options)
    : path_(std::move(path)), options_(options) {
  std::error_code ec;
  if (!fs::is_regular_file(path_, ec)) throw DataError({path_.string()}, "no such raw stream file");
  const int64_t size = static_cast<int64_t>(fs::file_size(path_, ec));
  if (size == 0) throw DataError({path_.string()}, "empty raw stream file");
  if (options_.layout) {
    layout_ = *options_.layout;
  } else {
    const std::string ext = path_.extension().string();
    if (ext == ".raw11" || ext == ".u16") {
      layout_ = RawLayout::kUnpacked11;
    } else if (ext == ".p11") {
      layout_ = RawLayout::kPacked11;
    } else if (ext == ".p10") {
      layout_ = RawLayout::kPacked10;
    } else {
      std::vector<RawLayout> fits;
      for (RawLayout l : {RawLayout::kUnpacked11, RawLayout::kPacked11, RawLayout::kPacked10})
        if (size % FrameBytes(l) == 0) fits.push_back(l);
      if (fits.size() != 1)
        throw DataError({path_.string()},
                        std::to_string(size) + " bytes " +
                            (fits.empty() ? "is a whole number of frames in no raw layout"
                                          : "fits several raw layouts") +
                            " (614400, 422400 or 384000 bytes a frame); pass --raw-layout");
      layout_ = fits.front();
    }
  }
  const int64_t fb = FrameBytes(layout_);
  if (size % fb != 0)
    throw DataError({path_.string(), size / fb, (size / fb) * fb},
                    std::string("truncated: ") + std::to_string(size) +
                        " bytes is not a whole number of " + ToString(layout_) + " frames of " +
                        std::to_string(fb) + " bytes");
  frames_ = size / fb;
}

std::string RawStreamSource::Describe() const {
  return std::string("raw stream ") + path_.string() + " (" + ToString(layout_) + ", " +
         std::to_string(frames_) + " frames)";
}

nlohmann::json RawStreamSource::Metadata() const {
  return {{"layout", ToString(layout_)},
          {"frames", frames_},
          {"timestamps", "synthesised at " + std::to_string(options_.fps) + " fps"}};
}

RawFrame RawStreamSource::ReadChecked(int64_t index) const {
  const int64_t fb = FrameBytes(layout_);
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw DataError({path_.string(), index}, "cannot open file");
  in.seekg(index * fb);
  std::vector<uint8_t> bytes(static_cast<size_t>(fb));
  in.read(reinterpret_cast<char*>(bytes.data()), fb);
  if (in.gcount() != fb)
    throw DataError({path_.string(), index, index * fb + in.gcount()}, "truncated frame");
  RawFrame f;
  f.index = index;
  f.depth_file = path_.string();
  f.depth.create(kDepthHeight, kDepthWidth);
  uint16_t* out = f.depth.ptr<uint16_t>();
  switch (layout_) {
    case RawLayout::kUnpacked11:
      for (int64_t i = 0; i < kPixels; ++i) {
        const uint16_t v = static_cast<uint16_t>(bytes[2 * i] | (bytes[2 * i + 1] << 8));
        if (v > kRawMax)
          throw DataError(
              {path_.string(), index, index * fb + 2 * i},
              "sample value " + std::to_string(v) + " above 2047; not 11-bit raw depth");
        out[i] = v;
      }
      break;
    case RawLayout::kPacked11:
      UnpackPacked11(bytes.data(), out, kPixels);
      break;
    case RawLayout::kPacked10:
      UnpackPacked10(bytes.data(), out, kPixels);
      // 10-bit codes keep their value; only the no-depth code moves to 2047.
      for (int64_t i = 0; i < kPixels; ++i)
        if (out[i] == 1023) out[i] = kRawNoDepth;
      break;
  }
  SynthesiseTimestamps(index, options_.fps, &f);
  return f;
}

}  // namespace depthgrasp
