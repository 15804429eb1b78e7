// The grasp simulation: an ODE world with gravity, a floor and a cube, and one
// god-object proxy per fingertip, stepped at a fixed haptic rate (1 kHz by
// default) independent of the 30 Hz tracker. Forces go to ForceSinks.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "haptics/proxy.h"

namespace depthgrasp::haptics {

struct SimulationOptions {
  double step_s = 0.001;            // haptic step (1 kHz)
  double stiffness_n_per_m = 60.0;  // K of F = K (proxy - device)
  double friction = 0.5;            // Coulomb mu between finger pads and the cube
  double cube_edge_m = 0.10;
  double cube_mass_kg = 0.1;
  double floor_friction = 0.8;
  double finger_radius_m = 0.009;  // device point to pad surface
  // Soft-finger contact: a pad resists the cube spinning about the contact normal
  // with torsional friction up to mu * pad_radius * F_n (two point contacts alone
  // leave the cube free to turn about the line between them).
  double pad_radius_m = 0.01;
  double torsion_damping_nms = 0.05;  // torque per angular speed about the normal, below the limit
  // The finger pulp's viscosity: in contact, F = K (proxy - device) + B (v_proxy - v_device).
  // Without it the cube rings on the two 60 N/m springs at sqrt(2K/m)/2pi = 5.5 Hz;
  // B = 1 N s/m per pad damps that to a damping ratio of 0.29.
  double pad_damping_n_s_per_m = 1.0;
  // The cube's velocity and spin decay at these rates (1/s) besides the
  // contacts: v' = -rate v, a little air drag that keeps ODE's stacking calm.
  double linear_damping_per_s = 0.5;
  double angular_damping_per_s = 2.0;
  cv::Vec3d gravity_m_s2{0, 9.81, 0};     // camera frame (y down)
  cv::Vec3d cube_start_m{0, 0, 0.7};      // cube centre, camera frame
  cv::Vec3d floor_point_m{0, 0.05, 0.7};  // a point on the floor
  cv::Vec3d floor_normal{0, -1, 0};       // up, camera frame

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Reads a scenario JSON file (see scenarios/README.md); throws DataError naming the field.
SimulationOptions ReadScenario(const std::string& path);
// The same from parsed JSON; `source` names it in errors.
SimulationOptions ScenarioFromJson(const nlohmann::json& scenario, const std::string& source);

struct FingerSample {
  bool contact = false;
  cv::Vec3d force_n{0, 0, 0};                           // on the finger, camera frame
  double normal_n = 0, tangent1_n = 0, tangent2_n = 0;  // pad frame
  cv::Vec3d device_m{0, 0, 0}, proxy_m{0, 0, 0};
};

struct ForceSample {
  uint64_t step = 0;
  double t_s = 0;
  std::array<FingerSample, 2> fingers;  // thumb, index
  cv::Vec3d cube_m{0, 0, 0};
  cv::Vec4d cube_q{1, 0, 0, 0};  // w, x, y, z
  bool cube_on_floor = false;    // the cube touched the floor in this step
  double compute_us = 0;         // wall time of this step
};

class ForceSink {
 public:
  virtual ~ForceSink() = default;
  virtual void Write(const ForceSample& sample) = 0;
  virtual void Close() {}
};

class GraspSimulation {
 public:
  explicit GraspSimulation(const SimulationOptions& options);
  ~GraspSimulation();
  GraspSimulation(const GraspSimulation&) = delete;
  GraspSimulation& operator=(const GraspSimulation&) = delete;

  // One haptic step with the fingertips (device points) at these positions and
  // moving at these velocities (for the pads' damping; without them, from the
  // positions' change since the last step); a finger without a position is out
  // of contact.
  ForceSample Step(const std::optional<cv::Vec3d>& thumb_m, const std::optional<cv::Vec3d>& index_m,
                   const std::optional<cv::Vec3d>& thumb_m_s = std::nullopt,
                   const std::optional<cv::Vec3d>& index_m_s = std::nullopt);
  BoxPose CubePose() const;
  cv::Vec3d CubeVelocity() const;
  double KineticEnergy() const;
  double time_s() const { return t_; }
  const SimulationOptions& options() const { return options_; }

 private:
  struct Ode;
  SimulationOptions options_;
  std::unique_ptr<Ode> ode_;
  std::array<GodObject, 2> proxies_;
  std::array<std::optional<cv::Vec3d>, 2> last_device_;
  double t_ = 0;
  uint64_t step_ = 0;
};

}  // namespace depthgrasp::haptics
