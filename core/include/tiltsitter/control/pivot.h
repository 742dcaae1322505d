// Pivot take-off and landing (paper, Sec. III-A): the Lyapunov controller on
// the tail-pivot model  I' q_dot = l1 T sin(delta) - m g l2 sin(-theta),
// x1 = theta - theta_d, x2 = q, u = T sin(delta),
// u = -(I'/l1) k1 k2 x1 - (I'/l1)(k1 + k2)(x2 - theta_d_dot) + u_eq,
// allocated to (T, delta) around the equilibrium T_eq = m g l2 / l1,
// delta_eq = -theta with the weighted pseudo-inverse of B = [sin delta_eq, T_eq cos delta_eq].
// Both rotors get the same command.
//
// Two parameterisations of the same structure (controller.pivot.gains):
//  paper:    l1 Delta u = -I' k1 k2 x1 - I' (k1 + k2)(q - theta_d_dot)
//  firmware: l1 Delta u = -(gain_theta + gain_i) x1 - gain_q (q - theta_d_dot)
// (torque gains in N m/rad, N m s/rad as in the airframe file; the firmware's
// integral restarts at every step, so gain_i acts as a second pitch-error gain).
// Optionally q passes a first-order low pass (rate_cutoff, the firmware's
// TAKEOFF_CUTOFF_Q) discretised with the bilinear transform.
#pragma once

#include "tiltsitter/control/params.h"

namespace tiltsitter {

struct PivotOutput {
  double thrust_total = 0;  // N, T (both rotors together)
  double tilt = 0;          // rad, delta (both rotors)
  double u = 0;             // N, the commanded T sin(delta) before saturation
  double u_eq = 0, delta_u = 0, x1 = 0;
  double z = 0;             // auxiliary state of the paper form (0 in the firmware form)
  double q_used = 0;        // rad/s, pitch rate the law used (filtered when rate_cutoff > 0)
};

class PivotController {
 public:
  explicit PivotController(const ControllerParams& p);
  // Moment of inertia about the tail pivot axis: Iyy + m l2^2 (controller model).
  double pivot_inertia() const { return inertia_; }
  // Starts the pitch-rate filter at steady state on q (at the start of each pivot phase).
  void Reset(double q);
  // One control step. theta, q: measured pitch and pitch rate; theta_d, theta_d_dot: reference.
  PivotOutput Update(double theta, double q, double theta_d, double theta_d_dot);
  double k1() const { return p_.pivot.k1; }
  bool firmware_gains() const { return firmware_; }

 private:
  ControllerParams p_;
  double inertia_;
  bool firmware_;
  // First-order low pass on q: y = (x + x_prev + (c - 1) y_prev) / (1 + c), c = 2 tau / Ts.
  bool filter_q_;
  double c_ = 0, q_in_ = 0, q_out_ = 0;
};

}  // namespace tiltsitter
