// `depthgrasp synth`: seeded synthetic recordings with ground truth. Sequences
// are written as fakenect folders with groundtruth.csv, the calibration used
// (calibration.yaml) and synth.json; "chessboard" writes a calibration capture
// set (NNNN-ir.png, NNNN-d.pgm, NNNN-c1.png) with truth.yaml.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "synth/chessboard.h"
#include "synth/sensor.h"
#include "synth/sequences.h"

namespace depthgrasp::synth {

struct SynthOptions {
  std::string scene = "planes";  // a SequenceNames() entry or "chessboard"
  uint64_t seed = 1;             // same seed -> byte-identical output
  double hand_scale = 0;       // the hand's size, 0.6-1.5 times the default's (0 = the scene's own)
  uint64_t random_hand = 0;    // > 0: a seeded random hand (RandomHand) in place of the default
  std::string hand = "right";  // "right" or "left"
  std::string palm = "toward";  // "toward": as the scene holds it; "away": the back first
  // Write every image mirrored left to right, and the truth with it, as
  // OpenNI writes by default.
  bool mirror = false;
  int64_t frames = 0;  // depth frames (chessboard: views); 0 = the script's own length
  int64_t take = 0;    // write only the first `take` of those frames, at the same timing (0 = all)
  std::string calibration =
      "preset:kinect-synth";     // calibration YAML or preset:NAME to render through
  std::filesystem::path output;  // folder to create
  bool overwrite = false;        // replace an existing output
  bool rgb = false;              // also write RGB frames (sequences)
  int jobs = 0;                  // rendering threads, 0 = all cores
  SensorOptions sensor;          // the sensor model
  ChessboardOptions board;       // chessboard capture sets
  // "herrera:CODES": render through a disparity distortion of Herrera's shape
  // (strongest at the corners, CODES there at raw code 700, decaying with
  // distance); written into the output's calibration.yaml as the truth.
  std::string disparity_distortion;

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct SynthSummary {
  std::string scene;
  int64_t frames = 0;
  double seconds = 0.0;
  double invalid_pixel_share = 0.0;
  std::string BriefReport() const;
};

// One groundtruth.csv row's fields for a rendered frame (see datasets/README.md).
std::string GroundTruthHeader(bool with_object);
std::string GroundTruthRow(int64_t frame, uint32_t device_ts, double host_s, const SequenceFrame& f,
                           const DepthRender& render, const Calibration& calibration,
                           bool with_object);
// pen-truth.csv (scenes with a pen): frame, device_ts, stroke (-1 while the
// pen travels, empty without a hand), the pen point and its pixel.
std::string PenTruthHeader();
std::string PenTruthRow(int64_t frame, uint32_t device_ts, const SequenceFrame& f,
                        const Calibration& calibration);
// Whether a hand point is visible in the rendered frame (not occluded, not shadowed).
bool PointVisible(const std::string& name, const HandModel& hand, const Scene& scene,
                  const DepthRender& render, const PinholeCamera& camera);

// The hand a scene is played with, from the options.
HandChoice HandChoiceOf(const SynthOptions& options);

// `frame` and its rendering mirrored left to right in `camera`'s image (u ->
// width - 1 - u): the images flipped, every truth point moved to where it
// would be seen in the flipped image, at the same depth.
void MirrorFrame(const PinholeCamera& camera, SequenceFrame* frame, DepthRender* render,
                 cv::Mat3b* rgb);

// The distortion of a --disparity-distortion spec; throws UsageError.
DisparityDistortion ParseDistortionSpec(const std::string& spec, const PinholeCamera& depth);

// Throws UsageError for bad options or an occupied output, Interrupted on Ctrl-C.
SynthSummary RunSynth(const SynthOptions& options);

}  // namespace depthgrasp::synth
