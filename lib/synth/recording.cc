#include "synth/recording.h"

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "core/progress.h"
#include "core/version.h"
#include "io/fakenect.h"
#include "io/pgm_source.h"

namespace depthgrasp::synth {

bool SynthOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  bool known = false;
  for (const auto& n : SceneNames()) known |= n == scene;
  if (!known) return fail("scene = '" + scene + "': unknown (known: planes)");
  if (frames <= 0) return fail("frames = " + std::to_string(frames) + ": must be > 0");
  if (output.empty()) return fail("output: required");
  return true;
}

nlohmann::json SynthOptions::ToJson() const {
  // The output folder is left out: it is the folder itself, and copies must compare equal.
  return {{"scene", scene}, {"seed", seed}, {"frames", frames}, {"calibration", calibration}, {"noise", noise}};
}

std::string SynthSummary::BriefReport() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "synth: %lld frames in %.2f s", static_cast<long long>(frames), seconds);
  return buf;
}

std::vector<std::string> SceneNames() { return {"planes"}; }

Scene MakeScene(const std::string& name, int64_t index, int64_t frames) {
  DG_CHECK(name == "planes");
  Scene s;
  s.planes.push_back({{0, 0, 2.5}, {0, 0, -1}});     // back wall
  s.planes.push_back({{0, 0.6, 0}, {0, -1, 0}});     // floor, 0.6 m below the camera
  const double phase = frames > 1 ? static_cast<double>(index) / (frames - 1) : 0.0;
  s.boxes.push_back({{-0.4 + 0.8 * phase, 0.3, 1.2}, {0.15, 0.3, 0.15}});  // box standing on the floor
  s.spheres.push_back({{0.35, -0.1, 0.9}, 0.12});
  return s;
}

SynthSummary RunSynth(const SynthOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const auto start = std::chrono::steady_clock::now();
  const Calibration calib = LoadCalibration(options.calibration);
  StagedOutputDir out(options.output, options.overwrite);
  const BackProjector projector(calib.depth_camera);
  const DepthTable table(*calib.depth_model);

  FakenectWriter writer(out.staging());
  Progress progress("synth", options.frames);
  // A fixed epoch keeps file names, and so the output, identical for one seed.
  const double epoch_s = 1700000000.0;
  for (int64_t i = 0; i < options.frames; ++i) {
    ThrowIfInterrupted();
    RawFrame f;
    f.index = i;
    SynthesiseTimestamps(i, 30.0, &f);
    f.host_s += epoch_s;
    RenderOptions ro;
    ro.noise = options.noise;
    ro.seed = options.seed * 1000003ULL + static_cast<uint64_t>(i);
    f.depth = RenderRaw(MakeScene(options.scene, i, options.frames), projector, table, ro);
    AccelSample a;
    a.y = 819;  // level sensor: 1 g along +y
    a.host_s = f.host_s - 0.001;
    f.accel = a;
    writer.AddFrame(f);
    progress.Advance();
  }
  progress.Finish();
  writer.Close();
  WriteCalibration(out.staging() / "calibration.yaml", calib);
  SynthSummary summary;
  summary.frames = options.frames;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // No wall-clock fields: the same seed must give byte-identical folders.
  WriteJsonAtomic(out.staging() / "synth.json",
                  {{"tool", "depthgrasp synth"}, {"version", kVersion}, {"options", options.ToJson()},
                   {"frames", summary.frames}});
  out.Commit();
  return summary;
}

}  // namespace depthgrasp::synth
