#include "tiltsitter/control/effectiveness.h"

#include <algorithm>
#include <cmath>

namespace tiltsitter {

double PitchRatio(const ElevonEffParams& p, double pitch) {
  if (pitch >= p.r_theta_start) return 0.0;
  if (pitch <= p.r_theta_end) return 1.0;
  return (pitch - p.r_theta_start) / (p.r_theta_end - p.r_theta_start);
}

double ElevonPitchEff(const ElevonEffParams& p, double pitch, double airspeed, bool airspeed_valid) {
  if (airspeed_valid && airspeed >= p.v_switch) return p.pitch_hover + p.pitch_v2 * airspeed * airspeed;
  const double r = PitchRatio(p, pitch);
  return p.pitch_hover * (1.0 - r) + p.pitch_fwd * r;
}

double ElevonYawEff(const ElevonEffParams& p, double pitch, double airspeed, bool airspeed_valid) {
  if (airspeed_valid && airspeed >= p.v_switch) return p.yaw_hover + p.yaw_v2 * airspeed * airspeed;
  const double r = PitchRatio(p, pitch);
  return p.yaw_hover * (1.0 - r) + p.yaw_fwd * r;
}

Eigen::Matrix<double, 4, 6> IndiEffectiveness(const ControlModelParams& m, const ElevonEffParams& e,
                                              const ActuatorVector& u0, double pitch, double airspeed,
                                              bool airspeed_valid) {
  Eigen::Matrix<double, 4, 6> G = Eigen::Matrix<double, 4, 6>::Zero();
  const double b = m.arm_y, l = m.arm_z;
  // Rotor moments of the paper: M = [b(T_L c_L - T_R c_R), l(T_L s_L + T_R s_R), -b T_L s_L + b T_R s_R].
  for (int side = 0; side < 2; ++side) {
    const double d = u0[kTiltL + side], T = std::max(0.0, u0[kThrustL + side]);
    const double s = std::sin(d), c = std::cos(d);
    const double sgn = side == 0 ? 1.0 : -1.0;  // +1 left, -1 right
    // d/d tilt
    G(0, kTiltL + side) = -sgn * b * T * s / m.ixx;
    G(1, kTiltL + side) = l * T * c / m.iyy;
    G(2, kTiltL + side) = -sgn * b * T * c / m.izz;
    G(3, kTiltL + side) = -T * s / m.mass;
    // d/d thrust
    G(0, kThrustL + side) = sgn * b * c / m.ixx;
    G(1, kThrustL + side) = l * s / m.iyy;
    G(2, kThrustL + side) = -sgn * b * s / m.izz;
    G(3, kThrustL + side) = c / m.mass;
  }
  const double gp = ElevonPitchEff(e, pitch, airspeed, airspeed_valid);
  const double gy = ElevonYawEff(e, pitch, airspeed, airspeed_valid);
  G(1, kElevonL) = gp;
  G(1, kElevonR) = gp;
  G(2, kElevonL) = gy;
  G(2, kElevonR) = -gy;
  return G;
}

double SpecificThrust(const ControlModelParams& m, const ActuatorVector& u) {
  return (u[kThrustL] * std::cos(u[kTiltL]) + u[kThrustR] * std::cos(u[kTiltR])) / m.mass;
}

}  // namespace tiltsitter
