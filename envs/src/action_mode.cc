#include "tiltsitter/envs/action_mode.h"

#include "tiltsitter/model/actuators.h"

namespace tiltsitter::envs {

void ActuatorsMode::Reset(const Simulator& sim, const TaskTarget& target) { command_ = sim.actuator_state(); }

void ActuatorsMode::SetAction(const float* action, const Simulator& sim, const TaskTarget& target) {
  const Airframe& a = sim.config().airframe;
  const ActuatorVector lo = ActuatorLower(a), hi = ActuatorUpper(a);
  for (int i = 0; i < kNumActuators; ++i) {
    command_[i] = lo[i] + 0.5 * (static_cast<double>(action[i]) + 1.0) * (hi[i] - lo[i]);
  }
}

bool ActuatorsMode::ActionFromActuators(const ActuatorVector& u, const Simulator& sim, float* action) const {
  const Airframe& a = sim.config().airframe;
  const ActuatorVector lo = ActuatorLower(a), hi = ActuatorUpper(a);
  for (int i = 0; i < kNumActuators; ++i) {
    const double x = 2.0 * (u[i] - lo[i]) / (hi[i] - lo[i]) - 1.0;
    action[i] = static_cast<float>(x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x));
  }
  return true;
}

const std::vector<std::string>& AvailableActionModes() {
  static const std::vector<std::string> modes = {"actuators"};
  return modes;
}

const std::vector<std::string>& PlannedActionModes() {
  static const std::vector<std::string> modes = {"rates", "attitude", "velocity", "residual"};
  return modes;
}

std::unique_ptr<ActionMode> MakeActionMode(std::string_view name, const SimConfig& config) {
  if (name == "actuators") return std::make_unique<ActuatorsMode>();
  std::string available;
  for (const auto& m : AvailableActionModes()) available += (available.empty() ? "'" : ", '") + m + "'";
  for (const auto& m : PlannedActionModes()) {
    if (name == m) {
      throw ConfigError("action_mode = '" + std::string(name) +
                        "': not implemented yet (it needs the baseline controller); available modes: " +
                        available);
    }
  }
  throw ConfigError("action_mode = '" + std::string(name) + "': unknown; available modes: " + available);
}

}  // namespace tiltsitter::envs
