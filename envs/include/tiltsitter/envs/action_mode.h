// How an env action becomes actuator commands. One implementation per mode;
// the env calls SetAction once per env step and Command before every physics
// step, so a mode with an inner loop runs it at its own rate (the baseline's
// params.indi.rate, 500 Hz by default: every 2nd physics step at 1 kHz)
// inside the env step, holding the command in between.
//
//   mode              dim  action entries (each in [-1, 1])                  controller
//   actuators          6   the six actuators, linear onto their ranges       none
//   rates              4   body rates p, q, r; specific thrust               IndiAttitude (rate_mode)
//   attitude           4   roll, pitch, yaw (ZXY); specific thrust           IndiAttitude
//   velocity           3   v_N, v_E, v_D (heading follows the guidance)      IndiGuidance + IndiAttitude
//   velocity_heading   4   v_N, v_E, v_D, heading                            IndiGuidance + IndiAttitude
//   residual           6   added to the baseline FlightManager's command     FlightManager (task's plan)
//
// Scalings (kept in one place, ScaleXxx below, and in docs/envs.md):
//   rates: +-max_rate_{p,q,r} of config.controller.indi (100 deg/s);
//   thrust: thrust_z = g (1 + a), so 0 is hover thrust, [-1, 1] -> [0, 2 g] m/s^2;
//   roll: +-guidance.max_roll (45 deg); pitch: piecewise linear, -1 -> guidance.max_pitch_down
//   (-120 deg), 0 -> 0 (hover), +1 -> guidance.max_pitch_up (+25 deg); yaw / heading: +-pi;
//   velocity: N, E +-guidance.max_airspeed (16 m/s), D +-guidance.max_vz (3 m/s);
//   residual: residual_scale x half the command range of each actuator.
//
// The controllers see only the simulated sensors (the env switches them on
// for these modes), never the true state; their guidance INS starts from the
// true initial position and velocity (the autopilot's GPS-aligned INS at
// arming, as in RunFlight). Every controller is rebuilt at each reset, so an
// episode depends only on its seed.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tiltsitter/control/flight_manager.h"
#include "tiltsitter/control/indi_attitude.h"
#include "tiltsitter/control/indi_guidance.h"
#include "tiltsitter/envs/task.h"

namespace tiltsitter::envs {

class ActionMode {
 public:
  virtual ~ActionMode() = default;
  virtual std::string_view name() const = 0;
  // Size of the action vector; every entry lives in [-1, 1].
  virtual int dim() const = 0;
  // True when the mode runs a controller, which needs the simulated sensors.
  virtual bool needs_sensors() const { return false; }
  // Start of an episode (after the simulator's reset); `task` was just reset too.
  virtual void Reset(const Simulator& sim, const Task& task) = 0;
  // New action (dim() entries, finite, already clipped to [-1, 1]).
  virtual void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) = 0;
  // Actuator command (order of state.h, physical units) for the next physics step.
  virtual ActuatorVector Command(const Simulator& sim, const TaskTarget& target) = 0;
  // The action that reproduces the current actuator state, if the mode has
  // one (used as the "previous action" at reset); false otherwise (zeros).
  virtual bool ActionFromActuators(const ActuatorVector& u, const Simulator& sim, float* action) const {
    return false;
  }
};

// The six actuators, each mapped linearly from [-1, 1] to its command range:
// tilt and elevon to +-max deflection, thrust to [0, max_thrust].
class ActuatorsMode final : public ActionMode {
 public:
  std::string_view name() const override { return "actuators"; }
  int dim() const override { return kNumActuators; }
  void Reset(const Simulator& sim, const Task& task) override;
  void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) override;
  ActuatorVector Command(const Simulator& sim, const TaskTarget& target) override { return command_; }
  bool ActionFromActuators(const ActuatorVector& u, const Simulator& sim, float* action) const override;

 private:
  ActuatorVector command_{};
};

// Counts physics steps from the reset and says when the controller runs
// (step k with k % every == 0, the schedule of RunFlight).
class ControlClock {
 public:
  void Configure(const SimConfig& config);
  void Reset() { k_ = 0; }
  bool Tick() { return k_++ % every_ == 0; }
  int every() const { return every_; }

 private:
  long long k_ = 0;
  int every_ = 1;
};

// rates (rate_mode) and attitude setpoints flown by the INDI inner loop.
class IndiAttitudeMode final : public ActionMode {
 public:
  IndiAttitudeMode(const SimConfig& config, bool rate_mode);
  std::string_view name() const override { return rate_mode_ ? "rates" : "attitude"; }
  int dim() const override { return 4; }
  bool needs_sensors() const override { return true; }
  void Reset(const Simulator& sim, const Task& task) override;
  void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) override;
  ActuatorVector Command(const Simulator& sim, const TaskTarget& target) override;
  const AttitudeSetpoint& setpoint() const { return sp_; }
  const IndiAttitude& controller() const { return *att_; }

 private:
  ControllerParams params_;
  bool rate_mode_;
  ControlClock clock_;
  std::optional<IndiAttitude> att_;
  AttitudeSetpoint sp_;
  ActuatorVector cmd_{};
};

// NED velocity setpoints (+ heading) through the INDI guidance and attitude loops.
class VelocityMode final : public ActionMode {
 public:
  VelocityMode(const SimConfig& config, bool with_heading);
  std::string_view name() const override { return with_heading_ ? "velocity_heading" : "velocity"; }
  int dim() const override { return with_heading_ ? 4 : 3; }
  bool needs_sensors() const override { return true; }
  void Reset(const Simulator& sim, const Task& task) override;
  void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) override;
  ActuatorVector Command(const Simulator& sim, const TaskTarget& target) override;
  const GuidanceSetpoint& setpoint() const { return sp_; }
  const IndiGuidance& guidance() const { return *guid_; }

 private:
  ControllerParams params_;
  bool with_heading_;
  ControlClock clock_;
  std::optional<IndiGuidance> guid_;
  std::optional<IndiAttitude> att_;
  GuidanceSetpoint sp_;
  ActuatorVector cmd_{};
};

// The baseline FlightManager flies the task's plan (Task::BaselineMission);
// the action, scaled by residual_scale x half of each actuator's command
// range, is added to its command, and the sum is clipped to the limits.
class ResidualMode final : public ActionMode {
 public:
  ResidualMode(const SimConfig& config, double residual_scale);
  std::string_view name() const override { return "residual"; }
  int dim() const override { return kNumActuators; }
  bool needs_sensors() const override { return true; }
  void Reset(const Simulator& sim, const Task& task) override;
  void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) override;
  ActuatorVector Command(const Simulator& sim, const TaskTarget& target) override;
  const FlightManager& flight_manager() const { return *fm_; }
  // The baseline's command of the last control update (before the residual).
  const ActuatorVector& baseline_command() const { return base_; }

 private:
  ControllerParams params_;
  double scale_;
  ControlClock clock_;
  std::optional<FlightManager> fm_;
  ActuatorVector residual_{}, base_{}, cmd_{}, lo_{}, hi_{};
};

// Every mode, in documentation order.
const std::vector<std::string>& AvailableActionModes();
// Builds a mode for the plant and controller of `config`; throws ConfigError
// naming the available modes for an unknown name, or the bad controller setting.
std::unique_ptr<ActionMode> MakeActionMode(std::string_view name, const SimConfig& config,
                                           double residual_scale = 0.25);

// ---- the scalings (action entry -> physical setpoint) ----
// Specific thrust along -z_B (m/s^2): g (1 + a).
double ScaleThrust(float a);
// Pitch (rad): piecewise linear through 0, -1 -> max_pitch_down, +1 -> max_pitch_up.
double ScalePitch(float a, const GuidanceParams& g);

}  // namespace tiltsitter::envs
