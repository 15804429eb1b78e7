#include "haptics/sinks.h"

#include <arpa/inet.h>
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

UdpForceSink::UdpForceSink(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (port <= 0 || port > 65535 || inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw UsageError("udp = " + host + ":" + std::to_string(port) +
                     ": expected an IPv4 address and a port 1..65535");
  fd_ = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) throw IoError("cannot open a UDP socket");
  if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw IoError("cannot address UDP " + host);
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
