// ParallelFor over [0, n) on up to `jobs` threads; the first exception thrown by
// any task stops the others from starting new work and is rethrown to the caller.
#pragma once

#include <cstdint>
#include <functional>

namespace depthgrasp {

void ParallelFor(int64_t n, int jobs, const std::function<void(int64_t)>& task);

// Threads to use for jobs <= 0 ("all cores").
int ResolveJobs(int jobs);

}  // namespace depthgrasp
