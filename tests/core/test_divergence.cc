// Divergence handling: every reason is forced, named, terminal, exposes no
// NaN, and leaves a simulator stepped alongside bitwise untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tiltsitter/model/config_io.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {
namespace {

constexpr ActuatorVector kIdle{0, 0, 0, 0, 0, 0};
const ForceOptions kAeroOff{false, false, false, false};

SimConfig QuietConfig() {
  SimConfig c;
  c.wind = WindPreset("calm");
  return c;
}

// Everything a caller can read, as one vector (for bitwise comparisons and finiteness).
std::vector<double> Outputs(const Simulator& s) {
  const BodyState& b = s.state();
  const Measurements& m = s.measurements();
  std::vector<double> out = {b.p_W.x(), b.p_W.y(), b.p_W.z(), b.v_W.x(), b.v_W.y(), b.v_W.z(),
                             b.q_WB.w(), b.q_WB.x(), b.q_WB.y(), b.q_WB.z(), b.w_B.x(), b.w_B.y(), b.w_B.z(),
                             s.wrench_B().force_B.x(), s.wrench_B().force_B.y(), s.wrench_B().force_B.z(),
                             s.wrench_B().torque_B.x(), s.wrench_B().torque_B.y(), s.wrench_B().torque_B.z(),
                             s.accel_W().x(), s.accel_W().y(), s.accel_W().z(),
                             s.wind_W().x(), s.wind_W().y(), s.wind_W().z(),
                             s.v_air_B().x(), s.v_air_B().y(), s.v_air_B().z(),
                             s.contacts().normal_force, s.time(), static_cast<double>(s.steps()),
                             m.t, m.gyro_B.x(), m.gyro_B.y(), m.gyro_B.z(), m.accel_B.x(), m.accel_B.y(),
                             m.accel_B.z(), m.q_WB_est.w(), m.q_WB_est.x(), m.airspeed, m.gps_p_W.x(),
                             m.gps_p_W.z(), m.gps_v_W.x(), m.lidar_range};
  for (int i = 0; i < kNumActuators; ++i) {
    out.push_back(s.actuator_state()[i]);
    out.push_back(s.actuators().rate()[i]);
    out.push_back(s.actuators().command()[i]);
  }
  return out;
}

void ExpectAllFinite(const Simulator& s) {
  const auto out = Outputs(s);
  for (size_t i = 0; i < out.size(); ++i) EXPECT_TRUE(std::isfinite(out[i])) << "output " << i << " = " << out[i];
}

bool BitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Steps until the simulator diverges (at most n steps); returns the number of Step calls made.
int StepUntilDiverged(Simulator& s, const ActuatorVector& u, int n) {
  int k = 0;
  while (k < n && !s.diverged()) {
    s.Step(u);
    ++k;
  }
  return k;
}

// Terminal state: further steps change nothing, bitwise, and throw nothing.
void ExpectTerminal(Simulator& s, const ActuatorVector& u) {
  const auto before = Outputs(s);
  const std::string detail = s.divergence_detail();
  for (int k = 0; k < 50; ++k) s.Step(u);
  EXPECT_TRUE(BitwiseEqual(before, Outputs(s)));
  EXPECT_EQ(detail, s.divergence_detail());
}

TEST(Divergence, NamesAreStableAndDistinct) {
  const std::vector<std::pair<Divergence, std::string>> names = {
      {Divergence::kNone, "none"},
      {Divergence::kNanWind, "nan_wind"},
      {Divergence::kNanWrench, "nan_wrench"},
      {Divergence::kNanState, "nan_state"},
      {Divergence::kPhysicsBlowup, "physics_blowup"},
      {Divergence::kOutOfBounds, "out_of_bounds"},
      {Divergence::kOverspeed, "overspeed"},
      {Divergence::kOverrate, "overrate"}};
  std::set<std::string> seen;
  for (const auto& [d, name] : names) {
    EXPECT_EQ(name, DivergenceName(d));
    seen.insert(DivergenceName(d));
  }
  EXPECT_EQ(seen.size(), names.size());
}

// No false alarms: hover, resting on the ground, a pivot-like tip-over and a
// 20 m/s crash into the ground are physics, not divergence.
TEST(Divergence, OrdinaryFlightAndCrashesDoNotDiverge) {
  SimConfig c = QuietConfig();
  Simulator sim(c);
  EXPECT_FALSE(sim.diverged());
  EXPECT_STREQ(sim.divergence_reason(), "none");
  EXPECT_EQ(sim.divergence_detail(), "");
  const double tmax = c.airframe.rotor.max_thrust();
  sim.Reset(0, LyingOnGround(c.airframe, 1.0));
  for (int k = 0; k < 3000; ++k) sim.Step({1.0, 1.0, k < 1500 ? 0.0 : tmax, k < 1500 ? 0.0 : 0.3 * tmax, 0.5, -0.5});
  EXPECT_FALSE(sim.diverged()) << sim.divergence_detail();

  InitialCondition crash = HoverAt(Vector3d(0, 0, -0.3));
  crash.body.q_WB = QuatFromEulerZXY({0.3, -0.7, 0});
  crash.body.v_W = Vector3d(1, 0, 20);
  sim.Reset(0, crash);
  for (int k = 0; k < 2000; ++k) sim.Step(kIdle);
  EXPECT_FALSE(sim.diverged()) << sim.divergence_detail();
  EXPECT_TRUE(sim.contacts().any);
}

TEST(Divergence, NanDisturbanceEndsInNanWrenchKeepingTheLastState) {
  Simulator sim(QuietConfig());
  sim.Reset(1, HoverAt(Vector3d(0, 0, -20)));
  for (int k = 0; k < 100; ++k) sim.Step({0, 0, 2, 2, 0, 0});
  const auto before = Outputs(sim);
  sim.set_disturbance_B({Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 0), Vector3d::Zero()});
  sim.Step({0, 0, 2, 2, 0, 0});
  ASSERT_TRUE(sim.diverged());
  EXPECT_EQ(sim.divergence(), Divergence::kNanWrench);
  EXPECT_STREQ(sim.divergence_reason(), "nan_wrench");
  EXPECT_NE(sim.divergence_detail().find("step 101"), std::string::npos) << sim.divergence_detail();
  EXPECT_TRUE(BitwiseEqual(before, Outputs(sim)));  // the diverging step left no trace
  ExpectAllFinite(sim);
  ExpectTerminal(sim, {0, 0, 2, 2, 0, 0});
}

// A wind of 1e200 m/s passes validation (no upper bound on mean_speed), but its
// dynamic pressure overflows: the force model's inf is caught before Bullet sees it.
TEST(Divergence, AbsurdWindEndsInNanWrench) {
  SimConfig c = QuietConfig();
  c.wind.preset = "custom";
  c.wind.mean_speed = 1e200;
  Simulator sim(c);
  sim.Reset(0, HoverAt(Vector3d(0, 0, -20)));
  ASSERT_FALSE(sim.diverged()) << sim.divergence_detail();
  sim.Step(kIdle);
  EXPECT_STREQ(sim.divergence_reason(), "nan_wrench") << sim.divergence_detail();
  ExpectAllFinite(sim);
  EXPECT_EQ(sim.steps(), 0);
}

// Turbulence of 1e200 m/s squares to inf in the Dryden filters: the wind itself is not finite.
TEST(Divergence, OverflowingTurbulenceEndsInNanWind) {
  SimConfig c = QuietConfig();
  c.wind.preset = "custom";
  c.wind.turbulence_sigma_u = 1e200;
  Simulator sim(c);
  sim.Reset(0, HoverAt(Vector3d(0, 0, -20)));
  StepUntilDiverged(sim, kIdle, 10);
  EXPECT_STREQ(sim.divergence_reason(), "nan_wind") << sim.divergence_detail();
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
}

// A finite force whose acceleration overflows: Bullet's velocity becomes inf.
TEST(Divergence, OverflowingForceEndsInNanState) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  Simulator sim(c);
  sim.force_options() = kAeroOff;
  sim.Reset(0, HoverAt(Vector3d(0, 0, -20)));
  sim.Step(kIdle);
  const auto before = Outputs(sim);
  const double big = std::numeric_limits<double>::max();
  sim.set_disturbance_B({Vector3d(big, 0, 0), Vector3d(big, big, 0)});
  sim.Step(kIdle);
  ASSERT_TRUE(sim.diverged());
  EXPECT_STREQ(sim.divergence_reason(), "nan_state") << sim.divergence_detail();
  EXPECT_TRUE(BitwiseEqual(before, Outputs(sim)));
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
}

// Free fall with forces off: Bullet's semi-implicit Euler gives v_k = g dt k exactly
// enough that the first step past max_speed is k = floor(max_speed / (g dt)) + 1.
TEST(Divergence, FreeFallPastMaxSpeedEndsInOverspeedAtTheRightStep) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  Simulator sim(c);
  sim.force_options() = kAeroOff;
  sim.Reset(0, HoverAt(Vector3d(0, 0, -1000)));
  const double g_dt = kGravity * c.sim.physics_dt;
  const int first_bad = static_cast<int>(std::floor(c.sim.max_speed / g_dt)) + 1;  // 10194 for 100 m/s, 1 ms
  // Not within rounding of an integer, so the step index is unambiguous.
  ASSERT_GT(std::abs(c.sim.max_speed / g_dt - std::round(c.sim.max_speed / g_dt)), 0.01);
  const int calls = StepUntilDiverged(sim, kIdle, first_bad + 10);
  EXPECT_STREQ(sim.divergence_reason(), "overspeed") << sim.divergence_detail();
  EXPECT_EQ(calls, first_bad);
  EXPECT_EQ(sim.steps(), first_bad - 1);  // the last good step is what is exposed
  EXPECT_LE(sim.state().v_W.norm(), c.sim.max_speed);
  EXPECT_NEAR(sim.state().v_W.z(), g_dt * (first_bad - 1), 1e-9);
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
}

// Inertia 1000x too small (still a valid, triangle-consistent inertia) and full
// differential thrust: the roll rate passes max_body_rate within a few steps.
TEST(Divergence, TinyInertiaAndDifferentialThrustEndInOverrate) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  c.airframe.mass.ixx *= 1e-3;
  c.airframe.mass.iyy *= 1e-3;
  c.airframe.mass.izz *= 1e-3;
  Simulator sim(c);
  sim.Reset(0, HoverAt(Vector3d(0, 0, -50)));
  const double tmax = c.airframe.rotor.max_thrust();
  const int calls = StepUntilDiverged(sim, {0, 0, tmax, 0, 0, 0}, 1000);
  EXPECT_STREQ(sim.divergence_reason(), "overrate") << sim.divergence_detail();
  EXPECT_LT(calls, 1000);
  EXPECT_LE(sim.state().w_B.norm(), c.sim.max_body_rate);
  ExpectAllFinite(sim);
  ExpectTerminal(sim, {0, 0, tmax, 0, 0, 0});
}

TEST(Divergence, LeavingTheBoxEndsInOutOfBounds) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  c.sim.max_distance = 50;
  Simulator sim(c);
  sim.force_options() = kAeroOff;
  InitialCondition ic = HoverAt(Vector3d(49.905, 0, 0));
  ic.body.v_W = Vector3d(10, 0, 0);  // 1 cm per step: |p| passes 50 m in step 10
  sim.Reset(0, ic);
  const int calls = StepUntilDiverged(sim, kIdle, 100);
  EXPECT_STREQ(sim.divergence_reason(), "out_of_bounds") << sim.divergence_detail();
  EXPECT_EQ(calls, 10);
  EXPECT_LE(sim.state().p_W.norm(), 50.0);
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
}

// A body placed deep inside the ground slab is pushed out by Bullet's
// penetration recovery much faster than its velocity says: a teleport.
TEST(Divergence, BodyBuriedInTheGroundEndsInPhysicsBlowup) {
  SimConfig c = QuietConfig();
  Simulator sim(c);
  sim.Reset(0, HoverAt(Vector3d(0, 0, 1.0)));  // the slab spans z_W in [0, 2]
  const auto before = Outputs(sim);
  const int calls = StepUntilDiverged(sim, kIdle, 100);
  EXPECT_STREQ(sim.divergence_reason(), "physics_blowup") << sim.divergence_detail();
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(BitwiseEqual(before, Outputs(sim)));
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
}

TEST(Divergence, InitialConditionOutsideTheBoundsDivergesAtReset) {
  Simulator sim(QuietConfig());
  InitialCondition ic = HoverAt(Vector3d(0, 0, -20));
  ic.body.v_W = Vector3d(150, 0, 0);
  sim.Reset(0, ic);
  EXPECT_STREQ(sim.divergence_reason(), "overspeed");
  EXPECT_NE(sim.divergence_detail().find("initial condition"), std::string::npos) << sim.divergence_detail();
  EXPECT_EQ(sim.state().v_W.x(), 150.0);
  ExpectAllFinite(sim);
  ExpectTerminal(sim, kIdle);
  EXPECT_EQ(sim.steps(), 0);
}

TEST(Divergence, NonFiniteInitialConditionIsRejected) {
  Simulator sim(QuietConfig());
  InitialCondition nan_p = HoverAt(Vector3d(0, 0, -20));
  nan_p.body.p_W.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(sim.Reset(0, nan_p), std::invalid_argument);
  InitialCondition inf_u = HoverAt(Vector3d(0, 0, -20));
  inf_u.actuators[kThrustL] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(sim.Reset(0, inf_u), std::invalid_argument);
  InitialCondition zero_q = HoverAt(Vector3d(0, 0, -20));
  zero_q.body.q_WB.coeffs().setZero();
  EXPECT_THROW(sim.Reset(0, zero_q), std::invalid_argument);
}

// Reset clears the divergence and replays bitwise like a fresh simulator.
TEST(Divergence, ResetClearsDivergence) {
  SimConfig c = QuietConfig();
  c.wind = WindPreset("paper_outdoor");
  Simulator sim(c);
  sim.Reset(5, HoverAt(Vector3d(0, 0, -20)));
  sim.set_disturbance_B({Vector3d(std::numeric_limits<double>::infinity(), 0, 0), Vector3d::Zero()});
  sim.Step(kIdle);
  ASSERT_TRUE(sim.diverged());
  sim.set_disturbance_B(Wrench{});
  sim.Reset(5, HoverAt(Vector3d(0, 0, -20)));
  EXPECT_FALSE(sim.diverged());
  EXPECT_STREQ(sim.divergence_reason(), "none");
  EXPECT_EQ(sim.divergence_detail(), "");
  Simulator fresh(c);
  fresh.Reset(5, HoverAt(Vector3d(0, 0, -20)));
  for (int k = 0; k < 500; ++k) {
    sim.Step({0.1, 0.1, 2.4, 2.4, 0, 0});
    fresh.Step({0.1, 0.1, 2.4, 2.4, 0, 0});
  }
  EXPECT_TRUE(BitwiseEqual(Outputs(sim), Outputs(fresh)));
}

TEST(Divergence, BoundsAreValidatedWhenLoaded) {
  for (const char* key : {"max_speed", "max_body_rate", "max_distance", "max_position_jump"}) {
    SimConfig c;
    const std::string text = std::string("[sim]\n") + key + " = 0\n";
    try {
      LoadToml(text, "bounds.toml", c);
      ADD_FAILURE() << key << " = 0 accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("bounds.toml:2: sim.") + key + " = 0: must be > 0"),
                std::string::npos)
          << e.what();
    }
  }
  SimConfig c;
  LoadToml("[sim]\nmax_speed = 40\nmax_body_rate = 50.5\n", "bounds.toml", c);
  EXPECT_EQ(c.sim.max_speed, 40.0);
  EXPECT_EQ(c.sim.max_body_rate, 50.5);
}

// One simulator of a batch diverging changes nothing in the others: each runs
// bitwise as if alone, interleaved on one thread and concurrently on two.
TEST(Divergence, NeighboursAreUnaffected) {
  SimConfig c = QuietConfig();
  c.wind = WindPreset("paper_outdoor");
  const ActuatorVector u{0.05, 0.05, 2.45, 2.45, 0.1, -0.1};
  const int n = 2000;
  auto run = [&](Simulator& s, bool poison) {
    s.Reset(11, HoverAt(Vector3d(0, 0, -30)));
    std::vector<double> trace;
    for (int k = 0; k < n; ++k) {
      if (poison && k == n / 2) s.set_disturbance_B({Vector3d::Zero(), Vector3d(0, 0, NAN)});
      s.Step(u);
      if (!poison && k % 100 == 99) {
        const auto o = Outputs(s);
        trace.insert(trace.end(), o.begin(), o.end());
      }
    }
    return trace;
  };
  Simulator alone(c);
  const auto reference = run(alone, false);

  // Interleaved on one thread.
  Simulator a(c), b(c);
  a.Reset(11, HoverAt(Vector3d(0, 0, -30)));
  b.Reset(11, HoverAt(Vector3d(0, 0, -30)));
  std::vector<double> trace_b;
  for (int k = 0; k < n; ++k) {
    if (k == n / 2) a.set_disturbance_B({Vector3d::Zero(), Vector3d(0, 0, NAN)});
    a.Step(u);
    b.Step(u);
    if (k % 100 == 99) {
      const auto o = Outputs(b);
      trace_b.insert(trace_b.end(), o.begin(), o.end());
    }
  }
  EXPECT_STREQ(a.divergence_reason(), "nan_wrench");
  EXPECT_FALSE(b.diverged());
  EXPECT_TRUE(BitwiseEqual(reference, trace_b));

  // Concurrently on two threads.
  Simulator p(c), q(c);
  std::vector<double> trace_q;
  std::thread tp([&] { run(p, true); });
  std::thread tq([&] { trace_q = run(q, false); });
  tp.join();
  tq.join();
  EXPECT_STREQ(p.divergence_reason(), "nan_wrench");
  EXPECT_FALSE(q.diverged());
  EXPECT_TRUE(BitwiseEqual(reference, trace_q));
}

}  // namespace
}  // namespace tiltsitter
