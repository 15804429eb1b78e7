// The grasp simulation as the offline and the live loop drive it. The tracker's
// filter state (position and velocity of each fingertip at its frame's time)
// goes in at the tracker's rate; every haptic step extrapolates both
// fingertips to the simulation's time along that state, steps the simulation,
// writes the sample to the run's outputs and keeps the summary's figures.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/frame.h"
#include "core/point_state.h"
#include "haptics/simulation.h"
#include "haptics/sinks.h"

namespace depthgrasp::haptics {

// A fingertip as a filter knows it: where it was at `t_s` (simulation time)
// and how fast it moved, camera frame.

struct GraspSummary {
  double simulated_s = 0, wall_s = 0;
  uint64_t steps = 0;
  double max_force_n[2] = {0, 0};
  double grasp_s = 0;                 // time with both fingers in contact
  double carry_s = 0;                 // of which off the floor (from 0.1 s after lift-off)
  double max_lift_m = 0;              // highest rise of the cube above its start (against gravity)
  cv::Vec3d displacement_m{0, 0, 0};  // cube end - start
  // While carried: how far the cube moves relative to the fingertips' midpoint
  // (against its place there just after lift-off), and how far it is from the
  // ground truth's scripted object (ground-truth input only).
  std::optional<double> follow_error_max_m, object_error_max_m;
  std::string gravity_source;
  int64_t udp_sent = 0;
  std::string BriefReport() const;
  nlohmann::json ToJson() const;
};

// Where a run's samples go.
struct HapticOutputs {
  std::filesystem::path folder;  // object.csv, forces.csv, timing.csv; empty = no files
  int decimation = 10;           // object/forces rows every N-th step
  std::string udp;               // HOST:PORT for force datagrams; empty = none
};

// Not thread-safe: live mode serialises calls.
class HapticDriver {
 public:
  HapticDriver(const SimulationOptions& sim, const HapticOutputs& outputs);
  // The fingertips' filter state from a tracked frame; none for a finger the
  // tracker has no state for (it is then out of contact).
  void Measure(const std::optional<PointState>& thumb, const std::optional<PointState>& index);
  // One step; `truth_object` (offline, from a ground truth) scores the cube's place.
  const ForceSample& Step(const std::optional<cv::Vec3d>& truth_object = std::nullopt);
  double time_s() const { return simulation_.time_s(); }
  const ForceSample& last() const { return last_; }
  const GraspSimulation& simulation() const { return simulation_; }
  const GraspSummary& summary() const { return summary_; }
  // Closes the outputs and completes the summary (wall time and gravity source
  // are the caller's).
  GraspSummary Finish();

 private:
  SimulationOptions options_;
  GraspSimulation simulation_;
  std::optional<PointState> fingers_[2];
  std::unique_ptr<CsvForceSink> csv_;
  std::unique_ptr<UdpForceSink> udp_;
  cv::Vec3d start_, up_;
  double carry_start_ = -1;
  std::optional<cv::Vec3d> hold_offset_;
  ForceSample last_;
  GraspSummary summary_;
};

// Sets gravity in the camera frame from an accelerometer reading (a level Kinect
// reads +1 g along +y: gravity points along the reading) and returns
// "accelerometer"; keeps the scenario's and returns "scenario" for no reading
// or one far below 1 g.
std::string SetGravityFromAccelerometer(const std::optional<AccelSample>& accel,
                                        SimulationOptions* sim);

// Asks the OS to run the calling thread under SCHED_FIFO at `priority`
// (1-99). `description` says what it got: "SCHED_FIFO priority 80", or
// "normal (SCHED_FIFO not permitted: ...; needs CAP_SYS_NICE or an rtprio limit)".
struct Scheduling {
  bool realtime = false;
  std::string description = "normal (no --realtime)";
};
Scheduling RequestRealtimeScheduling(int priority);

// The 1 kHz loop's timer: calls `step` every `period_s` on the calling thread
// until `stop` is set, sleeping to absolute deadlines (no drift); returns each
// iteration's measured period in seconds.
std::vector<double> RunPeriodicLoop(double period_s, const std::atomic<bool>& stop,
                                    const std::function<void()>& step);

// A periodic loop's measured periods, in microseconds, and the share longer
// than `late_s`.
struct PeriodStatistics {
  double mean_us = 0, std_us = 0, p99_us = 0, max_us = 0, late_share = 0;
};
PeriodStatistics SummarisePeriods(const std::vector<double>& periods_s, double late_s);

// A UDP sink for "HOST:PORT", or none for an empty string; UsageError otherwise.
std::unique_ptr<UdpForceSink> MakeUdpSink(const std::string& host_port);

}  // namespace depthgrasp::haptics
