// A serial link to a device (an Arduino over USB, a LEGO NXT over Bluetooth
// RFCOMM, or a pseudo-terminal in tests): raw 8N1 through termios, written
// without ever blocking the caller. A packet that cannot be taken now is
// dropped and counted; a link that is gone is an IoError naming the device.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace depthgrasp {

class SerialPort {
 public:
  // Opens `device` raw at `baud` (1200-230400). Throws IoError naming the
  // device and the reason, UsageError for an unsupported baud rate.
  SerialPort(const std::string& device, int baud);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Queues a whole packet, or drops it (returns false) while an earlier one is
  // still only partly written. Throws IoError when the link is lost.
  bool Write(const std::vector<uint8_t>& packet);
  // Waits up to `timeout_s` for what is queued to leave; false if it did not.
  bool Drain(double timeout_s);
  int64_t sent() const { return sent_; }
  int64_t dropped() const { return dropped_; }
  const std::string& device() const { return device_; }

 private:
  void Flush();
  std::string device_;
  int fd_ = -1;
  std::vector<uint8_t> pending_;
  int64_t sent_ = 0, dropped_ = 0;
};

}  // namespace depthgrasp
