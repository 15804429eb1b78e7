// The accelerometer dump (a-*.dump, a 12-byte freenect_raw_tilt_state).
#include "fuzz_util.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::Scratch() / "a-1.000000-2002155.dump";
  fuzz::WriteFile(path, data, size);
  fuzz::Guard([&] { ReadAccelDump(path, 0); });
  return 0;
}
