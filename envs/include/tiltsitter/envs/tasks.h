// The five tasks. Parameters are task options (python task_options={...});
// defaults and the exact reward and termination rules are in docs/envs.md.
// Baseline(): the FlightManager's plan for the residual action mode --
//   Hover: a hover leg at the target for the whole episode;
//   PivotTakeoff: pivot take-off, vertical leg to the target, hover there;
//   Transition: a route leg along the heading at the episode's airspeed,
//     long enough to be flown until about forward_time (airspeed x
//     (forward_time - 2 s) for the transition to forward flight), then a
//     go-to and a hover at its end (the back-transition);
//   Waypoints: a go-to leg per waypoint (hover-speed approach, 1 m radius,
//     inside the task's acceptance radius), a hover at the last;
//   PivotLanding: a landing leg at the start's horizontal position (descent,
//     then the landing pivot when the LiDAR reads below the landing height).
#pragma once

#include <array>

#include "tiltsitter/envs/task.h"

namespace tiltsitter::envs {

// Hold a position: start hovering near the target, stay there.
struct HoverParams {
  CommonTaskParams common = CommonDefaults(10.0, 90.0, 10.0);  // around the target
  double altitude = 10.0;         // m, target height above ground
  double reset_radius = 1.0;      // m, initial position offset drawn uniformly in a ball of this radius
  double reset_distance = 0.0;    // m, > 0: the offset has exactly this length instead (direction uniform)
  double reset_tilt = 10.0 * kDegToRad;  // rad, initial roll and pitch drawn in +-this
  double reset_speed = 0.5;       // m/s, initial velocity components drawn in +-this
  double reset_rate = 0.5;        // rad/s, initial body-rate components drawn in +-this
  double w_alive = 1.0;           // -, reward per step for staying in the air
  double w_pos = 0.5;             // 1/m, weight on the position error
  double w_vel = 0.1;             // 1/(m/s), weight on the speed
  double w_tilt = 0.5;            // -, weight on 1 - cos(tilt from up)
  double success_radius = 0.5;    // m, position error below which info is_success is true
  void Visit(ParamVisitor& v);
};

class HoverTask final : public Task {
 public:
  std::string_view name() const override { return "Hover"; }
  InitialCondition Reset(Rng& rng, const Airframe& airframe) override;
  Outcome Evaluate(const StepView& view) override;
  const TaskTarget& target() const override { return target_; }
  BaselineMission Baseline(const Simulator& sim) const override;
  Vector3d arena_center_W() const override { return target_.p_W; }
  std::optional<LowestStart> lowest_start() const override {
    // Reset draws the offset in reset_radius's ball, or at exactly reset_distance when that is > 0.
    return params_.reset_distance > 0
               ? LowestStart{params_.altitude - params_.reset_distance, "altitude - reset_distance"}
               : LowestStart{params_.altitude - params_.reset_radius, "altitude - reset_radius"};
  }
  void Visit(ParamVisitor& v) override { params_.Visit(v); }
  const CommonTaskParams& common() const override { return params_.common; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<HoverTask>(*this); }
  HoverParams params_;

 private:
  TaskTarget target_;
};

// From lying belly-down on the ground to a stable hover above the tail.
struct PivotTakeoffParams {
  CommonTaskParams common = CommonDefaults(8.0, 120.0, 5.0);  // around the target
  double altitude = 2.0;          // m, target height of the CG above the ground
  double reset_tilt_range = 0.0;  // rad, initial rotor tilt drawn in +-this
  double w_alive = 1.0;           // -, reward per step
  // Lying at the start (about 2 m from the target, 90 deg from upright) earns
  // 1 - 0.25 * 2 - 0.25 = +0.25 per step, so ending the episode by a crash never pays
  // more than waiting (with 0.5 / 0.5 it earned -0.5: a crash at once returned -107, waiting -398).
  double w_pos = 0.25;            // 1/m, weight on the position error
  double w_vel = 0.1;             // 1/(m/s)
  double w_tilt = 0.25;           // -, weight on 1 - cos(tilt from up)
  double success_radius = 0.3;    // m, hover within this of the target counts as success
  void Visit(ParamVisitor& v);
};

class PivotTakeoffTask final : public Task {
 public:
  std::string_view name() const override { return "PivotTakeoff"; }
  InitialCondition Reset(Rng& rng, const Airframe& airframe) override;
  Outcome Evaluate(const StepView& view) override;
  const TaskTarget& target() const override { return target_; }
  BaselineMission Baseline(const Simulator& sim) const override;
  Vector3d arena_center_W() const override { return target_.p_W; }
  void Visit(ParamVisitor& v) override { params_.Visit(v); }
  const CommonTaskParams& common() const override { return params_.common; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<PivotTakeoffTask>(*this); }
  PivotTakeoffParams params_;

 private:
  TaskTarget target_;
};

// Hover -> forward flight at a target airspeed along a heading -> back to hover.
struct TransitionParams {
  CommonTaskParams common = CommonDefaults(14.0, 120.0, 150.0);  // around the start
  double altitude = 20.0;         // m, height to hold
  double airspeed_min = 12.0;     // m/s, target airspeed drawn in [min, max]
  double airspeed_max = 16.0;     // m/s
  double forward_time = 7.0;      // s, forward phase ends (target becomes hover) at this time
  double w_alive = 1.0;           // -
  double w_vel = 0.1;             // 1/(m/s), weight on the velocity error (air-relative when forward)
  double w_alt = 0.1;             // 1/m, weight on the height error
  double w_tilt = 0.5;            // -, weight on 1 - cos(tilt from up), back phase only
  double max_alt_error = 10.0;    // m, height error that terminates (kArena)
  void Visit(ParamVisitor& v);
};

class TransitionTask final : public Task {
 public:
  std::string_view name() const override { return "Transition"; }
  int extra_obs_dim() const override { return 4; }
  InitialCondition Reset(Rng& rng, const Airframe& airframe) override;
  Outcome Evaluate(const StepView& view) override;
  const TaskTarget& target() const override { return target_; }
  // Only the height is held: the error is along z (the horizontal target follows the aircraft).
  Vector3d PositionError(const Vector3d& p_obs_W) const override {
    return Vector3d(0, 0, start_W_.z() - p_obs_W.z());
  }
  void ExtraObservation(const Simulator& sim, const Vector3d& p_obs_W, float* out) const override;
  BaselineMission Baseline(const Simulator& sim) const override;
  Vector3d arena_center_W() const override { return start_W_; }
  std::optional<LowestStart> lowest_start() const override { return LowestStart{params_.altitude, "altitude"}; }
  void Visit(ParamVisitor& v) override { params_.Visit(v); }
  const CommonTaskParams& common() const override { return params_.common; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<TransitionTask>(*this); }
  TransitionParams params_;

 private:
  void UpdateTarget(const Simulator& sim);
  TaskTarget target_;
  Vector3d start_W_ = Vector3d::Zero();
  Vector3d heading_W_ = Vector3d::UnitX();  // unit, horizontal
  double airspeed_ = 14.0;                  // m/s, this episode's target
  bool flew_forward_ = false;               // the forward phase reached kForwardReached of the airspeed
};

inline constexpr int kMaxWaypoints = 8;

// Fly through a sequence of waypoints (the mission's legs), in order.
struct WaypointsParams {
  CommonTaskParams common = CommonDefaults(60.0, 120.0, 50.0);  // around the current waypoint
  int num_waypoints = 4;          // -, waypoints after the start point (<= 8)
  double leg_min = 10.0;          // m, leg length drawn in [min, max]
  double leg_max = 30.0;          // m
  double turn_max = 90.0 * kDegToRad;  // rad, heading change per leg drawn in +-this
  double altitude_min = 10.0;     // m, waypoint heights drawn in [min, max]
  double altitude_max = 20.0;     // m
  double accept_radius = 2.0;     // m, a waypoint counts as reached inside this
  double w_progress = 1.0;        // 1/m, reward per metre of approach to the current waypoint
  double reach_bonus = 10.0;      // -, reward per waypoint reached
  void Visit(ParamVisitor& v);
};

class WaypointsTask final : public Task {
 public:
  std::string_view name() const override { return "Waypoints"; }
  int extra_obs_dim() const override { return 4; }
  InitialCondition Reset(Rng& rng, const Airframe& airframe) override;
  Outcome Evaluate(const StepView& view) override;
  const TaskTarget& target() const override { return target_; }
  void ExtraObservation(const Simulator& sim, const Vector3d& p_obs_W, float* out) const override;
  BaselineMission Baseline(const Simulator& sim) const override;
  Vector3d arena_center_W() const override { return waypoints_[current_]; }
  std::optional<LowestStart> lowest_start() const override {
    return LowestStart{params_.altitude_min, "altitude_min"};
  }
  void Visit(ParamVisitor& v) override { params_.Visit(v); }
  const CommonTaskParams& common() const override { return params_.common; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<WaypointsTask>(*this); }
  int current() const { return current_; }
  const Vector3d& waypoint(int i) const { return waypoints_[i]; }
  WaypointsParams params_;

 private:
  TaskTarget target_;
  std::array<Vector3d, kMaxWaypoints + 1> waypoints_{};  // [0] is the start
  int current_ = 1;          // index of the waypoint being flown to
  double distance_ = 0.0;    // m, distance to it after the last step
};

// From a low hover to resting belly-down on the ground (pivot about the tail).
struct PivotLandingParams {
  CommonTaskParams common = CommonDefaults(10.0, 120.0, 3.0);  // around the resting pose
  double height_min = 0.8;        // m, initial CG height drawn in [min, max]
  double height_max = 1.2;        // m
  double reset_offset = 0.2;      // m, initial horizontal offset components in +-this
  double w_alive = 1.0;           // -, reward per step (resting landed earns it in full)
  double w_pos = 0.5;             // 1/m, weight on the distance to the resting pose's CG
  double w_belly = 0.25;          // -, weight on (1 - x_B . down)
  double landed_speed = 0.2;      // m/s, CG speed below which a belly-down rest counts as landed
  double landed_rate = 0.5;       // rad/s, body-rate norm below which it counts as landed
  void Visit(ParamVisitor& v);
};

class PivotLandingTask final : public Task {
 public:
  std::string_view name() const override { return "PivotLanding"; }
  InitialCondition Reset(Rng& rng, const Airframe& airframe) override;
  Outcome Evaluate(const StepView& view) override;
  const TaskTarget& target() const override { return target_; }
  BaselineMission Baseline(const Simulator& sim) const override;
  Vector3d arena_center_W() const override { return target_.p_W; }
  std::optional<LowestStart> lowest_start() const override { return LowestStart{params_.height_min, "height_min"}; }
  void Visit(ParamVisitor& v) override { params_.Visit(v); }
  const CommonTaskParams& common() const override { return params_.common; }
  std::unique_ptr<Task> Clone() const override { return std::make_unique<PivotLandingTask>(*this); }
  PivotLandingParams params_;

 private:
  TaskTarget target_;
};

}  // namespace tiltsitter::envs
