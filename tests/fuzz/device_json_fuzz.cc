// device.json beside a fakenect recording, and libfreenect's depth model from it.
#include "camera/depth_model.h"
#include "fuzz_util.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = fuzz::FakenectFixture();
  fuzz::WriteFile(dir / "device.json", data, size);
  fuzz::Guard([&] {
    FakenectSource source(dir);
    source.Metadata();
    if (source.device_json()) {
      const FreenectDepthModel m =
          FreenectDepthModel::FromDeviceJson(*source.device_json(), (dir / "device.json").string());
      const DepthTable table(m);
      (void)table;
    }
  });
  return 0;
}
