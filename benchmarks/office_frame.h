// The raw frame the benchmarks convert: frame 0 of the shared
// fakenect-office-planes recording, or where that is absent the synthetic
// planes scene through the paper's calibration.
#pragma once

#include <filesystem>
#include <string>

#include "camera/calibration.h"
#include "io/fakenect.h"
#include "synth/recording.h"

namespace depthgrasp::bench {

// The frame, and in *source where it came from.
inline cv::Mat1w OfficeFrame(const Calibration& calib, std::string* source) {
  const std::filesystem::path rec = std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / ".." / "shared" /
                                    "datasets" / "fakenect-office-planes";
  if (std::filesystem::exists(rec)) {
    *source = "fakenect-office-planes frame 0";
    return FakenectSource(rec).Read(0).depth;
  }
  *source = "synthetic planes scene";
  const synth::KinectSensor sensor(calib, {});
  return sensor.RenderDepth(synth::MakeSequence("planes")->Frame(0, 1).scene, 1).raw;
}

}  // namespace depthgrasp::bench
