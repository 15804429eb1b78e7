// PGM depth frames (16-bit, either byte order) and PPM RGB frames.
#include "fuzz_util.h"
#include "io/pnm.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  fuzz::Guard([&] { ParseDepthPgm(bytes, "fuzz.pgm", ByteOrderMode::kAuto, 3); });
  fuzz::Guard([&] { ParseDepthPgm(bytes, "fuzz.pgm", ByteOrderMode::kLittle, 3, false); });
  fuzz::Guard([&] { ParseDepthPgm(bytes, "fuzz.pgm", ByteOrderMode::kBig, 3, false); });
  const auto ppm = fuzz::Scratch() / "r.ppm";
  fuzz::WriteFile(ppm, data, size);
  fuzz::Guard([&] { ReadPpm(ppm, 3); });
  return 0;
}
