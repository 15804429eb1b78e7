// A synthetic recording rendered and tracked with the defaults, for tests that
// score or drive something from a track.
#pragma once

#include <filesystem>

#include "pipeline/track.h"
#include "synth/recording.h"

namespace depthgrasp::test {

// Renders `s` (its output set to dir/rec) and tracks it into dir/track with
// `tracker`; returns the track's options (input, calibration, output) and,
// given `summary`, the run's summary.
inline TrackOptions SynthAndTrack(synth::SynthOptions s, const std::filesystem::path& dir,
                                  const TrackerOptions& tracker = {},
                                  TrackSummary* summary = nullptr) {
  s.output = dir / "rec";
  synth::RunSynth(s);
  TrackOptions t;
  t.input = s.output;
  t.calibration = (s.output / "calibration.yaml").string();
  t.output = dir / "track";
  t.tracker = tracker;
  const TrackSummary r = RunTrack(t);
  if (summary) *summary = r;
  return t;
}

}  // namespace depthgrasp::test
