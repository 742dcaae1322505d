// How an env action becomes actuator commands. One implementation per mode;
// the env calls SetAction once per env step and Command before every physics
// step, so a mode with an inner loop (INDI rates, attitude, velocity,
// residual on the baseline controller) runs it at its own rate inside the env
// step. Available now: "actuators". Planned, waiting for the baseline
// controller (core/control): "rates", "attitude", "velocity", "residual".
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tiltsitter/envs/task.h"

namespace tiltsitter::envs {

class ActionMode {
 public:
  virtual ~ActionMode() = default;
  virtual std::string_view name() const = 0;
  // Size of the action vector; every entry lives in [-1, 1].
  virtual int dim() const = 0;
  // Start of an episode (after the simulator's reset).
  virtual void Reset(const Simulator& sim, const TaskTarget& target) = 0;
  // New action (dim() entries, finite, already clipped to [-1, 1]).
  virtual void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) = 0;
  // Actuator command (order of state.h, physical units) for the next physics step.
  virtual ActuatorVector Command(const Simulator& sim, const TaskTarget& target) = 0;
  // The action that reproduces the current actuator state, if the mode has
  // one (used as the "previous action" at reset); false otherwise.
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
  void Reset(const Simulator& sim, const TaskTarget& target) override;
  void SetAction(const float* action, const Simulator& sim, const TaskTarget& target) override;
  ActuatorVector Command(const Simulator& sim, const TaskTarget& target) override { return command_; }
  bool ActionFromActuators(const ActuatorVector& u, const Simulator& sim, float* action) const override;

 private:
  ActuatorVector command_{};
};

// Modes that can be built now, and modes that are designed but not built yet.
const std::vector<std::string>& AvailableActionModes();
const std::vector<std::string>& PlannedActionModes();
// Builds a mode; throws ConfigError saying which modes are available (and,
// for a planned one, that it waits for the baseline controller).
std::unique_ptr<ActionMode> MakeActionMode(std::string_view name, const SimConfig& config);

}  // namespace tiltsitter::envs
