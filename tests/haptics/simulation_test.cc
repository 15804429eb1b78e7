#include "haptics/simulation.h"

#include <cmath>

#include "haptics/proxy.h"
#include "haptics/sinks.h"
#include "test_util.h"

namespace depthgrasp::haptics {
namespace {

constexpr double kG = 9.81;

SimulationOptions Floating(double k = 60.0, double step = 0.001) {
  SimulationOptions o;
  o.stiffness_n_per_m = k;
  o.step_s = step;
  o.cube_start_m = {0, 0, 0.7};
  o.floor_point_m = {0, 1.0, 0.7};  // far below: the cube hangs in the fingers
  o.gravity_m_s2 = {0, kG, 0};
  return o;
}

TEST(GodObject, ProxyStaysOnTheSurfaceAndForceIsHookes) {
  GodObject g(60.0, 0.5, 0.01);
  BoxPose box;
  const ProxyState& s = g.Update({0.05 + 0.01 - 0.02, 0.0, 0.0}, box);  // 2 cm into the +x face
  ASSERT_TRUE(s.contact);
  EXPECT_NEAR(s.proxy_m[0], 0.06, 1e-12);
  EXPECT_NEAR(s.force_n[0], 60.0 * 0.02, 1e-9);
  EXPECT_NEAR(s.normal_n, 1.2, 1e-9);
  EXPECT_NEAR(s.contact_point_m[0], 0.05, 1e-12);
  // Moving along the face within the friction cone: the proxy sticks.
  const ProxyState& t = g.Update({0.04, 0.005, 0.0}, box);  // |F_t| = 0.3 N <= 0.5 * 1.2 N
  EXPECT_NEAR(t.proxy_m[1], 0.0, 1e-12);
  EXPECT_NEAR(t.force_n[1], -0.3, 1e-9);
  // Beyond it: the proxy slides and the tangential force stays on the cone's edge.
  const ProxyState& u = g.Update({0.04, 0.05, 0.0}, box);
  EXPECT_NEAR(std::hypot(u.tangent1_n, u.tangent2_n), 0.5 * u.normal_n, 1e-9);
  // Out of the box: no force, proxy on the device.
  const ProxyState& v = g.Update({0.2, 0, 0}, box);
  EXPECT_FALSE(v.contact);
  EXPECT_EQ(v.force_n, cv::Vec3d(0, 0, 0));
}

// Two devices pressing `squeeze_m` into opposite faces of the cube.
void Hold(GraspSimulation* sim, double squeeze_m, double seconds, double lift_m_per_s,
          std::vector<ForceSample>* out, std::vector<double>* energy = nullptr) {
  const double x = 0.05 + sim->options().finger_radius_m - squeeze_m;
  const int steps = static_cast<int>(seconds / sim->options().step_s);
  for (int i = 0; i < steps; ++i) {
    const double y = -lift_m_per_s * i * sim->options().step_s;
    const ForceSample s = sim->Step(cv::Vec3d(x, y, 0.7), cv::Vec3d(-x, y, 0.7));
    out->push_back(s);
    if (energy) energy->push_back(sim->KineticEnergy());
  }
}

TEST(GraspSimulation, StaticPinchCarriesTheWeight) {
  GraspSimulation sim(Floating());
  std::vector<ForceSample> s;
  Hold(&sim, 0.025, 3.0, 0.0, &s);
  const ForceSample& last = s.back();
  ASSERT_TRUE(last.fingers[0].contact && last.fingers[1].contact);
  const double vertical = last.fingers[0].force_n[1] + last.fingers[1].force_n[1];
  const double mg = 0.1 * kG;
  // The fingers feel the cube's weight (force on the finger is +y, down, = m g).
  EXPECT_NEAR(vertical, mg, 0.02 * mg);
  // Horizontal forces balance.
  const double fx = last.fingers[0].force_n[0] + last.fingers[1].force_n[0];
  EXPECT_LT(std::abs(fx), 0.02 * std::abs(last.fingers[0].force_n[0]));
  // Held still.
  EXPECT_LT(cv::norm(sim.CubeVelocity()), 1e-3);
}

TEST(GraspSimulation, FrictionLiftsAboveTheLimitAndSlipsBelow) {
  // Normal force per finger K s against m g / (2 mu) = 0.981 N.
  const double limit_squeeze = 0.1 * kG / (2 * 0.5 * 60.0);  // 1.64 cm
  for (double factor : {1.4, 0.6}) {
    SimulationOptions o = Floating();
    o.cube_start_m = {0, 0, 0.7};
    o.floor_point_m = {0, 0.05, 0.7};  // the cube rests on the floor
    GraspSimulation sim(o);
    std::vector<ForceSample> s;
    Hold(&sim, factor * limit_squeeze, 0.3, 0.0, &s);   // squeeze
    Hold(&sim, factor * limit_squeeze, 1.0, 0.10, &s);  // then lift 10 cm at 10 cm/s
    const double rise = -(sim.CubePose().centre_m[1] - 0.0);
    if (factor > 1)
      EXPECT_GT(rise, 0.08) << "held above the friction limit";
    else
      EXPECT_LT(rise, 0.01) << "slipped below the friction limit";
  }
}

TEST(GraspSimulation, HoldingIsStableAndProxiesStayOutside) {
  struct Case {
    double k, step;
  };
  for (const Case c : {Case{60, 0.001}, Case{60, 1.0 / 30}, Case{1000, 0.001}}) {
    GraspSimulation sim(Floating(c.k, c.step));
    std::vector<ForceSample> s;
    std::vector<double> energy;
    // Squeeze for twice the weight's friction need.
    const double squeeze = 2 * 0.1 * kG / (2 * 0.5 * c.k);
    Hold(&sim, squeeze, 4.0, 0.0, &s, &energy);
    // After the first second the cube's energy must not grow.
    const size_t one_s = static_cast<size_t>(1.0 / c.step);
    double early = 0, late = 0;
    for (size_t i = one_s; i < 2 * one_s; ++i) early = std::max(early, energy[i]);
    for (size_t i = 3 * one_s; i < energy.size(); ++i) late = std::max(late, energy[i]);
    EXPECT_LE(late, early + 1e-9) << "K " << c.k << " step " << c.step;
    // The proxy sphere never enters the cube.
    for (const ForceSample& f : s)
      for (const FingerSample& x : f.fingers) {
        if (!x.contact) continue;
        const BoxPose b = sim.CubePose();
        const cv::Vec3d local = b.R.t() * (x.proxy_m - b.centre_m);
        const double outside =
            std::max({std::abs(local[0]), std::abs(local[1]), std::abs(local[2])}) - 0.05;
        ASSERT_GE(outside, sim.options().finger_radius_m - 0.002) << "K " << c.k;
        break;
      }
  }
}

// Released into the fingers' hold, the cube drops to its sag m g / 2K and rings
// on the two springs: a damped oscillator m y'' + (B_pads + m c) y' + 2K y = 0,
// with c the linear damping rate. Its period and its envelope's decay follow.
TEST(GraspSimulation, HeldCubeRingsDownAsADampedOscillator) {
  for (double b : {1.0, 0.0}) {
    SimulationOptions o = Floating();
    o.pad_damping_n_s_per_m = b;
    GraspSimulation sim(o);
    std::vector<ForceSample> s;
    // Pressed 4.5 cm in, mu K s = 1.35 N per pad: the proxies stick through the
    // first swing (which needs K 2 m g / 2K = m g = 0.98 N).
    Hold(&sim, 0.045, 1.0, 0.0, &s);
    // Peaks of the vertical displacement about its rest m g / 2K below the start
    // (y is down), where the proxies stuck to the faces.
    const double rest = o.cube_start_m[1] + o.cube_mass_kg * kG / (2 * o.stiffness_n_per_m);
    std::vector<std::pair<double, double>> peaks;  // t, |y - rest|
    for (size_t i = 1; i + 1 < s.size(); ++i) {
      const double a = s[i - 1].cube_m[1] - rest, c = s[i].cube_m[1] - rest,
                   d = s[i + 1].cube_m[1] - rest;
      if (c > a && c >= d && c > 0) peaks.push_back({s[i].t_s, c});
    }
    ASSERT_GE(peaks.size(), 3u) << "B " << b;
    const double m = o.cube_mass_kg, k2 = 2 * o.stiffness_n_per_m;
    const double decay = (2 * b + m * o.linear_damping_per_s) / (2 * m);  // 1/s
    const double period = 2 * M_PI / std::sqrt(k2 / m - decay * decay);
    EXPECT_NEAR(peaks[1].first - peaks[0].first, period, 0.05 * period) << "B " << b;
    const double measured =
        std::log(peaks[0].second / peaks[1].second) / (peaks[1].first - peaks[0].first);
    EXPECT_NEAR(measured, decay, 0.15 * decay + 0.3) << "B " << b;
    // The first peak is the full sag below the rest: m g / 2K.
    if (b == 0) {
      EXPECT_NEAR(peaks[0].second, m * kG / k2, 0.15 * m * kG / k2);
    }
  }
}

TEST(ForceSinks, DatagramLayout) {
  ForceSample s;
  s.step = 7;
  s.t_s = 0.007;
  s.fingers[1].contact = true;
  s.fingers[1].force_n = {1, 2, 3};
  s.fingers[1].normal_n = 4;
  const ForceDatagram d = MakeDatagram(s);
  EXPECT_EQ(d.magic, 0x31464744u);
  EXPECT_EQ(d.step, 7u);
  EXPECT_EQ(d.contact, 2);
  EXPECT_FLOAT_EQ(d.finger[1][2], 3.0f);
  EXPECT_FLOAT_EQ(d.finger[1][3], 4.0f);
}

}  // namespace
}  // namespace depthgrasp::haptics
