// Pivot take-off and landing (paper, Sec. III-A): the Lyapunov controller on
// the tail-pivot model  I' q_dot = l1 T sin(delta) - m g l2 sin(-theta),
// x1 = theta - theta_d, x2 = q, u = T sin(delta),
// u = (I'/l1) k1 k2 x1 - (I'/l1)(k1 + k2)(x2 - theta_d_dot) + u_eq,
// allocated to (T, delta) around the equilibrium T_eq = m g l2 / l1,
// delta_eq = -theta with the weighted pseudo-inverse of B = [sin delta_eq, T_eq cos delta_eq].
// Both rotors get the same command.
#pragma once

#include "tiltsitter/control/params.h"

namespace tiltsitter {

struct PivotOutput {
  double thrust_total = 0;  // N, T (both rotors together)
  double tilt = 0;          // rad, delta (both rotors)
  double u = 0;             // N, the commanded T sin(delta) before saturation
  double u_eq = 0, delta_u = 0, z = 0, x1 = 0;
};

class PivotController {
 public:
  explicit PivotController(const ControllerParams& p);
  // Moment of inertia about the tail pivot axis: Iyy + m l2^2 (controller model).
  double pivot_inertia() const { return inertia_; }
  // theta, q: measured pitch and pitch rate; theta_d, theta_d_dot: reference.
  PivotOutput Update(double theta, double q, double theta_d, double theta_d_dot) const;
  double k1() const { return p_.pivot.k1; }

 private:
  ControllerParams p_;
  double inertia_;
};

}  // namespace tiltsitter
