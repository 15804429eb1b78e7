// Folders of 16-bit PNG depth images: the input is the folder's one image,
// decoded through OpenCV.
#include "fuzz_util.h"
#include "io/png_source.h"

using namespace depthgrasp;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto dir = fuzz::Scratch() / "png";
  std::filesystem::create_directories(dir);
  fuzz::WriteFile(dir / "0000.png", data, size);
  fuzz::Guard([&] {
    PngDepthSource source(dir, {});
    source.Read(0);
  });
  return 0;
}
