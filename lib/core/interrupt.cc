#include "core/interrupt.h"

#include <atomic>
#include <csignal>

#include "core/error.h"

namespace depthgrasp {
namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void OnSignal(int) { g_interrupted.store(true); }
}  // namespace

void InstallInterruptHandlers() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

bool InterruptRequested() { return g_interrupted.load(std::memory_order_relaxed); }

void ThrowIfInterrupted() {
  if (InterruptRequested()) throw Interrupted();
}

void ClearInterruptRequest() { g_interrupted.store(false); }

void RequestInterruptForTesting(bool value) { g_interrupted.store(value); }

}  // namespace depthgrasp
