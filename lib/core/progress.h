// Progress line for long batch work: frames done, rate and time left, redrawn in
// place on a terminal; silent when stderr is not a terminal or CI is set.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace depthgrasp {

class Progress {
 public:
  // total may be 0 when unknown.
  Progress(std::string label, int64_t total);
  ~Progress();
  // Thread-safe; call once per finished unit.
  void Advance(int64_t n = 1);
  void Finish();
  // True when progress lines should be drawn on this process's stderr.
  static bool TerminalWanted();

 private:
  void Draw(bool final_line);
  std::string label_;
  int64_t total_;
  std::atomic<int64_t> done_{0};
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace depthgrasp
