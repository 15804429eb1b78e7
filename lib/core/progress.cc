#include "core/progress.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace depthgrasp {

bool Progress::TerminalWanted() {
  const char* ci = std::getenv("CI");
  if (ci != nullptr && *ci != '\0') return false;
  return isatty(STDERR_FILENO) == 1;
}

Progress::Progress(std::string label, int64_t total)
    : label_(std::move(label)), total_(total), enabled_(TerminalWanted()) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { Finish(); }

void Progress::Advance(int64_t n) {
  done_.fetch_add(n);
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  Draw(false);
}

void Progress::Finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(true);
}

void Progress::Draw(bool final_line) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int64_t done = done_.load();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  char line[256];
  if (total_ > 0) {
    const double left = rate > 0 ? (total_ - done) / rate : 0.0;
    std::snprintf(line, sizeof line, "\r%s: %lld/%lld frames, %.1f frames/s, %.0f s left   ",
                  label_.c_str(), static_cast<long long>(done), static_cast<long long>(total_),
                  rate, left);
  } else {
    std::snprintf(line, sizeof line, "\r%s: %lld frames, %.1f frames/s   ", label_.c_str(),
                  static_cast<long long>(done), rate);
  }
  std::fputs(line, stderr);
  if (final_line) std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace depthgrasp
