#include "tiltsitter/envs/action_mode.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tiltsitter/control/effectiveness.h"
#include "tiltsitter/model/actuators.h"

namespace tiltsitter::envs {

// ---------------------------------------------------------------- actuators

void ActuatorsMode::Reset(const Simulator& sim, const Task& task) { command_ = sim.actuator_state(); }

void ActuatorsMode::SetAction(const float* action, const Simulator& sim, const TaskTarget& target) {
  const Airframe& a = sim.config().airframe;
  const ActuatorVector lo = ActuatorLower(a), hi = ActuatorUpper(a);
  for (int i = 0; i < kNumActuators; ++i) {
    command_[i] = lo[i] + 0.5 * (static_cast<double>(action[i]) + 1.0) * (hi[i] - lo[i]);
  }
}

bool ActuatorsMode::ActionFromActuators(const ActuatorVector& u, const Simulator& sim, float* action) const {
  const Airframe& a = sim.config().airframe;
  const ActuatorVector lo = ActuatorLower(a), hi = ActuatorUpper(a);
  for (int i = 0; i < kNumActuators; ++i) {
    const double x = 2.0 * (u[i] - lo[i]) / (hi[i] - lo[i]) - 1.0;
    action[i] = static_cast<float>(x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x));
  }
  return true;
}

// ---------------------------------------------------------------- scalings

double ScaleThrust(float a) { return kGravity * (1.0 + static_cast<double>(a)); }

double ScalePitch(float a, const GuidanceParams& g) {
  const double x = a;
  return x < 0.0 ? -x * g.max_pitch_down : x * g.max_pitch_up;
}

void ControlClock::Configure(const SimConfig& config) {
  every_ = ControlEvery(config);
  k_ = 0;
}

namespace {

// The controller's constructor parses the variant; say which setting is wrong.
void CheckVariant(const ControllerParams& p) {
  try {
    ParseVariant(p.variant);
  } catch (const std::invalid_argument&) {
    throw ConfigError("controller.variant = '" + p.variant + "': must be 'tre', 'e' or 'tr'");
  }
}

}  // namespace

// ---------------------------------------------------------------- rates, attitude

IndiAttitudeMode::IndiAttitudeMode(const SimConfig& config, bool rate_mode)
    : params_(config.controller), rate_mode_(rate_mode) {
  CheckVariant(params_);
  clock_.Configure(config);
  att_.emplace(params_);
}

void IndiAttitudeMode::Reset(const Simulator& sim, const Task& task) {
  const Measurements& m = sim.measurements();
  clock_.Reset();
  att_.emplace(params_);
  att_->Reset(sim.actuator_state(), m);
  cmd_ = sim.actuator_state();
  // Until the first action: hold the attitude (rates zero) at hover thrust.
  sp_ = AttitudeSetpoint{};
  sp_.rate_mode = rate_mode_;
  sp_.q_WB = m.q_WB_est;
  sp_.thrust_z = kGravity;
}

void IndiAttitudeMode::SetAction(const float* action, const Simulator& sim, const TaskTarget& target) {
  const IndiParams& ip = params_.indi;
  const GuidanceParams& gp = params_.guidance;
  sp_.thrust_z = ScaleThrust(action[3]);
  if (rate_mode_) {
    sp_.rate_B = Vector3d(action[0] * ip.max_rate_p, action[1] * ip.max_rate_q, action[2] * ip.max_rate_r);
  } else {
    EulerZXY e;
    e.roll = action[0] * gp.max_roll;
    e.pitch = ScalePitch(action[1], gp);
    e.yaw = action[2] * kPi;
    sp_.q_WB = QuatFromEulerZXY(e);
    sp_.rate_B.setZero();
  }
}

ActuatorVector IndiAttitudeMode::Command(const Simulator& sim, const TaskTarget& target) {
  if (clock_.Tick()) cmd_ = att_->Update(sim.measurements(), sp_);
  return cmd_;
}

// ---------------------------------------------------------------- velocity

VelocityMode::VelocityMode(const SimConfig& config, bool with_heading)
    : params_(config.controller), with_heading_(with_heading) {
  CheckVariant(params_);
  clock_.Configure(config);
  guid_.emplace(params_);
  att_.emplace(params_);
}

void VelocityMode::Reset(const Simulator& sim, const Task& task) {
  const Measurements& m = sim.measurements();
  const ActuatorVector& u = sim.actuator_state();
  clock_.Reset();
  guid_.emplace(params_);
  att_.emplace(params_);
  // The INS starts from the true state (the autopilot's GPS-aligned INS at arming).
  guid_->Reset(m, sim.state().p_W, sim.state().v_W, SpecificThrust(params_.model, u));
  att_->Reset(u, m);
  cmd_ = u;
  sp_ = GuidanceSetpoint{};
  sp_.mode = GuidanceSetpoint::Mode::kVelocity;
  sp_.hold_altitude = false;
  sp_.heading_free = !with_heading_;
  sp_.heading = std::numeric_limits<double>::quiet_NaN();  // until the first action: hold the heading
}

void VelocityMode::SetAction(const float* action, const Simulator& sim, const TaskTarget& target) {
  const GuidanceParams& gp = params_.guidance;
  sp_.v_W = Vector3d(action[0] * gp.max_airspeed, action[1] * gp.max_airspeed, action[2] * gp.max_vz);
  if (with_heading_) sp_.heading = action[3] * kPi;
}

ActuatorVector VelocityMode::Command(const Simulator& sim, const TaskTarget& target) {
  if (clock_.Tick()) {
    const Measurements& m = sim.measurements();
    const AttitudeSetpoint att_sp = guid_->Update(m, sp_, SpecificThrust(params_.model, att_->modelled_actuators()));
    cmd_ = att_->Update(m, att_sp);
  }
  return cmd_;
}

// ---------------------------------------------------------------- residual

ResidualMode::ResidualMode(const SimConfig& config, double residual_scale)
    : params_(config.controller), scale_(residual_scale) {
  if (!(residual_scale > 0.0 && residual_scale <= 2.0)) {
    throw ConfigError("residual_scale = " + std::to_string(residual_scale) + ": must be in (0, 2]");
  }
  CheckVariant(params_);
  clock_.Configure(config);
}

void ResidualMode::Reset(const Simulator& sim, const Task& task) {
  const BaselineMission mission = task.Baseline(sim);
  ControllerParams p = params_;
  if (mission.cruise_airspeed > 0) p.guidance.max_airspeed = mission.cruise_airspeed;
  const BodyState& s = sim.state();
  const ActuatorVector& u = sim.actuator_state();
  clock_.Reset();
  fm_.emplace(p, mission.plan);
  // As RunFlight: the INS at arming knows the true start; on the ground the spool-up starts at once.
  fm_->Reset(sim.measurements(), u, mission.on_ground, s.p_W, s.v_W, 0.0);
  const Airframe& a = sim.config().airframe;
  lo_ = ActuatorLower(a);
  hi_ = ActuatorUpper(a);
  residual_.fill(0.0);
  base_ = u;
  cmd_ = u;
}

void ResidualMode::SetAction(const float* action, const Simulator& sim, const TaskTarget& target) {
  for (int i = 0; i < kNumActuators; ++i) residual_[i] = scale_ * 0.5 * (hi_[i] - lo_[i]) * action[i];
}

ActuatorVector ResidualMode::Command(const Simulator& sim, const TaskTarget& target) {
  if (clock_.Tick()) {
    base_ = fm_->Update(sim.measurements());
    for (int i = 0; i < kNumActuators; ++i) cmd_[i] = std::clamp(base_[i] + residual_[i], lo_[i], hi_[i]);
  }
  return cmd_;
}

// ---------------------------------------------------------------- factory

const std::vector<std::string>& AvailableActionModes() {
  static const std::vector<std::string> modes = {"actuators", "rates",           "attitude",
                                                 "velocity",  "velocity_heading", "residual"};
  return modes;
}

std::unique_ptr<ActionMode> MakeActionMode(std::string_view name, const SimConfig& config, double residual_scale) {
  if (name == "actuators") return std::make_unique<ActuatorsMode>();
  if (name == "rates") return std::make_unique<IndiAttitudeMode>(config, true);
  if (name == "attitude") return std::make_unique<IndiAttitudeMode>(config, false);
  if (name == "velocity") return std::make_unique<VelocityMode>(config, false);
  if (name == "velocity_heading") return std::make_unique<VelocityMode>(config, true);
  if (name == "residual") return std::make_unique<ResidualMode>(config, residual_scale);
  std::string available;
  for (const auto& m : AvailableActionModes()) available += (available.empty() ? "'" : ", '") + m + "'";
  throw ConfigError("action_mode = '" + std::string(name) + "': unknown; available modes: " + available);
}

}  // namespace tiltsitter::envs
