#include "tiltsitter/control/indi_guidance.h"

#include <algorithm>
#include <cmath>

namespace tiltsitter {

namespace {

Eigen::Vector3d ClampNorm(const Eigen::Vector3d& v, double max) {
  const double n = v.norm();
  return n > max ? Eigen::Vector3d(v * (max / n)) : v;
}

}  // namespace

IndiGuidance::IndiGuidance(const ControllerParams& p)
    : p_(p), dt_(1.0 / p.indi.rate), ins_(p.indi.rate), wind_est_(p.guidance) {
  accel_filter_.Design(p.guidance.accel_cutoff, p.indi.rate);
  state_filter_.Design(p.guidance.accel_cutoff, p.indi.rate);
  lift_filter_.Design(p.guidance.accel_cutoff, p.indi.rate);
  airspeed_filter_.Design(p.guidance.airspeed_cutoff, p.indi.rate);
}

void IndiGuidance::Reset(const Measurements& m, const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
                         double thrust_z) {
  ins_.Reset(p_W, v_W);
  const EulerZXY e = EulerZXYFromQuat(m.q_WB_est);
  const Eigen::Vector3d a_W = m.q_WB_est * m.accel_B + Eigen::Vector3d(0, 0, kGravity);
  accel_filter_.Reset(a_W);
  state_filter_.Reset(Eigen::Vector3d(e.roll, e.pitch, thrust_z));
  wind_est_.Reset();
  lift_ = 0;
  lift_filter_.Reset(Eigen::Matrix<double, 1, 1>::Zero());
  airspeed_f_ = m.airspeed_valid ? m.airspeed : 0.0;
  airspeed_filter_.Reset(Eigen::Matrix<double, 1, 1>(airspeed_f_));
  euler_sp_ = e;
  a_ref_.setZero();
  v_sp_.setZero();
  wls_ = WlsResult<3>{};
}

AttitudeSetpoint IndiGuidance::Update(const Measurements& m, const GuidanceSetpoint& sp, double thrust_z) {
  const auto& gp = p_.guidance;
  ins_.Update(m);
  const Eigen::Vector3d& p = ins_.p_W();
  const Eigen::Vector3d& v = ins_.v_W();
  const EulerZXY e = EulerZXYFromQuat(m.q_WB_est);
  const Eigen::Matrix3d R = m.q_WB_est.toRotationMatrix();

  // Filtered acceleration and the states it corresponds to (same filter: INDI).
  const Eigen::Vector3d a_W = R * m.accel_B + Eigen::Vector3d(0, 0, kGravity);
  const Eigen::Vector3d a_f = accel_filter_.Update(a_W);
  // Unwrap pitch relative to the filter state before filtering.
  const Eigen::Vector3d st_prev = state_filter_.output();
  const double pitch_unwrapped = st_prev(1) + WrapPi(e.pitch - st_prev(1));
  const Eigen::Vector3d st = state_filter_.Update(Eigen::Vector3d(e.roll, pitch_unwrapped, thrust_z));
  const double phi = st(0), theta = st(1), tz = st(2);
  // Specific lift along -x_B from the measured specific force (thrust acts along -z_B only).
  lift_ = std::max(0.0, lift_filter_.Update(Eigen::Matrix<double, 1, 1>(-m.accel_B.x()))(0));

  const double V = m.airspeed_valid ? m.airspeed : 0.0;
  const bool fwd = m.airspeed_valid && V > gp.fwd_airspeed;
  airspeed_f_ = airspeed_filter_.Update(Eigen::Matrix<double, 1, 1>(V))(0);
  // Wind: each new valid pitot reading is a measurement along the nose (-z_B).
  wind_est_.Predict(dt_);
  if (m.airspeed_valid && m.airspeed_updated) wind_est_.Update(-R.col(2), v, m.airspeed);
  const Eigen::Vector3d& wind = wind_est_.wind_W();

  // PD -> acceleration reference.
  Eigen::Vector3d v_sp;
  if (sp.mode == GuidanceSetpoint::Mode::kPosition) {
    Eigen::Vector3d e_p = sp.p_W - p;
    Eigen::Vector3d vh(gp.pos_gain * e_p.x(), gp.pos_gain * e_p.y(), 0.0);
    vh = ClampNorm(vh, gp.max_speed_hover) + Eigen::Vector3d(sp.v_W.x(), sp.v_W.y(), 0.0);
    v_sp = vh;
    v_sp.z() = sp.v_W.z() + gp.pos_gainz * e_p.z();
  } else {
    v_sp = sp.v_W;
    if (sp.hold_altitude) v_sp.z() = sp.v_W.z() + gp.pos_gainz * (sp.p_W.z() - p.z());
  }
  v_sp.z() = std::clamp(v_sp.z(), -gp.max_vz, gp.max_vz);
  v_sp_ = v_sp;
  Eigen::Vector3d a_ref(gp.speed_gain * (v_sp.x() - v.x()), gp.speed_gain * (v_sp.y() - v.y()),
                        gp.speed_gainz * (v_sp.z() - v.z()));
  // Reference limits: the horizontal PD demand (hover, position holds, the start of a stop from
  // cruise) to max_accel_h, keeping its direction; the vertical one to max_accel_v.
  {
    const double ah = std::hypot(a_ref.x(), a_ref.y());
    if (ah > gp.max_accel_h) {
      a_ref.x() *= gp.max_accel_h / ah;
      a_ref.y() *= gp.max_accel_h / ah;
    }
    a_ref.z() = std::clamp(a_ref.z(), -gp.max_accel_v, gp.max_accel_v);
  }
  const Eigen::Vector3d vh(v.x(), v.y(), 0.0);
  if (fwd && sp.mode == GuidanceSetpoint::Mode::kVelocity && vh.norm() > 1.0) {
    // Forward flight: hold the airspeed along the flight path and turn with a bounded
    // lateral acceleration (a coordinated turn), instead of braking into a turn.
    const Eigen::Vector3d u = vh / vh.norm();
    const Eigen::Vector3d n(-u.y(), u.x(), 0.0);
    Eigen::Vector3d va_sp = v_sp - wind;
    va_sp.z() = 0;
    const double a_long = std::clamp(gp.airspeed_gain * (va_sp.norm() - airspeed_f_), -gp.max_accel_long,
                                     gp.max_accel_long);
    const double a_lat_max = kGravity * std::tan(gp.max_roll);
    const double a_lat = std::clamp(gp.speed_gain * (v_sp - v).dot(n), -a_lat_max, a_lat_max);
    const Eigen::Vector3d ah = a_long * u + a_lat * n;
    a_ref.x() = ah.x();
    a_ref.y() = ah.y();
  }
  a_ref_ = a_ref;
  // Effectiveness of (roll, pitch, specific thrust) on the acceleration, at the filtered state.
  const double psi = e.yaw;
  const double sf = std::sin(phi), cf = std::cos(phi), st_ = std::sin(theta), ct = std::cos(theta);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Thrust: a_T = -T z_B, z_B = Rz [sin(th) cos(phi)?]: with R = Rz Rx Ry, z_B = Rz [s_th, -s_phi c_th, c_phi c_th].
  const Eigen::Vector3d zb(st_, -sf * ct, cf * ct);
  const Eigen::Vector3d dzb_dphi(0.0, -cf * ct, -sf * ct);
  const Eigen::Vector3d dzb_dth(ct, sf * st_, -cf * st_);
  const Eigen::Vector3d xb(ct, sf * st_, -cf * st_);
  const Eigen::Vector3d dxb_dphi(0.0, cf * st_, sf * st_);
  const Eigen::Vector3d dxb_dth(-st_, sf * ct, -cf * ct);
  const double L = lift_;
  const double dL_dth = gp.pitch_lift_eff * V * V;
  G_.col(0) = Rz * (-tz * dzb_dphi - L * dxb_dphi);
  G_.col(1) = Rz * (-tz * dzb_dth - L * dxb_dth - dL_dth * xb);
  G_.col(2) = Rz * (-zb);

  WlsProblem<3, 3> prob;
  prob.G = G_;
  prob.v = a_ref - a_f;
  prob.wv = Eigen::Vector3d(gp.wv[0], gp.wv[1], gp.wv[2]);
  prob.wu = Eigen::Vector3d(gp.wu[0], gp.wu[1], gp.wu[2]);
  prob.up.setZero();
  prob.gamma = p_.indi.gamma;
  prob.umin = Eigen::Vector3d(-gp.max_roll - phi, gp.max_pitch_down - theta, gp.min_spec_thrust - tz);
  prob.umax = Eigen::Vector3d(gp.max_roll - phi, gp.max_pitch_up - theta, gp.max_spec_thrust - tz);
  for (int i = 0; i < 3; ++i) {
    if (prob.umin(i) > 0) prob.umin(i) = 0;  // filtered state outside the limits: allow no further
    if (prob.umax(i) < 0) prob.umax(i) = 0;
    prob.up(i) = std::clamp(0.0, prob.umin(i), prob.umax(i));
  }
  wls_ = SolveWls<3, 3>(prob, p_.indi.wls_max_iter, &wls_);

  euler_sp_.roll = std::clamp(phi + wls_.u(0), -gp.max_roll, gp.max_roll);
  euler_sp_.pitch = std::clamp(theta + wls_.u(1), gp.max_pitch_down, gp.max_pitch_up);
  const double thrust_sp = std::clamp(tz + wls_.u(2), gp.min_spec_thrust, gp.max_spec_thrust);

  // Heading.
  double yaw_rate = 0;
  if (fwd) {
    // Coordinated-turn rate plus a proportional correction of the sideslip, estimated as the
    // angle between the heading and the air-relative velocity (ground velocity - wind).
    const Eigen::Vector3d va = v - wind;
    double beta = 0;
    if (std::hypot(va.x(), va.y()) > 1.0) beta = WrapPi(std::atan2(va.y(), va.x()) - e.yaw);
    yaw_rate = kGravity * std::tan(euler_sp_.roll) / V + gp.heading_gain * beta -
               gp.fwd_sideslip_gain * m.accel_B.y();
    // Keep the reference heading close to the measured one (no wind-up while turning).
    euler_sp_.yaw = e.yaw + std::clamp(WrapPi(euler_sp_.yaw - e.yaw), -0.2, 0.2);
  } else {
    double target = euler_sp_.yaw;
    if (!sp.heading_free) {
      if (std::isfinite(sp.heading)) target = sp.heading;  // NaN: hold the current heading
    } else {
      const Eigen::Vector2d vh(v_sp.x(), v_sp.y());
      if (vh.norm() > gp.heading_min_speed) target = std::atan2(vh.y(), vh.x());
    }
    const double max_rate = gp.heading_bank_gain * kDegToRad;
    yaw_rate = std::clamp(gp.heading_gain * WrapPi(target - euler_sp_.yaw), -max_rate, max_rate);
  }
  euler_sp_.yaw = WrapPi(euler_sp_.yaw + yaw_rate * dt_);

  AttitudeSetpoint out;
  out.q_WB = QuatFromEulerZXY(euler_sp_);
  out.thrust_z = thrust_sp;
  return out;
}

}  // namespace tiltsitter
