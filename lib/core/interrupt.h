// Cooperative Ctrl-C: long loops poll InterruptRequested() and stop cleanly, so
// staged outputs are removed instead of left half-written.
#pragma once

namespace depthgrasp {

// Installs SIGINT/SIGTERM handlers that only set a flag. Idempotent.
void InstallInterruptHandlers();
bool InterruptRequested();
// Throws Interrupted if a signal arrived.
void ThrowIfInterrupted();
// Forgets a signal that arrived (a library caller that handled it).
void ClearInterruptRequest();
// For tests.
void RequestInterruptForTesting(bool value);

}  // namespace depthgrasp
