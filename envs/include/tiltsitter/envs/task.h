// A Task is the part of an RL environment that the plant does not know: the
// distribution of initial conditions, the target, the reward and the
// termination rules. The env owns the simulator and the action mode; the
// task only reads the simulator. Tasks: Hover, PivotTakeoff, Transition,
// Waypoints, PivotLanding (tasks.h; definitions in docs/envs.md).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tiltsitter/control/navigation.h"
#include "tiltsitter/math/rng.h"
#include "tiltsitter/model/params.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter::envs {

// Why an episode ended (kNone while it runs). Codes are stable: python sees them as int8.
enum class Termination : std::int8_t {
  kNone = 0,
  kSuccess = 1,   // the task's goal reached (Waypoints ends the episode on it; PivotLanding runs on)
  kCrash = 2,     // ground contact the task forbids, or too hard (faster than crash_speed)
  kAttitude = 3,  // thrust axis tilted beyond max_tilt from up
  kArena = 4,     // left the arena
  kDiverged = 5,  // non-finite or absurd state (the simulator blew up)
  kTimeLimit = 6, // episode_time reached (truncation, not termination)
};
const char* TerminationName(Termination t);

// What the task wants at this instant. The observation carries the errors to
// it; reference-tracking action modes (rates, velocity, residual) read it too.
struct TaskTarget {
  Vector3d p_W = Vector3d::Zero();  // m, target position of the CG (NED)
  Vector3d v_W = Vector3d::Zero();  // m/s, target velocity (air-relative in Transition's forward phase)
  double yaw = 0.0;                 // rad, target heading
  bool forward = false;             // true while the task wants forward flight
};

// Parameters every task has (section of its own in TaskParams::Visit).
struct CommonTaskParams {
  double episode_time = 10.0;       // s, truncation
  double crash_penalty = 100.0;     // -, reward added on a failure termination (subtracted)
  // m/s, CG speed at a ground contact (taken per physics step, i.e. the impact
  // speed) above which the contact is a crash. The firmware's own pivot landing
  // (descend at NAV_DESCEND_VSPEED, pivot thrust from LiDAR 0.15 m) touches
  // down at 1.3-1.8 m/s, which the real aircraft survives.
  double crash_speed = 2.0;
  double max_tilt = 90.0 * kDegToRad;  // rad, thrust axis angle from up that terminates
  double arena_radius = 10.0;       // m, distance from the arena centre that terminates
  double w_rate = 0.05;             // 1/(rad/s), reward weight on |w_B|
  double w_smooth = 0.1;            // -, reward weight on mean squared action change
  void Visit(ParamVisitor& v);
};

// Common parameters with a task's own defaults for time (s), tilt limit (deg) and arena (m).
inline CommonTaskParams CommonDefaults(double episode_time, double max_tilt_deg, double arena_radius) {
  CommonTaskParams c;
  c.episode_time = episode_time;
  c.max_tilt = max_tilt_deg * kDegToRad;
  c.arena_radius = arena_radius;
  return c;
}

// Everything a task reads after an env step.
struct StepView {
  const Simulator& sim;
  const float* action;       // (action_dim) clipped action of this step, in [-1, 1]
  const float* prev_action;  // (action_dim) clipped action of the previous step
  int action_dim;
  // m/s: the highest CG speed at which the wing touched the ground during this
  // control step (the speed before the physics step that made the contact, so
  // an impact counts although the contact has absorbed it by the step's end); 0 without contact.
  double contact_speed = 0.0;
};

// What the baseline controller (FlightManager) flies in a task: the residual
// action mode adds the agent's action to its command.
struct BaselineMission {
  FlightPlan plan;
  bool on_ground = false;      // start lying on the ground: spool-up and pivot take-off first
  double cruise_airspeed = 0;  // m/s, airspeed of route legs (0: the controller's guidance.max_airspeed)
};

struct Outcome {
  double reward = 0.0;
  Termination termination = Termination::kNone;  // kNone: the episode goes on
  bool success = false;  // the goal criterion holds now (info["is_success"])
};

class Task {
 public:
  virtual ~Task() = default;
  virtual std::string_view name() const = 0;
  // Extra observation entries after the common ones (observation.h).
  virtual int extra_obs_dim() const { return 0; }
  // Draws the initial condition and the episode's targets from `rng`;
  // `airframe` is the (possibly randomised) plant of this episode.
  virtual InitialCondition Reset(Rng& rng, const Airframe& airframe) = 0;
  // Reward and termination after one env step (updates the task's progress).
  virtual Outcome Evaluate(const StepView& view) = 0;
  // Target at the current instant (after Reset / Evaluate).
  virtual const TaskTarget& target() const = 0;
  // The observation's position error to the target, from the position the observation has
  // (`p_obs_W`: the true one, or the GPS fix with observation_source "sensors").
  virtual Vector3d PositionError(const Vector3d& p_obs_W) const { return target().p_W - p_obs_W; }
  // Writes extra_obs_dim() observation entries (already scaled, see docs/envs.md); positions
  // are taken relative to `p_obs_W`.
  virtual void ExtraObservation(const Simulator& sim, const Vector3d& p_obs_W, float* out) const {}
  // The baseline's plan for the episode just drawn (after Reset; tasks.h says what each flies).
  virtual BaselineMission Baseline(const Simulator& sim) const = 0;
  // Centre of the arena (m, NED) for info and rendering.
  virtual Vector3d arena_center_W() const = 0;
  // The lowest CG height an upright start may have (m above the ground) and the
  // options it comes from, for the check that the aircraft starts above the
  // ground (Env's constructor); none for a start on the ground.
  struct LowestStart {
    double height;
    std::string from;
  };
  virtual std::optional<LowestStart> lowest_start() const { return std::nullopt; }
  // The task's parameters, overridable through task options.
  virtual void Visit(ParamVisitor& v) = 0;
  virtual const CommonTaskParams& common() const = 0;
  virtual std::unique_ptr<Task> Clone() const = 0;
};

// Names of the tasks in registration order.
const std::vector<std::string>& TaskNames();
// New task with default parameters; throws ConfigError naming the valid names.
std::unique_ptr<Task> MakeTask(std::string_view name);

// ---- helpers shared by the task definitions ----

// Angle (rad) between the thrust axis -z_B and up (-z_W).
double TiltFromUp(const Quaterniond& q_WB);
// True when the state is finite (the bounds on speed, rate and distance are the
// simulator's [sim] limits, Simulator::diverged()).
bool StateIsSane(const BodyState& s);
// Mean squared difference of two actions.
double ActionChange(const StepView& view);
// Termination checks every task applies, in this order: divergence (the
// simulator's diverged(), or a state StateIsSane rejects), ground
// contact (forbidden when `contact_allowed` is false, otherwise only above
// crash_speed), tilt beyond max_tilt, distance from `arena_center_W` beyond
// arena_radius. Returns kNone when none applies.
Termination CommonTermination(const StepView& view, const CommonTaskParams& p, bool contact_allowed,
                              const Vector3d& arena_center_W);
// Uniform draw of a vector in a ball of radius r (rejection sampling from the cube).
Vector3d UniformInBall(Rng& rng, double r);

}  // namespace tiltsitter::envs
