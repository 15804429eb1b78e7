// Calibration YAML (cv::FileStorage; ours or RGBDemo's), and the models and
// per-pixel corrections it builds.
#include "camera/calibration.h"
#include "camera/depth_model.h"
#include "fuzz_util.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::Scratch() / "calibration.yaml";
  fuzz::WriteFile(path, data, size);
  fuzz::Guard([&] {
    const Calibration c = ReadCalibration(path);
    if (c.depth_model) {
      const DepthTable table = MakeDepthTable(c);
      (void)table.At(0, 0, 700);
    }
    c.depth_camera.Project({0.1, 0.2, 1.0});
  });
  return 0;
}
