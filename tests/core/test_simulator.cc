// Simulator checks against closed-form physics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "tiltsitter/model/actuators.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {
namespace {

SimConfig QuietConfig() {
  SimConfig c;
  c.wind = WindPreset("calm");
  return c;
}

TEST(Simulator, FreeFallWithAeroOff) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  Simulator sim(c);
  sim.force_options() = ForceOptions{false, false, false, false};
  sim.Reset(0, HoverAt(Vector3d(0, 0, -100)));
  const int n = 2000;
  for (int k = 0; k < n; ++k) sim.Step({0, 0, 0, 0, 0, 0});
  const double t = n * c.sim.physics_dt;
  // Bullet's semi-implicit Euler gives z = g dt^2 n(n+1)/2; g t^2/2 plus O(dt) error 0.5 g t dt.
  const double fall = sim.state().p_W.z() + 100;
  EXPECT_NEAR(fall, 0.5 * kGravity * t * t, 0.5 * kGravity * t * c.sim.physics_dt + 1e-9);
  EXPECT_NEAR(sim.state().v_W.z(), kGravity * t, 1e-9);
  EXPECT_NEAR(sim.state().p_W.head<2>().norm(), 0.0, 1e-12);
}

// The force model sees the wind at the CG's height above the ground: with the boundary layer
// of paper_outdoor (turbulence and gusts off) the wind at 10 m is the preset's 6.7 m/s, at 1 m
// it is 6.7 ln(1/z0)/ln(10/z0), and the aerodynamic force on the same body differs accordingly.
TEST(Simulator, WindIsTakenAtTheHeightOfTheCg) {
  SimConfig c = QuietConfig();
  c.wind = WindPreset("paper_outdoor");
  c.wind.from_direction = kPi;  // from the south: towards +x_W = x_B of the upright wing (its normal)
  c.wind.turbulence_sigma_u = 0.0;
  c.wind.gust_amplitude = 0.0;
  c.sim.world.ground = false;
  const double z0 = c.wind.roughness_length;
  for (double h : {10.0, 1.0, 0.2}) {
    Simulator sim(c);
    sim.Reset(0, HoverAt(Vector3d(0, 0, -h)));
    const double expected = 6.7 * std::log(h / z0) / std::log(10.0 / z0);
    EXPECT_NEAR(sim.wind_W().x(), expected, 1e-12) << h;
    EXPECT_NEAR(sim.wind_W().y(), 0.0, 1e-12) << h;
    const BodyState before = sim.state();
    sim.Step({0, 0, 0, 0, 0, 0});
    const Wrench w = sim.aero().Compute(before, {0, 0, 0, 0, 0, 0}, {}, Vector3d(expected, 0, 0));
    EXPECT_GT(w.force_B.norm(), 0.0);
    EXPECT_NEAR((sim.wrench_B().force_B - w.force_B).norm(), 0.0, 1e-9 * w.force_B.norm()) << h;
  }
}

// Static thrust per rotor that balances the weight in calm hover, solved from the force model by bisection.
double TrimThrust(const Simulator& sim) {
  const double mg = sim.config().airframe.mass.mass * kGravity;
  double lo = 0, hi = sim.config().airframe.rotor.max_thrust();
  for (int i = 0; i < 200; ++i) {
    const double T = 0.5 * (lo + hi);
    const Wrench w = sim.aero().Compute(BodyState{}, {0, 0, T, T, 0, 0}, {}, Vector3d::Zero());
    (-w.force_B.z() > mg ? hi : lo) = T;
  }
  return 0.5 * (lo + hi);
}

TEST(Simulator, HoverTrimHoldsPosition) {
  SimConfig c = QuietConfig();
  Simulator sim(c);
  const double T = TrimThrust(sim);
  // With aero off, the trim is m g exactly.
  ForceOptions off{false, false, false, false};
  Simulator sim_off(c);
  sim_off.force_options() = off;
  EXPECT_NEAR(-sim_off.aero().Compute(BodyState{}, {0, 0, 1.0, 1.0, 0, 0}, {}, Vector3d::Zero(), off).force_B.z(),
              2.0, 1e-12);
  for (Simulator* s : {&sim, &sim_off}) {
    const double Ts = s == &sim ? T : 0.5 * c.airframe.mass.mass * kGravity;
    InitialCondition ic = HoverAt(Vector3d(0, 0, -10));
    ic.actuators = {0, 0, Ts, Ts, 0, 0};
    s->Reset(0, ic);
    for (int k = 0; k < 1000; ++k) s->Step({0, 0, Ts, Ts, 0, 0});
    EXPECT_LT((s->state().p_W - Vector3d(0, 0, -10)).norm(), 1e-3);
    EXPECT_LT(s->state().w_B.norm(), 1e-6);
  }
  EXPECT_GT(T, 0.5 * c.airframe.mass.mass * kGravity);  // wash drag on the wing costs thrust
}

TEST(Simulator, RestingWingStillLiftsOff) {
  SimConfig c = QuietConfig();
  Simulator sim(c);
  const double max_tilt = c.airframe.actuators.max_tilt;
  sim.Reset(0, LyingOnGround(c.airframe, max_tilt));
  for (int k = 0; k < 10000; ++k) sim.Step({max_tilt, max_tilt, 0, 0, 0, 0});
  EXPECT_TRUE(sim.contacts().any);
  EXPECT_LT(sim.state().v_W.norm(), 1e-3);  // at rest, not sunk or bouncing
  EXPECT_LT(std::abs(sim.state().p_W.z() + 0.5 * c.airframe.wing.thickness_ratio * c.airframe.wing.root_chord), 0.01);
  const double Tmax = c.airframe.rotor.max_thrust();
  for (int k = 0; k < 300; ++k) sim.Step({max_tilt, max_tilt, Tmax, Tmax, 0, 0});
  EXPECT_LT(sim.state().p_W.z(), -0.05);  // not asleep: thrust lifts it
}

TEST(Simulator, EnergyConservedWithForcesAndContactOff) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  Simulator sim(c);
  sim.force_options() = ForceOptions{false, false, false, false};
  InitialCondition ic = HoverAt(Vector3d(0, 0, -50));
  ic.body.v_W = Vector3d(3, -1, -5);
  ic.body.w_B = Vector3d(2.0, 0.5, -1.0);  // tumbling about a non-principal axis
  sim.Reset(0, ic);
  const auto& m = c.airframe.mass;
  auto energy = [&](const BodyState& s) {
    const Vector3d Iw(m.ixx * s.w_B.x(), m.iyy * s.w_B.y(), m.izz * s.w_B.z());
    return 0.5 * m.mass * s.v_W.squaredNorm() + 0.5 * s.w_B.dot(Iw) - m.mass * kGravity * s.p_W.z();
  };
  auto ang_mom_W = [&](const BodyState& s) {
    return Vector3d(s.q_WB * Vector3d(m.ixx * s.w_B.x(), m.iyy * s.w_B.y(), m.izz * s.w_B.z()));
  };
  const double e0 = energy(sim.state());
  const Vector3d h0 = ang_mom_W(sim.state());
  const double rot0 = 0.5 * sim.state().w_B.dot(Vector3d(m.ixx, m.iyy, m.izz).cwiseProduct(sim.state().w_B));
  for (int k = 0; k < 3000; ++k) sim.Step({0, 0, 0, 0, 0, 0});
  // Translational energy: semi-implicit Euler errs by O(g v dt) per unit mass; rotational
  // part by Bullet's implicit gyroscopic step, which is dissipative at O(dt).
  EXPECT_NEAR(energy(sim.state()), e0, 2e-3 * e0 + 0.5 * m.mass * kGravity * kGravity * 3.0 * c.sim.physics_dt);
  const double rot = 0.5 * sim.state().w_B.dot(Vector3d(m.ixx, m.iyy, m.izz).cwiseProduct(sim.state().w_B));
  EXPECT_NEAR(rot, rot0, 0.01 * rot0);
  EXPECT_NEAR((ang_mom_W(sim.state()) - h0).norm(), 0.0, 0.01 * h0.norm());
}

// WorldParams::body_gyroscopic switches Bullet's w x I w term: off, a torque-free body keeps
// its world-frame angular velocity (Bullet integrates omega_W without it); on, it keeps its
// angular momentum and omega_W precesses. (Bullet sets the flag by default; the switch used
// to only ever add it, so off changed nothing.)
TEST(Simulator, GyroscopicSwitchTurnsEulersTermOnAndOff) {
  for (const bool gyro : {false, true}) {
    SimConfig c = QuietConfig();
    c.sim.world.ground = false;
    c.sim.world.body_gyroscopic = gyro;
    Simulator sim(c);
    sim.force_options() = ForceOptions{false, false, false, false};
    InitialCondition ic = HoverAt(Vector3d(0, 0, -50));
    ic.body.w_B = Vector3d(2.0, 0.5, -1.0);  // about a non-principal axis
    sim.Reset(0, ic);
    const Vector3d w0_W = sim.state().q_WB * sim.state().w_B;
    for (int k = 0; k < 1000; ++k) sim.Step({0, 0, 0, 0, 0, 0});
    const double drift = (sim.state().q_WB * sim.state().w_B - w0_W).norm() / w0_W.norm();
    if (gyro) {
      EXPECT_GT(drift, 0.05) << "omega_W should precess with the gyroscopic term";
    } else {
      EXPECT_LT(drift, 1e-9) << "omega_W should stay constant without it";
    }
  }
}

std::vector<double> Fingerprint(const Simulator& s) {
  const auto& b = s.state();
  const auto& m = s.measurements();
  return {b.p_W.x(), b.p_W.y(), b.p_W.z(), b.v_W.x(), b.v_W.y(), b.v_W.z(), b.q_WB.w(), b.q_WB.x(),
          b.q_WB.y(), b.q_WB.z(), b.w_B.x(), b.w_B.y(), b.w_B.z(), s.wind_W().x(), s.wind_W().y(),
          s.wind_W().z(), m.gyro_B.x(), m.accel_B.z(), m.airspeed, m.gps_p_W.x(), m.lidar_range};
}

std::vector<double> TurbulentRun(std::uint64_t seed) {
  SimConfig c;
  c.wind = WindPreset("paper_outdoor");
  Simulator sim(c);
  InitialCondition ic = HoverAt(Vector3d(0, 0, -200));
  ic.actuators = {0, 0, 2.45, 2.45, 0, 0};
  sim.Reset(seed, ic);
  std::vector<double> trace;
  for (int k = 0; k < 10000; ++k) {
    const double t = sim.time();
    sim.Step({0.1 * std::sin(3 * t), 0.1 * std::sin(2 * t), 2.45, 2.45, 0.2 * std::sin(t), 0});
    if (k % 1000 == 999) {
      auto f = Fingerprint(sim);
      trace.insert(trace.end(), f.begin(), f.end());
    }
  }
  return trace;
}

TEST(Simulator, SameSeedBitwiseIdenticalDifferentSeedDifferent) {
  const auto a = TurbulentRun(7), b = TurbulentRun(7), c = TurbulentRun(8);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
  EXPECT_NE(0, std::memcmp(a.data(), c.data(), a.size() * sizeof(double)));
  for (double v : a) EXPECT_TRUE(std::isfinite(v));
}

TEST(Simulator, ResetReplaysBitwise) {
  SimConfig c;
  c.wind = WindPreset("paper_outdoor");
  Simulator sim(c);
  auto run = [&] {
    sim.Reset(3, LyingOnGround(c.airframe, 1.0));
    for (int k = 0; k < 1500; ++k) sim.Step({1.0, 1.0, 3.0, 3.0, 0.1, -0.1});
    return Fingerprint(sim);
  };
  const auto a = run();
  const auto b = run();
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
}

TEST(Simulator, NonFiniteCommandRejected) {
  Simulator sim(QuietConfig());
  EXPECT_THROW(sim.Step({0, 0, NAN, 0, 0, 0}), std::invalid_argument);
}

TEST(Simulator, TailContactDetectedWhenStandingOnTail) {
  SimConfig c = QuietConfig();
  Simulator sim(c);
  InitialCondition ic = HoverAt(Vector3d(0, 0, -c.airframe.wing.tail_from_cg - 0.01));
  sim.Reset(0, ic);
  bool tail = false;
  for (int k = 0; k < 100; ++k) {
    sim.Step({0, 0, 2.3, 2.3, 0, 0});
    tail = tail || sim.contacts().tail;
  }
  EXPECT_TRUE(tail);
}


// Lying on the ground under a symmetric load below lift-off (thrust, tilts at 1 rad) the
// aircraft must not turn: nothing breaks the left/right symmetry. With Bullet's single
// friction direction per contact it turned by 9e-4 rad in 2 s; and a command and its
// left/right mirror must give nearly mirrored yaws (they were +0.016 / -0.011 rad).
TEST(Simulator, OnTheGroundASymmetricLoadDoesNotTurnIt) {
  const SimConfig c = QuietConfig();
  Simulator a(c), b(c);
  a.set_sensors_enabled(false);
  b.set_sensors_enabled(false);
  const InitialCondition ic = LyingOnGround(c.airframe, 1.0);
  a.Reset(0, ic);
  b.Reset(0, ic);
  Simulator sym(c);
  sym.set_sensors_enabled(false);
  sym.Reset(0, ic);
  const ActuatorVector u{1.0, 0.9, 1.2, 1.0, 0.1, 0};
  const ActuatorVector um{u[1], u[0], u[3], u[2], u[5], u[4]};
  for (int k = 0; k < 2000; ++k) {
    sym.Step({1.0, 1.0, 1.0, 1.0, 0, 0});
    a.Step(u);
    b.Step(um);
  }
  ASSERT_GT(sym.contacts().points, 0);  // still lying on its contacts
  EXPECT_LT(std::abs(EulerZXYFromQuat(sym.state().q_WB).yaw), 1e-4);
  const double ya = EulerZXYFromQuat(a.state().q_WB).yaw, yb = EulerZXYFromQuat(b.state().q_WB).yaw;
  // Bullet's sequential-impulse solver visits the contact points in order, so the mirror is
  // not exact: +0.0020 / -0.0014 rad after 2 s with two friction directions.
  EXPECT_LT(std::abs(ya + yb), 1e-3) << ya << " " << yb;
}


// The rotors' gyroscopic torques, checked by what they must conserve: with the thrust and the
// reaction torque cancelled through the disturbance hook, only -(w x h) and the tilt-rate term
// act, so the angular momentum of body and rotors, L_W = R (I w + h), stays constant.
// Independent of the model's formula: L is computed from the state alone. A sign error in
// either term breaks it by orders of magnitude (checked: 179 % / 4e-2 N m s instead of 2 % /
// 2e-5 N m s).
Vector3d RotorMomentum(const SimConfig& c, const Simulator& sim, const ActuatorVector& u) {
  const auto& r = c.airframe.rotor;
  Vector3d h = Vector3d::Zero();
  for (int k = 0; k < 2; ++k) {
    const double spin = (k == 0 ? 1.0 : -1.0) * r.spin_left;
    h += r.rotor_inertia * sim.aero().RotorSpeed(u[kThrustL + k]) * spin *
         Vector3d(-std::sin(u[kTiltL + k]), 0, -std::cos(u[kTiltL + k]));
  }
  return h;
}

Vector3d TotalMomentum(const SimConfig& c, const Simulator& sim, const ActuatorVector& u) {
  const auto& m = c.airframe.mass;
  const BodyState& b = sim.state();
  const Vector3d Iw(m.ixx * b.w_B.x(), m.iyy * b.w_B.y(), m.izz * b.w_B.z());
  return b.q_WB * (Iw + RotorMomentum(c, sim, u));
}

TEST(Simulator, RotorGyroscopicTorquesConserveAngularMomentum) {
  SimConfig c = QuietConfig();
  c.sim.world.ground = false;
  // 1. Spinning body, fixed tilts: only -(w x h).
  {
    Simulator sim(c);
    sim.set_sensors_enabled(false);
    sim.force_options() = ForceOptions{false, false, false, true};  // rotor torques (and thrust)
    const ActuatorVector u{0.5, -0.5, 2.4, 2.4, 0, 0};
    InitialCondition ic = HoverAt(Vector3d(0, 0, -500));
    ic.actuators = u;
    ic.body.w_B = Vector3d(1.0, 2.0, -1.5);
    const Wrench w0 = sim.aero().Compute(BodyState{}, u, {}, Vector3d::Zero(), sim.force_options());
    sim.set_disturbance_B(Wrench{-w0.force_B, -w0.torque_B});
    sim.Reset(0, ic);
    const Vector3d L0 = TotalMomentum(c, sim, u);
    double worst = 0;
    for (int k = 0; k < 5000; ++k) {
      sim.Step(u);
      worst = std::max(worst, (TotalMomentum(c, sim, u) - L0).norm() / L0.norm());
    }
    // Bullet's implicit gyroscopic step is first-order dissipative (docs/model.md): a few %.
    EXPECT_LT(worst, 0.05);
  }
  // 2. Tilts swinging in opposition on a body at rest: the tilt-rate term.
  {
    Simulator sim(c);
    sim.set_sensors_enabled(false);
    sim.force_options() = ForceOptions{false, false, false, true};
    InitialCondition ic = HoverAt(Vector3d(0, 0, -500));
    ic.actuators = {0, 0, 2.4, 2.4, 0, 0};
    sim.Reset(0, ic);
    Actuators act;  // the simulator's actuator dynamics, followed alongside for the cancellation
    act.Reset(c.airframe, ic.actuators);
    const Vector3d L0 = TotalMomentum(c, sim, act.state());
    double worst = 0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * 1e-3;
      const ActuatorVector cmd{0.6 * std::sin(6 * t), -0.6 * std::sin(6 * t), 2.4, 2.4, 0, 0};
      act.Step(cmd, 1e-3);
      // The wrench without the gyroscopic terms (no rates), cancelled.
      const Wrench w0 = sim.aero().Compute(BodyState{}, act.state(), {}, Vector3d::Zero(), sim.force_options());
      sim.set_disturbance_B(Wrench{-w0.force_B, -w0.torque_B});
      sim.Step(cmd);
      ASSERT_EQ(sim.actuator_state()[kTiltL], act.state()[kTiltL]);
      worst = std::max(worst, (TotalMomentum(c, sim, act.state()) - L0).norm());
    }
    const double h_swing = RotorMomentum(c, sim, {0.6, -0.6, 2.4, 2.4, 0, 0}).norm();
    EXPECT_LT(worst, 1e-2 * h_swing) << worst;  // 1 % of the swing's momentum; 1.6e-5 N m s measured, a flipped sign 4.4e-2
  }
}

}  // namespace
}  // namespace tiltsitter
