#include "pipeline/simulate.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/check.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/output.h"
#include "io/open_recording.h"
#include "tracking/kalman.h"
#include "tracking/session.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool SimulateOptions::Check(std::string* error) const {
  return OptionCheck("simulate", error)
      .That(track.empty() != groundtruth.empty(), "track", track.string(),
            "give one of track or groundtruth")
      .Required("scenario", scenario.string())
      .Required("output", output.string())
      .Ge("decimation", decimation, 1)
      .ok();
}

nlohmann::json SimulateOptions::ToJson() const {
  return {{"track", track.string()},
          {"groundtruth", groundtruth.string()},
          {"scenario", scenario.string()},
          {"output", output.string()},
          {"decimation", decimation},
          {"udp", udp},
          {"stiffness_override_n_per_m", stiffness_n_per_m},
          {"friction_override", friction}};
}

namespace {

// One row of the input: the fingertips' filter state and when the driver takes it up.
struct Sample {
  double take_up_s;  // simulation time
  std::optional<PointState> thumb, index;
  std::optional<cv::Vec3d> object;  // the scripted object (ground truth only)
};

struct Input {
  std::vector<Sample> samples;
  std::optional<AccelSample> accelerometer;  // sets gravity
  std::string accelerometer_origin;
};

std::optional<PointState> TrackState(const CsvTable& t, size_t row, const std::string& name,
                                     double t_s) {
  const auto p = t.Point3(row, name);
  if (!p) return std::nullopt;
  const cv::Vec3d v(t.Number(row, t.Column(name + "_vx")), t.Number(row, t.Column(name + "_vy")),
                    t.Number(row, t.Column(name + "_vz")));
  if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw DataError({t.path(), static_cast<int64_t>(row)},
                    name + ": a filtered position without its velocity");
  return PointState{t_s, *p, v};
}

// The track's own filter state, row by row. A live run's rows carry haptic_s,
// the simulation time at which its haptic loop took each up; a replay takes
// them up at the same steps. Rows of an offline run are taken up at their time.
Input ReadTrack(const fs::path& dir) {
  const CsvTable t = CsvTable::Read(dir / "track.csv");
  for (const char* c : {"t_s", "thumb_tip_vx", "index_tip_vx", "haptic_s"})
    if (!t.Has(c))
      throw DataError({t.path()},
                      std::string("no column ") + c +
                          " (written by an older depthgrasp or not by the hand tracker)");
  const int t_col = t.Column("t_s"), haptic_col = t.Column("haptic_s");
  bool live = false;
  for (size_t r = 0; r < t.rows() && !live; ++r) live = std::isfinite(t.Number(r, haptic_col));
  Input in;
  std::optional<double> t0;
  for (size_t r = 0; r < t.rows(); ++r) {
    const double haptic_s = t.Number(r, haptic_col);
    if (live && !std::isfinite(haptic_s)) continue;  // before the haptic loop started
    const double t_s = t.Number(r, t_col);
    if (!t0) t0 = t_s;
    const double t_sim = t_s - *t0;
    in.samples.push_back({live ? haptic_s : t_sim, TrackState(t, r, "thumb_tip", t_sim),
                          TrackState(t, r, "index_tip", t_sim), std::nullopt});
  }
  std::ifstream summary(dir / "summary.json");
  if (summary) {
    const auto j = nlohmann::json::parse(summary, nullptr, false);
    if (j.is_object() && j.contains("summary")) {
      const nlohmann::json& s = j["summary"];
      in.accelerometer = TrackSummary::AccelerometerFromJson(
          s.contains("track") ? s["track"] : s);  // live nests it
      in.accelerometer_origin = (dir / "summary.json").string();
    }
  }
  return in;
}

// The ground truth through the tracker's filter (with a small measurement
// noise: the truth is exact), on the device clock as the tracker runs.
Input ReadGroundTruth(const fs::path& path) {
  const CsvTable g = CsvTable::Read(path);
  KalmanOptions ko;
  ko.measurement_sigma_m = 0.001;
  ko.accel_noise = 0.5;
  ko.SteadyModelOnly();  // and the known noise: the truth is exact
  ko.adaptive_noise = false;
  KalmanSmoother filter(ko);
  FrameClock clock;
  Input in;
  const std::vector<std::string> names = {"thumb_tip", "index_tip"};
  for (size_t r = 0; r < g.rows(); ++r) {
    RawFrame f;
    f.device_ts = static_cast<uint32_t>(g.Integer(r, g.Column("device_ts"), 0, UINT32_MAX));
    f.host_s = g.Number(r, g.Column("host_s"));
    const double t_s = clock.Seconds(f);
    std::map<std::string, cv::Vec3d> z;
    for (const auto& n : names)
      if (const auto p = g.Point3(r, n)) z[n] = *p;
    const auto states = filter.Update(t_s, z, names);
    auto state = [&](const std::string& name) -> std::optional<PointState> {
      const auto it = states.find(name);
      if (it == states.end()) return std::nullopt;
      return it->second;
    };
    in.samples.push_back({t_s, state("thumb_tip"), state("index_tip"), g.Point3(r, "object")});
  }
  // Gravity from the recording beside the ground truth, as `track` would find it.
  const fs::path recording = path.parent_path();
  if (fs::exists(recording / "INDEX.txt")) {
    try {
      auto src = OpenRecording(recording);
      RawFrame f;
      for (int i = 0; i < kGravityFrames && src->Next(&f); ++i)
        if (f.accel) {
          in.accelerometer = f.accel;
          in.accelerometer_origin = recording.string();
          break;
        }
    } catch (const DataError&) {
      // A recording that cannot be read gives no gravity: the scenario's stands.
    }
  }
  return in;
}

// The scripted object at simulation time t: linear between the samples around it.
std::optional<cv::Vec3d> ObjectAt(const std::vector<Sample>& samples, size_t next, double t) {
  if (next == 0 || !samples[next - 1].object) return std::nullopt;
  const Sample& a = samples[next - 1];
  if (next >= samples.size() || !samples[next].object) return a.object;
  const double span = samples[next].take_up_s - a.take_up_s;
  const double w = span > 0 ? (t - a.take_up_s) / span : 0.0;
  return *a.object + w * (*samples[next].object - *a.object);
}

}  // namespace

haptics::GraspSummary RunSimulate(const SimulateOptions& o) {
  CommandOutput out("simulate", o);
  haptics::SimulationOptions sim = haptics::ReadScenario(o.scenario.string());
  if (o.stiffness_n_per_m > 0) sim.stiffness_n_per_m = o.stiffness_n_per_m;
  if (o.friction >= 0) sim.friction = o.friction;

  const Input in = o.track.empty() ? ReadGroundTruth(o.groundtruth) : ReadTrack(o.track);
  const std::vector<Sample>& samples = in.samples;
  if (samples.size() < 2)
    throw DataError({(o.track.empty() ? o.groundtruth : o.track / "track.csv").string()},
                    "fewer than 2 frames");
  std::string gravity_source = haptics::SetGravityFromAccelerometer(in.accelerometer, &sim);
  if (gravity_source == "accelerometer") gravity_source += " of " + in.accelerometer_origin;

  haptics::HapticDriver driver(sim, {out.dir(), o.decimation, o.udp});
  const double t_end = samples.back().take_up_s;
  size_t next = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  while (driver.time_s() < t_end - 1e-9) {
    const double t = driver.time_s();
    for (; next < samples.size() && samples[next].take_up_s <= t + 1e-9; ++next)
      driver.Measure(samples[next].thumb, samples[next].index);
    if (driver.summary().steps % 1000 == 0) ThrowIfInterrupted();
    driver.Step(ObjectAt(samples, next, t));
  }
  haptics::GraspSummary summary = driver.Finish();
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary.gravity_source = gravity_source;
  out.Commit({{"simulation", sim.ToJson()}, {"summary", summary.ToJson()}});
  return summary;
}

}  // namespace depthgrasp
