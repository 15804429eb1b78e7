#include "haptics/simulation.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <mutex>

#include <ode/ode.h>

#include "core/check.h"
#include "core/error.h"
#include "core/files.h"

namespace depthgrasp::haptics {
namespace {

std::once_flag g_ode_init;

constexpr int kMaxContacts = 8;

}  // namespace

bool SimulationOptions::Check(std::string* error) const {
  OptionCheck haptics("haptics", error), cube("cube", error), floor("floor", error);
  haptics.That(step_s > 0 && step_s <= 0.1, "step_s", step_s, "must be in (0, 0.1]")
      .Gt("stiffness_n_per_m", stiffness_n_per_m, 0.0)
      .Ge("friction", friction, 0.0)
      .Ge("finger_radius_m", finger_radius_m, 0.0)
      .Ge("pad_radius_m", pad_radius_m, 0.0)
      .Ge("torsion_damping_nms", torsion_damping_nms, 0.0)
      .Ge("pad_damping_n_s_per_m", pad_damping_n_s_per_m, 0.0);
  if (!haptics.ok()) return false;
  cube.Gt("edge_m", cube_edge_m, 0.0)
      .Gt("mass_kg", cube_mass_kg, 0.0)
      .Ge("linear_damping_per_s", linear_damping_per_s, 0.0)
      .Ge("angular_damping_per_s", angular_damping_per_s, 0.0);
  if (!cube.ok()) return false;
  return floor.That(cv::norm(floor_normal) > 0, "normal", 0.0, "must not be zero").ok();
}

nlohmann::json SimulationOptions::ToJson() const {
  auto v = [](const cv::Vec3d& x) { return nlohmann::json::array({x[0], x[1], x[2]}); };
  return {
      {"haptics",
       {{"step_s", step_s},
        {"stiffness_n_per_m", stiffness_n_per_m},
        {"friction", friction},
        {"finger_radius_m", finger_radius_m},
        {"pad_radius_m", pad_radius_m},
        {"torsion_damping_nms", torsion_damping_nms},
        {"pad_damping_n_s_per_m", pad_damping_n_s_per_m}}},
      {"cube",
       {{"edge_m", cube_edge_m},
        {"mass_kg", cube_mass_kg},
        {"start_m", v(cube_start_m)},
        {"linear_damping_per_s", linear_damping_per_s},
        {"angular_damping_per_s", angular_damping_per_s}}},
      {"floor",
       {{"point_m", v(floor_point_m)}, {"normal", v(floor_normal)}, {"friction", floor_friction}}},
      {"gravity_m_s2", v(gravity_m_s2)}};
}

SimulationOptions ReadScenario(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw DataError({path}, std::string("not valid JSON: ") + e.what());
  }
  return ScenarioFromJson(j, path);
}

SimulationOptions ScenarioFromJson(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw DataError({path}, "expected a JSON object");
  SimulationOptions o;
  auto num = [&](const nlohmann::json& obj, const char* section, const char* key, double* out) {
    if (!obj.contains(key)) return;
    if (!obj[key].is_number())
      throw DataError({path}, std::string(section) + "." + key + ": not a number");
    *out = obj[key].get<double>();
  };
  auto vec = [&](const nlohmann::json& obj, const char* section, const char* key, cv::Vec3d* out) {
    if (!obj.contains(key)) return;
    const auto& a = obj[key];
    if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() ||
        !a[2].is_number())
      throw DataError({path}, std::string(section) + "." + key + ": expected [x, y, z]");
    *out = {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
  };
  const nlohmann::json empty = nlohmann::json::object();
  const auto& h = j.contains("haptics") ? j["haptics"] : empty;
  num(h, "haptics", "step_s", &o.step_s);
  num(h, "haptics", "stiffness_n_per_m", &o.stiffness_n_per_m);
  num(h, "haptics", "friction", &o.friction);
  num(h, "haptics", "finger_radius_m", &o.finger_radius_m);
  num(h, "haptics", "pad_radius_m", &o.pad_radius_m);
  num(h, "haptics", "torsion_damping_nms", &o.torsion_damping_nms);
  num(h, "haptics", "pad_damping_n_s_per_m", &o.pad_damping_n_s_per_m);
  const auto& c = j.contains("cube") ? j["cube"] : empty;
  num(c, "cube", "edge_m", &o.cube_edge_m);
  num(c, "cube", "mass_kg", &o.cube_mass_kg);
  num(c, "cube", "linear_damping_per_s", &o.linear_damping_per_s);
  num(c, "cube", "angular_damping_per_s", &o.angular_damping_per_s);
  vec(c, "cube", "start_m", &o.cube_start_m);
  const auto& f = j.contains("floor") ? j["floor"] : empty;
  vec(f, "floor", "point_m", &o.floor_point_m);
  vec(f, "floor", "normal", &o.floor_normal);
  num(f, "floor", "friction", &o.floor_friction);
  vec(j, "scenario", "gravity_m_s2", &o.gravity_m_s2);
  std::string why;
  if (!o.Check(&why)) throw DataError({path}, why);
  return o;
}

struct GraspSimulation::Ode {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dJointGroupID contacts = nullptr;
  dBodyID cube = nullptr;
  dGeomID cube_geom = nullptr, floor = nullptr;
  double floor_mu = 0.8;
  int floor_contacts = 0;  // in the last step

  static void Near(void* data, dGeomID a, dGeomID b) {
    auto* self = static_cast<Ode*>(data);
    dContact c[kMaxContacts];
    const int n = dCollide(a, b, kMaxContacts, &c[0].geom, sizeof(dContact));
    self->floor_contacts += n;
    for (int i = 0; i < n; ++i) {
      c[i].surface.mode = dContactSoftERP | dContactSoftCFM;
      c[i].surface.mu = self->floor_mu;
      c[i].surface.soft_erp = 0.2;
      c[i].surface.soft_cfm = 1e-5;
      const dJointID j = dJointCreateContact(self->world, self->contacts, &c[i]);
      dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
    }
  }
};

GraspSimulation::GraspSimulation(const SimulationOptions& o)
    : options_(o),
      ode_(std::make_unique<Ode>()),
      proxies_{GodObject(o.stiffness_n_per_m, o.friction, o.finger_radius_m),
               GodObject(o.stiffness_n_per_m, o.friction, o.finger_radius_m)} {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  std::call_once(g_ode_init, [] { dInitODE2(0); });
  Ode& e = *ode_;
  e.floor_mu = o.floor_friction;
  e.world = dWorldCreate();
  dWorldSetGravity(e.world, o.gravity_m_s2[0], o.gravity_m_s2[1], o.gravity_m_s2[2]);
  dWorldSetERP(e.world, 0.2);
  dWorldSetCFM(e.world, 1e-6);
  e.space = dSimpleSpaceCreate(nullptr);
  e.contacts = dJointGroupCreate(0);
  const cv::Vec3d n = cv::normalize(o.floor_normal);
  e.floor = dCreatePlane(e.space, n[0], n[1], n[2], n.dot(o.floor_point_m));
  e.cube = dBodyCreate(e.world);
  dMass m;
  dMassSetBoxTotal(&m, o.cube_mass_kg, o.cube_edge_m, o.cube_edge_m, o.cube_edge_m);
  dBodySetMass(e.cube, &m);
  dBodySetPosition(e.cube, o.cube_start_m[0], o.cube_start_m[1], o.cube_start_m[2]);
  // ODE scales the velocity by (1 - scale) every step.
  dBodySetLinearDamping(e.cube, 1.0 - std::exp(-o.linear_damping_per_s * o.step_s));
  dBodySetAngularDamping(e.cube, 1.0 - std::exp(-o.angular_damping_per_s * o.step_s));
  dBodySetLinearDampingThreshold(e.cube, 0);  // damp small motions too (ODE skips them by default)
  dBodySetAngularDampingThreshold(e.cube, 0);
  dBodySetAutoDisableFlag(e.cube, 0);
  e.cube_geom = dCreateBox(e.space, o.cube_edge_m, o.cube_edge_m, o.cube_edge_m);
  dGeomSetBody(e.cube_geom, e.cube);
}

GraspSimulation::~GraspSimulation() {
  if (!ode_) return;
  dJointGroupDestroy(ode_->contacts);
  dSpaceDestroy(ode_->space);
  dWorldDestroy(ode_->world);
}

BoxPose GraspSimulation::CubePose() const {
  const dReal* p = dBodyGetPosition(ode_->cube);
  const dReal* r = dBodyGetRotation(ode_->cube);  // 3x4, row-major
  BoxPose b;
  b.centre_m = {p[0], p[1], p[2]};
  b.R = cv::Matx33d(r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10]);
  b.half_m = cv::Vec3d::all(0.5 * options_.cube_edge_m);
  return b;
}

cv::Vec3d GraspSimulation::CubeVelocity() const {
  const dReal* v = dBodyGetLinearVel(ode_->cube);
  return {v[0], v[1], v[2]};
}

double GraspSimulation::KineticEnergy() const {
  const dReal* v = dBodyGetLinearVel(ode_->cube);
  const dReal* w = dBodyGetAngularVel(ode_->cube);
  const double inertia = options_.cube_mass_kg * options_.cube_edge_m * options_.cube_edge_m / 6.0;
  return 0.5 * options_.cube_mass_kg * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) +
         0.5 * inertia * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
}

ForceSample GraspSimulation::Step(const std::optional<cv::Vec3d>& thumb,
                                  const std::optional<cv::Vec3d>& index,
                                  const std::optional<cv::Vec3d>& thumb_m_s,
                                  const std::optional<cv::Vec3d>& index_m_s) {
  const auto start = std::chrono::steady_clock::now();
  ForceSample s;
  const BoxPose box = CubePose();
  const std::optional<cv::Vec3d> devices[2] = {thumb, index};
  const std::optional<cv::Vec3d> speeds[2] = {thumb_m_s, index_m_s};
  const dReal* v = dBodyGetLinearVel(ode_->cube);
  const dReal* w = dBodyGetAngularVel(ode_->cube);
  const cv::Vec3d cube_v(v[0], v[1], v[2]), cube_w(w[0], w[1], w[2]);
  for (int f = 0; f < 2; ++f) {
    const auto fi = static_cast<size_t>(f);
    FingerSample& out = s.fingers[fi];
    if (!devices[f]) {
      proxies_[fi].Reset();
      last_device_[fi].reset();
      continue;
    }
    cv::Vec3d device_v(0, 0, 0);
    if (speeds[f])
      device_v = *speeds[f];
    else if (last_device_[fi])
      device_v = (*devices[f] - *last_device_[fi]) / options_.step_s;
    last_device_[fi] = devices[f];
    const ProxyState& p = proxies_[fi].Update(*devices[f], box);
    out.device_m = *devices[f];
    out.proxy_m = p.proxy_m;
    out.contact = p.contact;
    out.force_n = p.force_n;
    out.normal_n = p.normal_n;
    out.tangent1_n = p.tangent1_n;
    out.tangent2_n = p.tangent2_n;
    // The cube feels the reaction at the contact point, and the pad's torsional friction.
    if (p.contact) {
      // The pad's damper between the stuck proxy (moving with the cube's surface) and the device.
      const cv::Vec3d proxy_v = cube_v + cube_w.cross(p.contact_point_m - box.centre_m);
      cv::Vec3d damp = options_.pad_damping_n_s_per_m * (proxy_v - device_v);
      // A pad pushes but never pulls: the damper may not take the normal force below zero.
      const double normal_damp = damp.dot(p.normal);
      if (p.normal_n + normal_damp < 0) damp -= (p.normal_n + normal_damp) * p.normal;
      out.force_n += damp;
      out.normal_n += damp.dot(p.normal);
      out.tangent1_n += damp.dot(p.tangent1);
      out.tangent2_n += damp.dot(p.tangent2);
      dBodyAddForceAtPos(ode_->cube, -out.force_n[0], -out.force_n[1], -out.force_n[2],
                         p.contact_point_m[0], p.contact_point_m[1], p.contact_point_m[2]);
      const double spin = cube_w.dot(p.normal);
      const double limit = options_.friction * options_.pad_radius_m * std::max(0.0, out.normal_n);
      const double torque = -std::max(-limit, std::min(limit, options_.torsion_damping_nms * spin));
      dBodyAddTorque(ode_->cube, torque * p.normal[0], torque * p.normal[1], torque * p.normal[2]);
    }
  }
  ode_->floor_contacts = 0;
  dSpaceCollide(ode_->space, ode_.get(), &Ode::Near);
  s.cube_on_floor = ode_->floor_contacts > 0;
  dWorldStep(ode_->world, options_.step_s);
  dJointGroupEmpty(ode_->contacts);
  t_ += options_.step_s;
  s.step = step_++;
  s.t_s = t_;
  const BoxPose after = CubePose();
  s.cube_m = after.centre_m;
  const dReal* q = dBodyGetQuaternion(ode_->cube);
  s.cube_q = {q[0], q[1], q[2], q[3]};
  s.compute_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace depthgrasp::haptics
