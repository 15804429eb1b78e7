#include "haptics/sinks.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "core/error.h"

namespace depthgrasp::haptics {

CsvForceSink::CsvForceSink(const std::string& folder, int decimation)
    : decimation_(std::max(1, decimation)), folder_(folder) {
  object_.open(folder + "/object.csv");
  forces_.open(folder + "/forces.csv");
  timing_.open(folder + "/timing.csv");
  if (!object_ || !forces_ || !timing_)
    throw IoError(folder + ": cannot create the simulation CSV files");
  object_ << "t_s,x_m,y_m,z_m,qw,qx,qy,qz\n";
  forces_ << "t_s";
  for (const char* f : {"thumb", "index"})
    forces_ << "," << f << "_fx_n," << f << "_fy_n," << f << "_fz_n," << f << "_normal_n," << f
            << "_tangent1_n," << f << "_tangent2_n," << f << "_contact";
  forces_ << "\n";
  timing_ << "step,t_s,compute_us\n";
}

void CsvForceSink::Write(const ForceSample& s) {
  char buf[512];
  timing_ << s.step << "," << s.t_s << "," << s.compute_us << "\n";
  if (s.step % static_cast<uint64_t>(decimation_) != 0) return;
  std::snprintf(buf, sizeof buf, "%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", s.t_s, s.cube_m[0],
                s.cube_m[1], s.cube_m[2], s.cube_q[0], s.cube_q[1], s.cube_q[2], s.cube_q[3]);
  object_ << buf;
  std::snprintf(buf, sizeof buf, "%.4f", s.t_s);
  forces_ << buf;
  for (const FingerSample& f : s.fingers) {
    std::snprintf(buf, sizeof buf, ",%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d", f.force_n[0], f.force_n[1],
                  f.force_n[2], f.normal_n, f.tangent1_n, f.tangent2_n, f.contact ? 1 : 0);
    forces_ << buf;
  }
  forces_ << "\n";
}

void CsvForceSink::Close() {
  object_.close();
  forces_.close();
  timing_.close();
  if (!object_ || !forces_ || !timing_)
    throw IoError(folder_ + ": writing the simulation CSV files failed");
}

ForceDatagram MakeDatagram(const ForceSample& s) {
  ForceDatagram d;
  d.step = static_cast<uint32_t>(s.step);
  d.t_s = s.t_s;
  for (int f = 0; f < 2; ++f) {
    const FingerSample& x = s.fingers[static_cast<size_t>(f)];
    for (int k = 0; k < 3; ++k) d.finger[f][k] = static_cast<float>(x.force_n[k]);
    d.finger[f][3] = static_cast<float>(x.normal_n);
    d.finger[f][4] = static_cast<float>(x.tangent1_n);
    d.finger[f][5] = static_cast<float>(x.tangent2_n);
    if (x.contact) d.contact |= static_cast<uint8_t>(1u << f);
  }
  return d;
}

UdpAddress ParseUdpAddress(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return UsageError("udp = '" + text + "': " + why +
                      " (expected HOST:PORT or [IPv6]:PORT, port 1..65535)");
  };
  UdpAddress a;
  size_t port_at = 0;
  if (!text.empty() && text[0] == '[') {
    const size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      throw bad("an IPv6 address in brackets must be followed by :PORT");
    a.host = text.substr(1, close - 1);
    in6_addr probe{};
    if (inet_pton(AF_INET6, a.host.c_str(), &probe) != 1) throw bad("not an IPv6 address");
    port_at = close + 2;
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string::npos) throw bad("no port");
    a.host = text.substr(0, colon);
    if (a.host.find(':') != std::string::npos) throw bad("an IPv6 address needs brackets");
    port_at = colon + 1;
  }
  if (a.host.empty()) throw bad("no host");
  const std::string port = text.substr(port_at);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    throw bad("the port must be decimal digits");
  a.port = std::stoi(port);
  if (a.port < 1 || a.port > 65535) throw bad("port out of range");
  return a;
}

UdpForceSink::UdpForceSink(const UdpAddress& address) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(address.port);
  if (const int e = getaddrinfo(address.host.c_str(), port.c_str(), &hints, &found); e != 0)
    throw UsageError("udp = '" + address.host + ":" + port + "': " + gai_strerror(e));
  for (addrinfo* p = found; p && fd_ < 0; p = p->ai_next) {
    fd_ = socket(p->ai_family, p->ai_socktype | SOCK_CLOEXEC, p->ai_protocol);
    if (fd_ >= 0 && connect(fd_, p->ai_addr, p->ai_addrlen) != 0) close(fd_), fd_ = -1;
  }
  freeaddrinfo(found);
  if (fd_ < 0)
    throw IoError("udp " + address.host + ":" + port +
                  ": cannot open a socket to it: " + std::strerror(errno));
}

UdpForceSink::~UdpForceSink() { Close(); }

void UdpForceSink::Write(const ForceSample& s) {
  const ForceDatagram d = MakeDatagram(s);
  // Nobody listening is not an error for a haptic stream: datagrams are dropped.
  if (send(fd_, &d, sizeof d, MSG_DONTWAIT) == static_cast<ssize_t>(sizeof d)) ++sent_;
}

void UdpForceSink::Close() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
}

}  // namespace depthgrasp::haptics
