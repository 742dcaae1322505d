#include "tiltsitter/model/actuators.h"

#include <algorithm>
#include <cmath>

namespace tiltsitter {

ActuatorVector ActuatorLower(const Airframe& a) {
  const auto& p = a.actuators;
  return {-p.max_tilt, -p.max_tilt, 0.0, 0.0, -p.max_elevon, -p.max_elevon};
}

ActuatorVector ActuatorUpper(const Airframe& a) {
  const auto& p = a.actuators;
  const double t = a.rotor.max_thrust();
  return {p.max_tilt, p.max_tilt, t, t, p.max_elevon, p.max_elevon};
}

void Actuators::Reset(const Airframe& a, const ActuatorVector& initial) {
  lo_ = ActuatorLower(a);
  hi_ = ActuatorUpper(a);
  servo_tau_ = a.actuators.servo_tau;
  servo_rate_ = a.actuators.servo_rate;
  motor_tau_ = a.actuators.motor_tau;
  dt_cached_ = -1;
  for (int i = 0; i < kNumActuators; ++i) {
    state_[i] = std::clamp(initial[i], lo_[i], hi_[i]);
    command_[i] = state_[i];
    rate_[i] = 0;
    saturated_[i] = false;
  }
}

void Actuators::Step(const ActuatorVector& command, double dt) {
  if (dt != dt_cached_) {
    a_servo_ = 1.0 - std::exp(-dt / servo_tau_);
    a_motor_ = 1.0 - std::exp(-dt / motor_tau_);
    dt_cached_ = dt;
  }
  for (int i = 0; i < kNumActuators; ++i) {
    const double c = std::clamp(command[i], lo_[i], hi_[i]);
    saturated_[i] = command[i] <= lo_[i] || command[i] >= hi_[i];
    command_[i] = c;
    const bool motor = i == kThrustL || i == kThrustR;
    double step = (motor ? a_motor_ : a_servo_) * (c - state_[i]);
    if (!motor) step = std::clamp(step, -servo_rate_ * dt, servo_rate_ * dt);
    state_[i] += step;
    rate_[i] = step / dt;
  }
}

}  // namespace tiltsitter
