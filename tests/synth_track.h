// A synthetic recording rendered and tracked with the defaults, for tests that
// score or drive something from a track.
#pragma once

#include <filesystem>

#include "pipeline/track.h"
#include "synth/recording.h"

namespace depthgrasp::test {

// Renders `s` (its output set to dir/rec) and tracks it into dir/track;
// returns the track's options (input, calibration, output).
inline TrackOptions SynthAndTrack(synth::SynthOptions s, const std::filesystem::path& dir) {
  s.output = dir / "rec";
  synth::RunSynth(s);
  TrackOptions t;
  t.input = s.output;
  t.calibration = (s.output / "calibration.yaml").string();
  t.output = dir / "track";
  RunTrack(t);
  return t;
}

}  // namespace depthgrasp::test
