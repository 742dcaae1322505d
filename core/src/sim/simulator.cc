#include "tiltsitter/sim/simulator.h"

#include <cmath>
#include <stdexcept>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter {

void SimParams::Visit(ParamVisitor& v) {
  v.BeginSection("sim", "Physics step and ground contact");
  v.Real(Spec("physics_dt", "s", "convention", "fixed Bullet step", Range{1e-5, 0.02, false, false}), physics_dt);
  v.Real(Spec("ground_friction", "-", "estimate", "ground friction (combined = ground * body)",
              Range::Closed(0, 2)), world.ground_friction);
  v.Real(Spec("body_friction", "-", "estimate", "wing and tail skid friction", Range::Closed(0, 2)),
         world.body_friction);
  v.Real(Spec("restitution", "-", "estimate", "contact restitution", Range::Closed(0, 1)), world.restitution);
  v.EndSection();
}

void SimConfig::Visit(ParamVisitor& v) {
  airframe.Visit(v);
  sensors.Visit(v);
  sim.Visit(v);
  wind.Visit(v);
  controller.Visit(v);
}

InitialCondition LyingOnGround(const Airframe& a, double tilt, double yaw) {
  InitialCondition ic;
  ic.body.q_WB = QuatFromEulerZXY({0.0, -kPi / 2, yaw});
  // Belly (x_B) down: the CG sits half a thickness (plus margin) above the ground.
  const double h = 0.5 * a.wing.thickness_ratio * a.wing.root_chord + a.wing.collision_margin;
  ic.body.p_W = Vector3d(0, 0, -h);
  ic.actuators = {tilt, tilt, 0, 0, 0, 0};
  return ic;
}

InitialCondition HoverAt(const Vector3d& p_W, double yaw) {
  InitialCondition ic;
  ic.body.p_W = p_W;
  ic.body.q_WB = QuatFromEulerZXY({0.0, 0.0, yaw});
  return ic;
}

Simulator::Simulator(const SimConfig& config) : config_(config), aero_(config.airframe) {
  Validate(config_, "<simulator config>");
  Reset(0, HoverAt(Vector3d(0, 0, -10)));
}

Simulator::~Simulator() = default;

void Simulator::Reset(std::uint64_t seed, const InitialCondition& ic) {
  seed_ = seed;
  // A fresh world per reset: no contact cache or solver state survives, so a
  // reset with the same seed replays bitwise.
  world_ = std::make_unique<BulletWorld>(config_.airframe, config_.sim.world);
  world_->SetState(ic.body);
  state_ = world_->state();
  actuators_.Reset(config_.airframe, ic.actuators);
  wind_.Reset(config_.wind, seed);
  sensors_.Reset(config_.sensors, seed);
  wrench_ = Wrench{};
  accel_W_ = Vector3d(0, 0, 0);
  contacts_ = ContactInfo{};
  time_ = 0;
  steps_ = 0;
  if (sensors_enabled_) {
    SensorTruth truth{state_, accel_W_, v_air_B()};
    sensors_.Update(truth, time_);
  }
}

Vector3d Simulator::v_air_B() const { return state_.q_WB.conjugate() * (state_.v_W - wind_.wind_W()); }

void Simulator::Step(const ActuatorVector& command) {
  for (double c : command) {
    if (!std::isfinite(c)) throw std::invalid_argument("Simulator::Step: non-finite actuator command");
  }
  const double dt = config_.sim.physics_dt;
  actuators_.Step(command, dt);                          // actuate
  if (wind_enabled_) wind_.Step(dt);                     // wind
  wrench_ = aero_.Compute(state_, actuators_.state(), actuators_.rate(), wind_.wind_W(),
                          force_options_);               // forces
  const Vector3d v_prev = state_.v_W;
  world_->Step(wrench_, dt);                             // integrate
  state_ = world_->state();                              // observe
  contacts_ = world_->contacts();
  accel_W_ = (state_.v_W - v_prev) / dt;
  time_ = static_cast<double>(++steps_) * dt;
  if (sensors_enabled_) {                                // measure (for the next control step)
    SensorTruth truth{state_, accel_W_, v_air_B()};
    sensors_.Update(truth, time_);
  }
}

}  // namespace tiltsitter
