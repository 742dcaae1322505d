#include "tiltsitter/sim/simulator.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter {

void SimParams::Visit(ParamVisitor& v) {
  v.BeginSection("sim", "Physics step, ground contact and divergence bounds");
  v.Real(Spec("physics_dt", "s", "convention", "fixed Bullet step", Range{1e-5, 0.02, false, false}), physics_dt);
  v.Real(Spec("ground_friction", "-", "estimate", "ground friction (combined = ground * body)",
              Range::Closed(0, 2)), world.ground_friction);
  v.Real(Spec("body_friction", "-", "estimate", "wing and tail skid friction", Range::Closed(0, 2)),
         world.body_friction);
  v.Real(Spec("restitution", "-", "estimate", "contact restitution", Range::Closed(0, 1)), world.restitution);
  v.Real(Spec("max_speed", "m/s", "convention", "divergence bound on |v_W| (about 4x the top speed)",
              Range::Positive()), max_speed);
  v.Real(Spec("max_body_rate", "rad/s", "convention",
              "divergence bound on |w_B| (ground impacts below ~30 m/s stay under it)", Range::Positive()),
         max_body_rate);
  v.Real(Spec("max_distance", "m", "convention", "divergence bound on |p_W|", Range::Positive()), max_distance);
  v.Real(Spec("max_position_jump", "m", "convention",
              "divergence bound on |dp - v dt| in one step (Bullet's penetration push-out)", Range::Positive()),
         max_position_jump);
  v.EndSection();
}

const char* DivergenceName(Divergence d) {
  switch (d) {
    case Divergence::kNone: return "none";
    case Divergence::kNanWind: return "nan_wind";
    case Divergence::kNanWrench: return "nan_wrench";
    case Divergence::kNanState: return "nan_state";
    case Divergence::kPhysicsBlowup: return "physics_blowup";
    case Divergence::kOutOfBounds: return "out_of_bounds";
    case Divergence::kOverspeed: return "overspeed";
    case Divergence::kOverrate: return "overrate";
  }
  return "unknown";
}

namespace {

bool Finite(const BodyState& s) {
  return s.p_W.allFinite() && s.v_W.allFinite() && s.q_WB.coeffs().allFinite() && s.w_B.allFinite();
}
bool Finite(const Wrench& w) { return w.force_B.allFinite() && w.torque_B.allFinite(); }

// "<what> = <value> > <bound>" with enough digits to reproduce the bound check.
std::string Exceeds(const char* what, double value, double bound) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s = %.9g > %.9g", what, value, bound);
  return buf;
}

}  // namespace

void SimConfig::Visit(ParamVisitor& v) {
  airframe.Visit(v);
  sensors.Visit(v);
  sim.Visit(v);
  wind.Visit(v);
  controller.Visit(v);
  // The controller runs every whole number of physics steps, and its filters, integrators and
  // references take dt = 1 / rate: a rate that is no whole fraction of the physics rate would
  // run it at another rate than it assumes.
  const double steps = PhysicsStepsPerControl(controller.indi.rate, sim.physics_dt);
  v.Rule(std::isfinite(steps) && steps >= 1.0 - 1e-9 && std::abs(steps - std::round(steps)) <= 1e-9 * steps,
         "controller.indi.rate, sim.physics_dt",
         "rate = " + ShortestDecimal(controller.indi.rate) + " Hz and physics_dt = " + ShortestDecimal(sim.physics_dt) +
             " s give " + ShortestDecimal(steps) +
             " physics steps per control step: must be a whole number >= 1 (the controller runs every whole "
             "number of physics steps and assumes dt = 1 / rate)");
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
  const BodyState& b = ic.body;
  if (!Finite(b)) throw std::invalid_argument("Simulator::Reset: non-finite initial body state");
  for (double u : ic.actuators) {
    if (!std::isfinite(u)) throw std::invalid_argument("Simulator::Reset: non-finite initial actuator state");
  }
  if (!(b.q_WB.norm() > 0)) throw std::invalid_argument("Simulator::Reset: zero initial quaternion");
  seed_ = seed;
  divergence_ = Divergence::kNone;
  divergence_detail_.clear();
  // A fresh world per reset: no contact cache or solver state survives, so a
  // reset with the same seed replays bitwise.
  world_ = std::make_unique<BulletWorld>(config_.airframe, config_.sim.world);
  world_->SetState(b);
  state_ = world_->state();
  actuators_.Reset(config_.airframe, ic.actuators);
  wind_.Reset(config_.wind, seed);
  sensors_.Reset(config_.sensors, seed);
  wrench_ = Wrench{};
  accel_W_ = Vector3d(0, 0, 0);
  contacts_ = ContactInfo{};
  time_ = 0;
  steps_ = 0;
  wind_W_ = wind_.WindAt(-state_.p_W.z());  // at the CG's height above the ground (z_W = 0)
  if (!wind_W_.allFinite()) {
    wind_W_ = Vector3d::Zero();
    return Diverge(Divergence::kNanWind, "wind_W is not finite at t = 0");
  }
  std::string detail;
  if (const Divergence d = Check(nullptr, state_, contacts_, detail); d != Divergence::kNone) {
    return Diverge(d, "initial condition: " + detail);
  }
  if (sensors_enabled_) {
    SensorTruth truth{state_, accel_W_, v_air_B()};
    sensors_.Update(truth, time_);
  }
}

Vector3d Simulator::v_air_B() const { return state_.q_WB.conjugate() * (state_.v_W - wind_W_); }

Divergence Simulator::Check(const BodyState* prev, const BodyState& next, const ContactInfo& contacts,
                            std::string& detail) const {
  const SimParams& p = config_.sim;
  if (!Finite(next) || !std::isfinite(contacts.normal_force)) {
    detail = "Bullet returned a non-finite state or contact force";
    return Divergence::kNanState;
  }
  if (prev) {
    // Bullet integrates p += v_new dt; only the penetration push-out adds to it.
    const double jump = (next.p_W - prev->p_W - next.v_W * p.physics_dt).norm();
    if (jump > p.max_position_jump) {
      detail = Exceeds("|dp - v dt| (m)", jump, p.max_position_jump);
      return Divergence::kPhysicsBlowup;
    }
  }
  if (const double d = next.p_W.norm(); d > p.max_distance) {
    detail = Exceeds("|p_W| (m)", d, p.max_distance);
    return Divergence::kOutOfBounds;
  }
  if (const double v = next.v_W.norm(); v > p.max_speed) {
    detail = Exceeds("|v_W| (m/s)", v, p.max_speed);
    return Divergence::kOverspeed;
  }
  if (const double w = next.w_B.norm(); w > p.max_body_rate) {
    detail = Exceeds("|w_B| (rad/s)", w, p.max_body_rate);
    return Divergence::kOverrate;
  }
  return Divergence::kNone;
}

void Simulator::Diverge(Divergence d, std::string detail) {
  divergence_ = d;
  divergence_detail_ = std::string(DivergenceName(d)) + ": " + detail;
}

void Simulator::DivergeInStep(Divergence d, const std::string& detail) {
  char when[96];
  std::snprintf(when, sizeof when, " in step %lld (t = %.6f s)", static_cast<long long>(steps_ + 1),
                static_cast<double>(steps_ + 1) * config_.sim.physics_dt);
  Diverge(d, detail + when);
}

void Simulator::Step(const ActuatorVector& command) {
  for (double c : command) {
    if (!std::isfinite(c)) throw std::invalid_argument("Simulator::Step: non-finite actuator command");
  }
  if (diverged()) return;  // terminal until Reset
  const double dt = config_.sim.physics_dt;
  const Actuators actuators_prev = actuators_;           // restored if this step diverges
  actuators_.Step(command, dt);                          // actuate
  if (wind_enabled_) wind_.Step(dt);                     // wind
  const Vector3d wind_W = wind_.WindAt(-state_.p_W.z());  // at the CG's height, before the step
  if (!wind_W.allFinite()) {
    actuators_ = actuators_prev;
    return DivergeInStep(Divergence::kNanWind, "wind_W is not finite");
  }
  Wrench wrench = aero_.Compute(state_, actuators_.state(), actuators_.rate(), wind_W,
                                force_options_);         // forces
  wrench += disturbance_B_;
  if (!Finite(wrench)) {
    actuators_ = actuators_prev;
    return DivergeInStep(Divergence::kNanWrench, "the force model returned a non-finite wrench");
  }
  world_->Step(wrench, dt);                              // integrate
  const BodyState next = world_->state();                // observe
  const ContactInfo contacts = world_->contacts();
  std::string detail;
  if (const Divergence d = Check(&state_, next, contacts, detail); d != Divergence::kNone) {
    // The world is left as Bullet made it; it is never stepped again before Reset.
    actuators_ = actuators_prev;
    return DivergeInStep(d, detail);
  }
  accel_W_ = (next.v_W - state_.v_W) / dt;
  state_ = next;
  contacts_ = contacts;
  wrench_ = wrench;
  wind_W_ = wind_W;
  time_ = static_cast<double>(++steps_) * dt;
  if (sensors_enabled_) {                                // measure (for the next control step)
    SensorTruth truth{state_, accel_W_, v_air_B()};
    sensors_.Update(truth, time_);
  }
}

}  // namespace tiltsitter
