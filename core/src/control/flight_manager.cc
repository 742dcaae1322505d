#include "tiltsitter/control/flight_manager.h"

#include <algorithm>
#include <cmath>

#include "tiltsitter/control/effectiveness.h"
#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

const char* PhaseName(Phase p) {
  switch (p) {
    case Phase::kGround: return "ground";
    case Phase::kSpool: return "spool";
    case Phase::kPivotTakeoff: return "pivot_takeoff";
    case Phase::kFlight: return "flight";
    case Phase::kPivotLanding: return "pivot_landing";
    case Phase::kDisarmed: return "disarmed";
  }
  return "?";
}

FlightManager::FlightManager(const ControllerParams& p, FlightPlan plan)
    : p_(p),
      variant_(ParseVariant(p.variant)),
      att_(p),
      guid_(p),
      nav_(p, std::move(plan)),
      pivot_(p),
      dt_(1.0 / p.indi.rate) {}

void FlightManager::Enter(Phase to, double t, std::string reason) {
  events_.push_back(PhaseEvent{t, phase_, to, std::move(reason)});
  phase_ = to;
  t_phase_ = t;
}

void FlightManager::Reset(const Measurements& m, const ActuatorVector& u, bool on_ground,
                          const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W, double arm_time) {
  events_.clear();
  arm_time_ = arm_time;
  rest_since_ = -1;
  cmd_ = u;
  guid_.Reset(m, p_W, v_W, SpecificThrust(p_.model, u));
  att_.Reset(u, m);
  att_sp_ = AttitudeSetpoint{};
  att_sp_.q_WB = m.q_WB_est;
  att_sp_.thrust_z = SpecificThrust(p_.model, u);
  guid_sp_ = GuidanceSetpoint{};
  guid_sp_.p_W = p_W;
  if (on_ground) {
    phase_ = Phase::kGround;
    t_phase_ = m.t;
    theta_d_ = EulerZXYFromQuat(m.q_WB_est).pitch;
  } else {
    phase_ = Phase::kFlight;
    t_phase_ = m.t;
    nav_.Start(p_W, m.t);
  }
}

ActuatorVector FlightManager::PivotCommand(const Measurements& m, double theta_target) {
  const double theta = EulerZXYFromQuat(m.q_WB_est).pitch;
  const double q = m.gyro_B.y();
  // theta_d: a step to the target, or a ramp at ramp_rate.
  double theta_d_dot = 0;
  if (p_.pivot.ramp_rate > 0) {
    const double step = p_.pivot.ramp_rate * dt_;
    const double d = std::clamp(theta_target - theta_d_, -step, step);
    theta_d_dot = std::abs(theta_target - theta_d_) > step ? (d > 0 ? 1 : -1) * p_.pivot.ramp_rate : 0.0;
    theta_d_ += d;
  } else {
    theta_d_ = theta_target;
  }
  pivot_out_ = pivot_.Update(theta, q, theta_d_, theta_d_dot);
  const double t_each = 0.5 * pivot_out_.thrust_total;
  return {pivot_out_.tilt, pivot_out_.tilt, t_each, t_each, 0.0, 0.0};
}

ActuatorVector FlightManager::Update(const Measurements& m) {
  const double t = m.t;
  const double theta = EulerZXYFromQuat(m.q_WB_est).pitch;
  switch (phase_) {
    case Phase::kGround:
      cmd_ = {0, 0, 0, 0, 0, 0};
      if (t >= arm_time_) Enter(Phase::kSpool, t, "armed");
      break;
    case Phase::kSpool: {
      // Rotors to the maximum tilt, thrust ramped up to the pivot equilibrium.
      const double frac = p_.pivot.spool_time > 0 ? std::min(1.0, (t - t_phase_) / p_.pivot.spool_time) : 1.0;
      const double t_eq = p_.model.mass * kGravity * p_.pivot.l2 / p_.pivot.l1;
      const double tilt = p_.model.max_tilt;
      cmd_ = {tilt, tilt, 0.5 * frac * t_eq, 0.5 * frac * t_eq, 0, 0};
      theta_d_ = theta;
      if (frac >= 1.0) {
        Enter(Phase::kPivotTakeoff, t, "spooled up");
        pivot_.Reset(m.gyro_B.y());
      }
      break;
    }
    case Phase::kPivotTakeoff: {
      cmd_ = PivotCommand(m, p_.pivot.theta_ref_takeoff);
      if (std::abs(theta - p_.pivot.theta_ref_takeoff) <= p_.pivot.handover_pitch &&
          std::abs(m.gyro_B.y()) < p_.pivot.handover_rate) {
        Enter(Phase::kFlight, t, "upright: hand-over to INDI");
        // Start the inner loop from the pivot command and hold the current position.
        att_.Reset(cmd_, m);
        guid_.Reset(m, guid_.ins().p_W(), guid_.ins().v_W(), SpecificThrust(p_.model, cmd_));
        nav_.Start(guid_.ins().p_W(), t);
      } else {
        // Keep the navigation filter running during the pivot.
        guid_.Update(m, guid_sp_, SpecificThrust(p_.model, cmd_));
      }
      break;
    }
    case Phase::kFlight: {
      const Eigen::Vector3d p = guid_.ins().p_W(), v = guid_.ins().v_W();
      guid_sp_ = nav_.Update(p, v, guid_.wind_estimate(), t);
      att_sp_ = guid_.Update(m, guid_sp_, SpecificThrust(p_.model, att_.modelled_actuators()));
      cmd_ = att_.Update(m, att_sp_);
      const Leg* leg = nav_.leg();
      const bool landing_leg = leg != nullptr && leg->kind == Leg::Kind::kLand;
      if (landing_leg && m.lidar_valid && m.lidar_range < p_.pivot.landing_height &&
          variant_ != Variant::kE) {
        Enter(Phase::kPivotLanding, t, "LiDAR below the landing height");
        theta_d_ = theta;
        pivot_.Reset(m.gyro_B.y());
      }
      break;
    }
    case Phase::kPivotLanding: {
      cmd_ = PivotCommand(m, p_.pivot.theta_ref_landing);
      guid_.Update(m, guid_sp_, SpecificThrust(p_.model, cmd_));
      const bool low = theta <= p_.pivot.rest_pitch;
      const bool still = std::abs(m.gyro_B.y()) < 0.2 && m.gyro_B.norm() < 0.3;
      if (low && still) {
        if (rest_since_ < 0) rest_since_ = t;
        if (t - rest_since_ > 0.5) Enter(Phase::kDisarmed, t, "at rest on the ground");
      } else {
        rest_since_ = -1;
      }
      break;
    }
    case Phase::kDisarmed:
      cmd_ = {0, 0, 0, 0, 0, 0};
      break;
  }
  return cmd_;
}

}  // namespace tiltsitter
