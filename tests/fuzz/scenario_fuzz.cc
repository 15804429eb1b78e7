// Grasp scenario JSON.
#include "fuzz_util.h"
#include "haptics/simulation.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::Scratch() / "scenario.json";
  fuzz::WriteFile(path, data, size);
  fuzz::Guard([&] { haptics::ReadScenario(path.string()); });
  return 0;
}
