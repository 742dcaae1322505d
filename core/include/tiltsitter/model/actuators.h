// Actuator dynamics: servos (tilt, elevon) first order + rate limit +
// saturation; motors first order on the static thrust (N), bounded by the
// thrust curve's full-throttle value. Vectors in the actuator order of state.h.
#pragma once

#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

// Lower and upper command limits of each actuator (rad, rad, N, N, rad, rad).
ActuatorVector ActuatorLower(const Airframe& a);
ActuatorVector ActuatorUpper(const Airframe& a);

class Actuators {
 public:
  // Sets the parameters and the initial state (clamped to the limits); rates zero.
  void Reset(const Airframe& a, const ActuatorVector& initial);
  // Advances one step of dt (s) towards `command` (clamped to the limits).
  // Exact first-order response, then the servo rate limit.
  void Step(const ActuatorVector& command, double dt);
  const ActuatorVector& state() const { return state_; }
  const ActuatorVector& rate() const { return rate_; }       // per second, last step
  const ActuatorVector& command() const { return command_; } // last clamped command
  // Per actuator: true when the last command was at or beyond a limit.
  bool saturated(int i) const { return saturated_[i]; }

 private:
  ActuatorVector lo_{}, hi_{}, state_{}, rate_{}, command_{};
  std::array<bool, kNumActuators> saturated_{};
  double servo_tau_ = 1, servo_rate_ = 1, motor_tau_ = 1;
  double dt_cached_ = -1, a_servo_ = 0, a_motor_ = 0;
};

}  // namespace tiltsitter
