// Force sinks: CSV files (always) and UDP datagrams for a fingertip device driver.
//
// UDP datagram, one per haptic step, little-endian, 72 bytes:
//   uint32 magic 0x31464744 ("DGF1"), uint32 step, double t_s,
//   per finger (thumb, then index): float fx, fy, fz (N, camera frame),
//   float normal, tangent1, tangent2 (N, pad frame), then uint8 contact flags
//   (bit 0 thumb, bit 1 index) and 7 pad bytes.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include "haptics/simulation.h"

namespace depthgrasp::haptics {

// object.csv (every `decimation`-th step), forces.csv (same), timing.csv (every step).
class CsvForceSink : public ForceSink {
 public:
  CsvForceSink(const std::string& folder, int decimation);
  void Write(const ForceSample& s) override;
  void Close() override;

 private:
  std::ofstream object_, forces_, timing_;
  int decimation_;
  std::string folder_;
};

#pragma pack(push, 1)
struct ForceDatagram {
  uint32_t magic = 0x31464744;
  uint32_t step = 0;
  double t_s = 0;
  float finger[2][6] = {};
  uint8_t contact = 0;
  uint8_t pad[7] = {};
};
#pragma pack(pop)
static_assert(sizeof(ForceDatagram) == 72, "datagram layout");

ForceDatagram MakeDatagram(const ForceSample& s);

// A --udp address: HOST:PORT with an IPv4 address or a host name, or
// [IPv6]:PORT; the port 1..65535 in decimal digits only.
struct UdpAddress {
  std::string host;
  int port = 0;
};
// Throws UsageError naming the text and what was expected.
UdpAddress ParseUdpAddress(const std::string& text);

// Sends a ForceDatagram per step to an address (IPv4 or IPv6). Throws
// UsageError for an address that does not resolve.
class UdpForceSink : public ForceSink {
 public:
  explicit UdpForceSink(const UdpAddress& address);
  ~UdpForceSink() override;
  void Write(const ForceSample& s) override;
  void Close() override;
  int64_t sent() const { return sent_; }

 private:
  int fd_ = -1;
  int64_t sent_ = 0;
};

}  // namespace depthgrasp::haptics
