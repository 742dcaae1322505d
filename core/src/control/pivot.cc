#include "tiltsitter/control/pivot.h"

#include <algorithm>
#include <cmath>

#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

PivotController::PivotController(const ControllerParams& p)
    : p_(p),
      inertia_(p.model.iyy + p.model.mass * p.pivot.l2 * p.pivot.l2),
      firmware_(p.pivot.gains == "firmware"),
      filter_q_(p.pivot.rate_cutoff > 0) {
  if (filter_q_) {
    const double tau = 1.0 / (2.0 * M_PI * p.pivot.rate_cutoff);
    c_ = 2.0 * tau * p.indi.rate;  // 2 tau / Ts
  }
}

void PivotController::Reset(double q) { q_in_ = q_out_ = q; }

PivotOutput PivotController::Update(double theta, double q, double theta_d, double theta_d_dot) {
  const auto& pp = p_.pivot;
  const double m = p_.model.mass, g = kGravity;
  PivotOutput o;
  double x2 = q;
  if (filter_q_) {
    x2 = (q + q_in_ + (c_ - 1.0) * q_out_) / (1.0 + c_);
    q_in_ = q;
    q_out_ = x2;
  }
  o.q_used = x2;
  o.x1 = theta - theta_d;
  if (firmware_) {
    // Pitch-torque increment of the airframe's gains, allocated as u = T sin(delta) at the arm l1.
    o.delta_u = (-(pp.gain_theta + pp.gain_i) * o.x1 - pp.gain_q * (x2 - theta_d_dot)) / pp.l1;
  } else {
    o.z = pp.k1 * o.x1 + x2 - theta_d_dot;
    const double c = inertia_ / pp.l1;
    // Paper eq. (4) with theta_d_ddot = 0:
    // u = (I'/l1)(-k1 x2 + k1 theta_d_dot - m g l2 sin(theta)/I' - k2 z).
    o.delta_u = c * (-pp.k1 * (x2 - theta_d_dot) - pp.k2 * o.z);
  }
  o.u_eq = -m * g * pp.l2 * std::sin(theta) / pp.l1;
  o.u = o.u_eq + o.delta_u;

  // Allocation around the equilibrium.
  const double t_eq = m * g * pp.l2 / pp.l1;
  const double d_eq = std::clamp(-theta, -p_.model.max_tilt, p_.model.max_tilt);
  const double b1 = std::sin(d_eq), b2 = t_eq * std::cos(d_eq);
  const double w1 = 1.0 / (pp.weight_t * pp.weight_t), w2 = 1.0 / (pp.weight_tilt * pp.weight_tilt);
  // W^-1 B^T (B W^-1 B^T)^-1 with W = diag(w1, w2).
  const double denom = b1 * b1 / w1 + b2 * b2 / w2;
  // Residual to allocate: u minus what (T_eq, delta_eq) carries (= delta_u unless delta_eq is
  // clipped to the tilt range, lying flat, where the residual also holds the part of u_eq it cannot).
  const double du = o.u - t_eq * std::sin(d_eq);
  double dT = 0, dd = 0;
  if (denom > 0) {
    dT = (b1 / w1) * du / denom;
    dd = (b2 / w2) * du / denom;
  }
  o.thrust_total = std::clamp(t_eq + dT, 2.0 * p_.model.min_thrust, 2.0 * p_.model.max_thrust);
  o.tilt = std::clamp(d_eq + dd, -p_.model.max_tilt, p_.model.max_tilt);
  return o;
}

}  // namespace tiltsitter
