// The depth model's quantisation, for tests that bound a depth error by it.
#pragma once

#include <cmath>
#include <cstdint>

#include "camera/depth_model.h"
#include "core/frame.h"

namespace depthgrasp::test {

// The z step of one raw code at depth z through `table`: half the span of the
// codes either side of z's. NaN where those codes are not valid.
inline double QuantisationStep(const DepthTable& table, double z_m) {
  const uint16_t code = table.MetresToRaw(z_m);
  if (code == kRawNoDepth || code + 1 > table.last_valid() || code - 1 < table.first_valid())
    return NAN;
  return 0.5 * (table[static_cast<uint16_t>(code + 1)] - table[static_cast<uint16_t>(code - 1)]);
}

}  // namespace depthgrasp::test
