// Raw stream files: 640x480 depth frames concatenated with no header, in one of
// libfreenect's layouts. Unpacking is bit-exact with libfreenect src/cameras.c.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "io/frame_source.h"

namespace depthgrasp {

enum class RawLayout {
  kUnpacked11,  // uint16 little-endian per pixel, 614,400 bytes a frame
  kPacked11,    // FREENECT_DEPTH_11BIT_PACKED: MSB-first, 8 pixels in 11 bytes, 422,400 bytes
  kPacked10,    // FREENECT_DEPTH_10BIT_PACKED: MSB-first, 4 pixels in 5 bytes, 384,000 bytes
};

const char* ToString(RawLayout layout);
// "unpacked11", "packed11", "packed10"; throws UsageError otherwise.
RawLayout ParseRawLayout(const std::string& text);
int64_t FrameBytes(RawLayout layout);

// libfreenect's convert_packed11_to_16bit: n must be a multiple of 8.
void UnpackPacked11(const uint8_t* packed, uint16_t* out, int64_t n);
// libfreenect's convert_packed_to_16bit with vw = 10.
void UnpackPacked10(const uint8_t* packed, uint16_t* out, int64_t n);

class RawStreamSource : public IndexedFrameSource {
 public:
  struct Options {
    // Layout; when unset it is taken from the extension (.raw11/.u16 -> unpacked11,
    // .p11 -> packed11, .p10 -> packed10) or else from the file size, if only one fits.
    std::optional<RawLayout> layout;
    double fps = 30.0;  // for synthesised timestamps
  };
  RawStreamSource(std::filesystem::path path, Options options);

  std::string Describe() const override;
  std::string Format() const override { return std::string("raw-") + ToString(layout_); }
  nlohmann::json Metadata() const override;
  RawLayout layout() const { return layout_; }

 protected:
  int64_t Count() const override { return frames_; }
  RawFrame ReadChecked(int64_t index) const override;

 private:
  std::filesystem::path path_;
  Options options_;
  RawLayout layout_;
  int64_t frames_ = 0;
};

}  // namespace depthgrasp
