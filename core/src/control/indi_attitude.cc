#include "tiltsitter/control/indi_attitude.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tiltsitter/control/effectiveness.h"
#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

Variant ParseVariant(const std::string& name) {
  if (name == "tre") return Variant::kTre;
  if (name == "e") return Variant::kE;
  if (name == "tr") return Variant::kTr;
  throw std::invalid_argument("unknown controller variant '" + name + "' (tre | e | tr)");
}

void ActuatorLimits(const ControllerParams& p, Variant v, ActuatorVector& umin, ActuatorVector& umax) {
  const auto& m = p.model;
  const double tilt = v == Variant::kE ? 0.0 : m.max_tilt;
  const double elev = v == Variant::kTr ? 0.0 : m.max_elevon;
  umin = {-tilt, -tilt, m.min_thrust, m.min_thrust, -elev, -elev};
  umax = {tilt, tilt, m.max_thrust, m.max_thrust, elev, elev};
}

IndiAttitude::IndiAttitude(const ControllerParams& p)
    : p_(p), variant_(ParseVariant(p.variant)), schedule_(p.schedule), dt_(1.0 / p.indi.rate) {
  gyro_filter_.Design(p.indi.filt_cutoff, p.indi.rate);
  act_filter_.Design(p.indi.filt_cutoff, p.indi.rate);
  // Per-update constants of the actuator model and the gains.
  a_servo_ = 1.0 - std::exp(-dt_ / p.model.servo_tau);
  a_motor_ = 1.0 - std::exp(-dt_ / p.model.motor_tau);
  const auto& ip = p.indi;
  rate_gain_ = Eigen::Vector3d(ip.ref_rate_p, ip.ref_rate_q, ip.ref_rate_r);
  err_over_rate_ = Eigen::Vector3d(ip.ref_err_p, ip.ref_err_q, ip.ref_err_r).cwiseQuotient(rate_gain_);
  max_rate_ = Eigen::Vector3d(ip.max_rate_p, ip.max_rate_q, ip.max_rate_r);
}

void IndiAttitude::Reset(const ActuatorVector& u, const Measurements& m) {
  u_model_ = u;
  u_cmd_ = u;
  act_filter_.Reset(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(u.data()));
  gyro_filter_.Reset(m.gyro_B);
  rate_prev_f_ = m.gyro_B;
  ang_acc_f_.setZero();
  rate_ref_.setZero();
  nu_.setZero();
  first_ = true;
  wls_ = WlsResult<6>{};
  saturated_.fill(false);
  const double pitch = EulerZXYFromQuat(m.q_WB_est).pitch;
  wt_ = schedule_.TiltWeight(pitch);
  we_ = schedule_.ElevonWeight(pitch);
}

ActuatorVector IndiAttitude::Update(const Measurements& m, const AttitudeSetpoint& sp) {
  const auto& mp = p_.model;
  const auto& ip = p_.indi;

  // Modelled actuator state: first order + rate limit driven by the last command.
  for (int i = 0; i < 6; ++i) {
    const bool motor = i == kThrustL || i == kThrustR;
    double du = (motor ? a_motor_ : a_servo_) * (u_cmd_[i] - u_model_[i]);
    if (!motor) du = std::clamp(du, -mp.servo_rate * dt_, mp.servo_rate * dt_);
    u_model_[i] += du;
  }
  const Eigen::Matrix<double, 6, 1> u_f =
      act_filter_.Update(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(u_model_.data()));

  // Filtered angular acceleration.
  const Eigen::Vector3d rate_f = gyro_filter_.Update(m.gyro_B);
  ang_acc_f_ = first_ ? Eigen::Vector3d::Zero() : Eigen::Vector3d((rate_f - rate_prev_f_) / dt_);
  rate_prev_f_ = rate_f;
  first_ = false;

  // Attitude error (vector part of the error quaternion, as the firmware) -> rates -> accelerations.
  if (sp.rate_mode) {
    rate_ref_ = sp.rate_B;
  } else {
    Eigen::Quaterniond q_err = m.q_WB_est.conjugate() * sp.q_WB;
    if (q_err.w() < 0) q_err.coeffs() = -q_err.coeffs();
    rate_ref_ = err_over_rate_.cwiseProduct(q_err.vec()) + sp.rate_B;
  }
  rate_ref_ = rate_ref_.cwiseMax(-max_rate_).cwiseMin(max_rate_);
  const Eigen::Vector3d acc_ref = rate_gain_.cwiseProduct(rate_ref_ - m.gyro_B);

  // Weights scheduled on pitch (table lookup, then first-order smoothing).
  const double pitch = EulerZXYFromQuat(m.q_WB_est).pitch;
  double wt_target = schedule_.TiltWeight(pitch), we_target = schedule_.ElevonWeight(pitch);
  if (variant_ == Variant::kE) {  // the paper's comparison: tilt very expensive, elevons free
    wt_target = 1e5;
    we_target = p_.schedule.w_min;
  } else if (variant_ == Variant::kTr) {
    wt_target = p_.schedule.w_min;
    we_target = 1e5;
  }
  wt_ += p_.schedule.smoothing * (wt_target - wt_);
  we_ += p_.schedule.smoothing * (we_target - we_);
  if (variant_ != Variant::kTre) {
    wt_ = wt_target;
    we_ = we_target;
  }

  ActuatorVector u0;
  for (int i = 0; i < 6; ++i) u0[i] = u_f(i);
  G_ = IndiEffectiveness(mp, p_.elevon_eff, u0, pitch, m.airspeed, m.airspeed_valid);
  nu_.head<3>() = acc_ref - ang_acc_f_;
  nu_(3) = sp.thrust_z - SpecificThrust(mp, u0);

  ActuatorVector umin, umax;
  ActuatorLimits(p_, variant_, umin, umax);
  WlsProblem<6, 4> prob;
  prob.G = G_;
  prob.v = nu_;
  prob.wv = Eigen::Vector4d(ip.wv[0], ip.wv[1], ip.wv[2], ip.wv[3]);
  prob.wu << wt_, wt_, ip.wu_thrust, ip.wu_thrust, we_, we_;
  prob.gamma = ip.gamma;
  for (int i = 0; i < 6; ++i) {
    prob.umin(i) = umin[i] - u0[i];
    prob.umax(i) = umax[i] - u0[i];
    // Preferred: tilt and elevons back to neutral, thrust where it is.
    const bool motor = i == kThrustL || i == kThrustR;
    prob.up(i) = std::clamp(motor ? 0.0 : -u0[i], prob.umin(i), prob.umax(i));
    if (prob.umin(i) > prob.umax(i)) prob.umin(i) = prob.umax(i);  // filtered state outside new limits
  }
  wls_ = SolveWls<6, 4>(prob, ip.wls_max_iter, &wls_);
  for (int i = 0; i < 6; ++i) {
    u_cmd_[i] = std::clamp(u0[i] + wls_.u(i), umin[i], umax[i]);
    const double span = umax[i] - umin[i];
    saturated_[i] = span > 0 && (u_cmd_[i] <= umin[i] + 1e-6 * span || u_cmd_[i] >= umax[i] - 1e-6 * span);
  }
  return u_cmd_;
}

}  // namespace tiltsitter
