// The force datagrams on the loopback interface, byte for byte against the
// layout scenarios/README.md documents, over IPv4 and IPv6.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

#include <gtest/gtest.h>

#include "core/error.h"
#include "haptics/driver.h"
#include "haptics/sinks.h"

namespace depthgrasp::haptics {
namespace {

// A UDP socket bound to the loopback address of `family` on a free port.
class Receiver {
 public:
  explicit Receiver(int family) {
    fd_ = socket(family, SOCK_DGRAM, 0);
    sockaddr_storage a{};
    socklen_t len = 0;
    if (family == AF_INET) {
      auto* v4 = reinterpret_cast<sockaddr_in*>(&a);
      v4->sin_family = AF_INET;
      v4->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      len = sizeof *v4;
    } else {
      auto* v6 = reinterpret_cast<sockaddr_in6*>(&a);
      v6->sin6_family = AF_INET6;
      v6->sin6_addr = in6addr_loopback;
      len = sizeof *v6;
    }
    ok_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&a), len) == 0 &&
          getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0;
    if (ok_)
      port_ = ntohs(family == AF_INET ? reinterpret_cast<sockaddr_in*>(&a)->sin_port
                                      : reinterpret_cast<sockaddr_in6*>(&a)->sin6_port);
  }
  ~Receiver() {
    if (fd_ >= 0) close(fd_);
  }
  bool ok() const { return ok_; }
  int port() const { return port_; }
  // One datagram's bytes (empty after 2 s without one).
  std::vector<uint8_t> Receive() {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 2000) <= 0) return {};
    std::vector<uint8_t> buf(256);
    const ssize_t n = recv(fd_, buf.data(), buf.size(), 0);
    buf.resize(n > 0 ? static_cast<size_t>(n) : 0);
    return buf;
  }

 private:
  int fd_ = -1, port_ = 0;
  bool ok_ = false;
};

uint32_t U32(const std::vector<uint8_t>& b, size_t at) {
  return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 |
         uint32_t(b[at + 3]) << 24;
}
float F32(const std::vector<uint8_t>& b, size_t at) {
  const uint32_t u = U32(b, at);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
double F64(const std::vector<uint8_t>& b, size_t at) {
  const uint64_t u = uint64_t(U32(b, at)) | uint64_t(U32(b, at + 4)) << 32;
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}

ForceSample Sample() {
  ForceSample s;
  s.step = 123456;
  s.t_s = 1.25;
  s.fingers[0].force_n = {0.5, -1.0, 2.0};
  s.fingers[0].normal_n = 2.25, s.fingers[0].tangent1_n = -0.125, s.fingers[0].tangent2_n = 0.0625;
  s.fingers[0].contact = true;
  s.fingers[1].force_n = {-3.0, 0.25, 0};
  s.fingers[1].normal_n = 3.0, s.fingers[1].tangent1_n = 0.5, s.fingers[1].tangent2_n = -0.75;
  s.fingers[1].contact = false;
  return s;
}

void ExpectDocumentedLayout(const std::vector<uint8_t>& b) {
  ASSERT_EQ(b.size(), 72u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "DGF1");  // magic 0x31464744, little-endian
  EXPECT_EQ(U32(b, 4), 123456u);
  EXPECT_EQ(F64(b, 8), 1.25);
  const float thumb[6] = {0.5f, -1.0f, 2.0f, 2.25f, -0.125f, 0.0625f};
  const float index[6] = {-3.0f, 0.25f, 0.0f, 3.0f, 0.5f, -0.75f};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(F32(b, 16 + 4 * static_cast<size_t>(k)), thumb[k]) << k;
    EXPECT_EQ(F32(b, 40 + 4 * static_cast<size_t>(k)), index[k]) << k;
  }
  EXPECT_EQ(b[64], 1);  // thumb in contact, index not
  for (size_t k = 65; k < 72; ++k) EXPECT_EQ(b[k], 0) << k;
}

TEST(Udp, DatagramsArriveInTheDocumentedLayoutOverIpv4AndIpv6) {
  Receiver v4(AF_INET);
  ASSERT_TRUE(v4.ok());
  auto sink = MakeUdpSink("127.0.0.1:" + std::to_string(v4.port()));
  sink->Write(Sample());
  ExpectDocumentedLayout(v4.Receive());
  EXPECT_EQ(sink->sent(), 1);

  Receiver v6(AF_INET6);
  if (!v6.ok()) GTEST_SKIP() << "no IPv6 loopback here";
  auto sink6 = MakeUdpSink("[::1]:" + std::to_string(v6.port()));
  sink6->Write(Sample());
  ExpectDocumentedLayout(v6.Receive());
}

TEST(Udp, AddressesAreParsedStrictly) {
  EXPECT_EQ(ParseUdpAddress("127.0.0.1:9999").port, 9999);
  EXPECT_EQ(ParseUdpAddress("localhost:1").host, "localhost");
  EXPECT_EQ(ParseUdpAddress("[::1]:65535").host, "::1");
  for (const char* bad :
       {"host:80x", "host:", ":80", "host", "1.2.3.4:0", "1.2.3.4:65536", "1.2.3.4:-1",
        "1.2.3.4: 80", "::1:9999", "[::1]9999", "[::1", "[nope]:80", "1.2.3.4:123456"}) {
    try {
      ParseUdpAddress(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace depthgrasp::haptics
