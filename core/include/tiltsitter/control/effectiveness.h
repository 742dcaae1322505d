// The controller's control-effectiveness model (paper, Sec. III-B): the
// rotor columns are the derivatives of the rotor-moment and thrust equations
// with the autopilot's own inertia and arms; the elevon columns follow the
// paper's flight-test schedule in pitch and pitot airspeed.
#pragma once

#include <Eigen/Core>

#include "tiltsitter/control/params.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

// Pitch ratio r_theta of the paper: 0 in hover, 1 in forward flight.
double PitchRatio(const ElevonEffParams& p, double pitch);
// G_E25 (pitch) and G_E35 (yaw) in (rad/s^2)/rad. `airspeed_valid` false
// (pitot below its reliable range) uses the pitch schedule.
double ElevonPitchEff(const ElevonEffParams& p, double pitch, double airspeed, bool airspeed_valid);
double ElevonYawEff(const ElevonEffParams& p, double pitch, double airspeed, bool airspeed_valid);

// G (4 x 6) mapping actuator increments to [p_dot, q_dot, r_dot, T_z] increments,
// T_z = (T_L cos tilt_L + T_R cos tilt_R) / m (specific thrust along -z_B),
// linearised at the actuator state u0.
Eigen::Matrix<double, 4, 6> IndiEffectiveness(const ControlModelParams& m, const ElevonEffParams& e,
                                              const ActuatorVector& u0, double pitch, double airspeed,
                                              bool airspeed_valid);

// Specific thrust T_z (m/s^2) of the actuator state u under model m.
double SpecificThrust(const ControlModelParams& m, const ActuatorVector& u);

}  // namespace tiltsitter
