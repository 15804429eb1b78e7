#include "haptics/driver.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "core/error.h"
#include "core/stats.h"

namespace depthgrasp::haptics {

std::string GraspSummary::BriefReport() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "simulate: %.2f s simulated in %.2f s (%.0fx real time), grasp %.2f s, max force "
                "thumb %.2f N index %.2f N, "
                "cube lifted %.1f cm, moved (%.1f, %.1f, %.1f) cm",
                simulated_s, wall_s, wall_s > 0 ? simulated_s / wall_s : 0.0, grasp_s,
                max_force_n[0], max_force_n[1], 100 * max_lift_m, 100 * displacement_m[0],
                100 * displacement_m[1], 100 * displacement_m[2]);
  std::string s = buf;
  if (follow_error_max_m) {
    std::snprintf(buf, sizeof buf, ", moves in the hand by at most %.1f mm while carried",
                  1e3 * *follow_error_max_m);
    s += buf;
  }
  if (object_error_max_m) {
    std::snprintf(buf, sizeof buf, ", at most %.1f mm from the scripted object",
                  1e3 * *object_error_max_m);
    s += buf;
  }
  return s;
}

nlohmann::json GraspSummary::ToJson() const {
  nlohmann::json j = {{"simulated_s", simulated_s},
                      {"wall_s", wall_s},
                      {"real_time_factor", wall_s > 0 ? simulated_s / wall_s : 0.0},
                      {"steps", steps},
                      {"max_force_thumb_n", max_force_n[0]},
                      {"max_force_index_n", max_force_n[1]},
                      {"grasp_s", grasp_s},
                      {"carry_s", carry_s},
                      {"max_lift_m", max_lift_m},
                      {"displacement_m", {displacement_m[0], displacement_m[1], displacement_m[2]}},
                      {"gravity_source", gravity_source},
                      {"udp_datagrams_sent", udp_sent}};
  if (follow_error_max_m) j["follow_error_max_m"] = *follow_error_max_m;
  if (object_error_max_m) j["object_error_max_m"] = *object_error_max_m;
  return j;
}

std::string SetGravityFromAccelerometer(const std::optional<AccelSample>& accel,
                                        SimulationOptions* sim) {
  if (!accel) return "scenario";
  const cv::Vec3d a(accel->x, accel->y, accel->z);
  if (!(cv::norm(a) > 0.5 * AccelSample::kCountsPerG)) return "scenario";
  sim->gravity_m_s2 = 9.81 * cv::normalize(a);
  return "accelerometer";
}

std::unique_ptr<UdpForceSink> MakeUdpSink(const std::string& host_port) {
  if (host_port.empty()) return nullptr;
  return std::make_unique<UdpForceSink>(ParseUdpAddress(host_port));
}

HapticDriver::HapticDriver(const SimulationOptions& sim, const HapticOutputs& outputs)
    : options_(sim),
      simulation_(sim),
      udp_(MakeUdpSink(outputs.udp)),
      start_(sim.cube_start_m),
      up_(-cv::normalize(sim.gravity_m_s2)) {
  if (!outputs.folder.empty())
    csv_ = std::make_unique<CsvForceSink>(outputs.folder.string(), outputs.decimation);
}

void HapticDriver::Measure(const std::optional<PointState>& thumb,
                           const std::optional<PointState>& index) {
  fingers_[0] = thumb;
  fingers_[1] = index;
}

const ForceSample& HapticDriver::Step(const std::optional<cv::Vec3d>& truth_object) {
  const double t = simulation_.time_s();
  std::optional<cv::Vec3d> p[2], v[2];
  for (int f = 0; f < 2; ++f)
    if (fingers_[f]) p[f] = fingers_[f]->PositionAt(t), v[f] = fingers_[f]->velocity_m_s;
  last_ = simulation_.Step(p[0], p[1], v[0], v[1]);
  const ForceSample& s = last_;
  if (csv_) csv_->Write(s);
  if (udp_) udp_->Write(s);
  for (int f = 0; f < 2; ++f)
    summary_.max_force_n[f] =
        std::max(summary_.max_force_n[f], cv::norm(s.fingers[static_cast<size_t>(f)].force_n));
  const bool grasped = s.fingers[0].contact && s.fingers[1].contact && p[0] && p[1];
  if (grasped) summary_.grasp_s += options_.step_s;
  summary_.max_lift_m = std::max(summary_.max_lift_m, (s.cube_m - start_).dot(up_));
  // Carried: both fingers on the cube and the cube off the floor. From 0.1 s
  // after lift-off (the hold has then taken the weight: the pads sit m g / 2K
  // above their rest on the faces), how far the cube moves in the hand: its
  // offset from the fingertips' midpoint against that offset at the start; and
  // how far it is from where the scene's script carries it.
  const bool carried = grasped && !s.cube_on_floor;
  if (!carried) {
    carry_start_ = -1;
    hold_offset_.reset();
  } else if (carry_start_ < 0) {
    carry_start_ = s.t_s;
  }
  if (carried && s.t_s - carry_start_ > 0.1) {
    const cv::Vec3d offset = s.cube_m - 0.5 * (*p[0] + *p[1]);
    if (!hold_offset_) hold_offset_ = offset;
    summary_.follow_error_max_m =
        std::max(summary_.follow_error_max_m.value_or(0.0), cv::norm(offset - *hold_offset_));
    if (truth_object)
      summary_.object_error_max_m =
          std::max(summary_.object_error_max_m.value_or(0.0), cv::norm(s.cube_m - *truth_object));
    summary_.carry_s += options_.step_s;
  }
  ++summary_.steps;
  return last_;
}

GraspSummary HapticDriver::Finish() {
  if (csv_) csv_->Close();
  if (udp_) {
    udp_->Close();
    summary_.udp_sent = udp_->sent();
  }
  summary_.simulated_s = simulation_.time_s();
  summary_.displacement_m = simulation_.CubePose().centre_m - start_;
  return summary_;
}

Scheduling RequestRealtimeScheduling(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (e == 0) return {true, "SCHED_FIFO priority " + std::to_string(priority)};
  return {false, std::string("normal (SCHED_FIFO not permitted: ") + std::strerror(e) +
                     "; needs CAP_SYS_NICE or an rtprio limit)"};
}

std::vector<double> RunPeriodicLoop(double period_s, const std::atomic<bool>& stop,
                                    const std::function<void()>& step) {
  using clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period_s));
  std::vector<double> periods;
  periods.reserve(1 << 16);
  auto deadline = clock::now();
  auto last = deadline;
  while (!stop) {
    step();
    deadline += period;
    const auto now = clock::now();
    // Fallen more than a period behind: start afresh instead of bursting to catch up.
    if (now > deadline + period) deadline = now;
    std::this_thread::sleep_until(deadline);
    const auto woke = clock::now();
    periods.push_back(std::chrono::duration<double>(woke - last).count());
    last = woke;
  }
  return periods;
}

PeriodStatistics SummarisePeriods(const std::vector<double>& p, double late_s) {
  PeriodStatistics s;
  if (p.empty()) return s;
  const double n = static_cast<double>(p.size());
  double sum = 0, sq = 0, late = 0;
  for (double v : p) sum += v, late += v > late_s;
  const double mean = sum / n;
  for (double v : p) sq += (v - mean) * (v - mean);
  s.mean_us = 1e6 * mean;
  s.std_us = 1e6 * std::sqrt(sq / n);
  s.p99_us = 1e6 * Percentile(p, 0.99);
  s.max_us = 1e6 * *std::max_element(p.begin(), p.end());
  s.late_share = late / n;
  return s;
}

}  // namespace depthgrasp::haptics
