// The force datagram's encoder against its documented layout (any sample,
// NaN and infinities included), and the --udp address parser.
#include <cstring>

#include "fuzz_util.h"
#include "haptics/sinks.h"

using namespace depthgrasp;

namespace {

template <class T>
T Take(const uint8_t*& p, const uint8_t* end) {
  T v{};
  const size_t n = std::min<size_t>(sizeof v, static_cast<size_t>(end - p));
  std::memcpy(&v, p, n);
  p += n;
  return v;
}

bool SameBits(float a, float b) { return std::memcmp(&a, &b, 4) == 0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint8_t *p = data, *end = data + size;
  haptics::ForceSample s;
  s.step = Take<int64_t>(p, end);
  s.t_s = Take<double>(p, end);
  for (auto& f : s.fingers) {
    for (int k = 0; k < 3; ++k) f.force_n[k] = Take<double>(p, end);
    f.normal_n = Take<double>(p, end);
    f.tangent1_n = Take<double>(p, end);
    f.tangent2_n = Take<double>(p, end);
    f.contact = Take<uint8_t>(p, end) & 1;
  }
  const haptics::ForceDatagram d = haptics::MakeDatagram(s);
  uint8_t b[72];
  std::memcpy(b, &d, 72);
  auto u32 = [&](size_t at) {
    return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 |
           uint32_t(b[at + 3]) << 24;
  };
  auto f32 = [&](size_t at) {
    const uint32_t u = u32(at);
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  };
  if (u32(0) != 0x31464744u || u32(4) != static_cast<uint32_t>(s.step)) __builtin_trap();
  double t;
  const uint64_t tu = uint64_t(u32(8)) | uint64_t(u32(12)) << 32;
  std::memcpy(&t, &tu, 8);
  if (std::memcmp(&t, &s.t_s, 8) != 0) __builtin_trap();
  for (size_t f = 0; f < 2; ++f) {
    const auto& g = s.fingers[f];
    const double want[6] = {g.force_n[0], g.force_n[1], g.force_n[2],
                            g.normal_n,   g.tangent1_n, g.tangent2_n};
    for (size_t k = 0; k < 6; ++k)
      if (!SameBits(f32(16 + 24 * f + 4 * k), static_cast<float>(want[k]))) __builtin_trap();
    if (((b[64] >> f) & 1) != (g.contact ? 1 : 0)) __builtin_trap();
  }
  if (b[64] > 3) __builtin_trap();
  for (size_t k = 65; k < 72; ++k)
    if (b[k] != 0) __builtin_trap();
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::Guard([&] { haptics::ParseUdpAddress(text); });
  return 0;
}
