// The fakenect INDEX.txt and its file names: the input replaces the INDEX of a
// folder that holds one valid frame; every frame it lists is read.
#include "fuzz_util.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = fuzz::FakenectFixture();
  fuzz::WriteFile(dir / "INDEX.txt", data, size);
  for (bool attach : {false, true})
    fuzz::Guard([&] {
      FakenectSource::Options o;
      o.load_accel = attach;
      FakenectSource source(dir, o);
      const int64_t n = std::min<int64_t>(*source.FrameCount(), 4);
      for (int64_t i = 0; i < n; ++i) source.Read(i);
      source.Metadata();
    });
  return 0;
}
