// Raw 11-bit streams: the packed 10/11-bit unpackers on any length, and a
// stream file of one frame plus the input (so a partial frame follows a whole one).
#include <vector>

#include "fuzz_util.h"
#include "io/raw_stream.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint16_t> out(size * 8 / 10 + 8);
  UnpackPacked11(data, out.data(), static_cast<int64_t>(size * 8 / 11));
  UnpackPacked10(data, out.data(), static_cast<int64_t>(size * 8 / 10));
  for (RawLayout layout : {RawLayout::kUnpacked11, RawLayout::kPacked11, RawLayout::kPacked10}) {
    const auto path = fuzz::Scratch() / "s.raw";
    std::vector<uint8_t> bytes(static_cast<size_t>(FrameBytes(layout)), 0x55);
    bytes.insert(bytes.end(), data, data + size);
    fuzz::WriteFile(path, bytes.data(), bytes.size());
    fuzz::Guard([&] {
      RawStreamSource::Options o;
      o.layout = layout;
      RawStreamSource source(path, o);
      for (int64_t i = 0; i < *source.FrameCount(); ++i) source.Read(i);
    });
  }
  return 0;
}
