#include "tiltsitter/envs/tasks.h"

#include <algorithm>
#include <cmath>

#include "tiltsitter/envs/observation.h"
#include "tiltsitter/model/actuators.h"

namespace tiltsitter::envs {
namespace {

// Both motors at the thrust that carries the weight (clamped to the motor range).
void SetTrimThrust(const Airframe& a, InitialCondition* ic) {
  const double t = TrimThrustPerRotor(a);
  ic->actuators[kThrustL] = t;
  ic->actuators[kThrustR] = t;
}

double Penalties(const StepView& view, const CommonTaskParams& c) {
  return c.w_rate * view.sim.state().w_B.norm() + c.w_smooth * ActionChange(view);
}

Outcome Finish(double reward, Termination term, bool success, const CommonTaskParams& c) {
  Outcome o;
  o.termination = term;
  o.success = success;
  o.reward = reward;
  if (term != Termination::kNone && term != Termination::kSuccess) o.reward -= c.crash_penalty;
  return o;
}

Leg MakeLeg(Leg::Kind kind, const Vector3d& target_W, const char* name, double duration = 0.0) {
  Leg l;
  l.kind = kind;
  l.target_W = target_W;
  l.duration = duration;
  l.name = name;
  return l;
}

Range Pos() { return Range::Positive(); }
Range NonNeg() { return Range::NonNegative(); }

}  // namespace

// ---------------------------------------------------------------- Hover

void HoverParams::Visit(ParamVisitor& v) {
  common.Visit(v);
  v.Real(Spec("altitude", "m", "convention", "target height above ground", Pos()), altitude);
  v.Real(Spec("reset_radius", "m", "convention", "initial offset drawn in a ball of this radius", NonNeg()),
         reset_radius);
  v.Real(Spec("reset_distance", "m", "convention",
              "> 0: initial offset of exactly this length, direction uniform (0: drawn in reset_radius's ball)",
              NonNeg()),
         reset_distance);
  v.Real(DegSpec("reset_tilt_deg", "convention", "initial roll and pitch drawn in +-this", Range::Closed(0, 60)),
         reset_tilt);
  v.Real(Spec("reset_speed", "m/s", "convention", "initial velocity components in +-this", NonNeg()), reset_speed);
  v.Real(Spec("reset_rate", "rad/s", "convention", "initial body-rate components in +-this", NonNeg()), reset_rate);
  v.Real(Spec("w_alive", "-", "convention", "reward per step", Range::Any()), w_alive);
  v.Real(Spec("w_pos", "1/m", "convention", "weight on the position error", NonNeg()), w_pos);
  v.Real(Spec("w_vel", "1/(m/s)", "convention", "weight on the speed", NonNeg()), w_vel);
  v.Real(Spec("w_tilt", "-", "convention", "weight on 1 - cos(tilt)", NonNeg()), w_tilt);
  v.Real(Spec("success_radius", "m", "convention", "position error counted as success", Pos()), success_radius);
  v.Rule(reset_radius < common.arena_radius, "reset_radius, arena_radius",
         "must start inside the arena" + RuleValues({{"reset_radius", reset_radius}, {"arena_radius", common.arena_radius}}));
  v.Rule(reset_distance < common.arena_radius, "reset_distance, arena_radius",
         "must start inside the arena" +
             RuleValues({{"reset_distance", reset_distance}, {"arena_radius", common.arena_radius}}));
}

InitialCondition HoverTask::Reset(Rng& rng, const Airframe& airframe) {
  const HoverParams& p = params_;
  target_ = TaskTarget{};
  target_.p_W = Vector3d(0, 0, -p.altitude);
  Vector3d offset = UniformInBall(rng, p.reset_radius);
  if (p.reset_distance > 0) {
    const double n = offset.norm();
    offset = n > 0 ? Vector3d(offset * (p.reset_distance / n)) : Vector3d(p.reset_distance, 0, 0);
  }
  EulerZXY e;
  e.roll = rng.Uniform(-p.reset_tilt, p.reset_tilt);
  e.pitch = rng.Uniform(-p.reset_tilt, p.reset_tilt);
  e.yaw = rng.Uniform(-kPi, kPi);
  InitialCondition ic = HoverAt(target_.p_W + offset, e.yaw);
  ic.body.q_WB = QuatFromEulerZXY(e);
  for (int i = 0; i < 3; ++i) ic.body.v_W[i] = rng.Uniform(-p.reset_speed, p.reset_speed);
  for (int i = 0; i < 3; ++i) ic.body.w_B[i] = rng.Uniform(-p.reset_rate, p.reset_rate);
  SetTrimThrust(airframe, &ic);
  target_.yaw = e.yaw;
  return ic;
}

Outcome HoverTask::Evaluate(const StepView& view) {
  const HoverParams& p = params_;
  const BodyState& s = view.sim.state();
  const Termination term = CommonTermination(view, p.common, false, target_.p_W);
  const double e = (target_.p_W - s.p_W).norm();
  const double r = p.w_alive - p.w_pos * e - p.w_vel * s.v_W.norm() -
                   p.w_tilt * (1.0 - std::cos(TiltFromUp(s.q_WB))) - Penalties(view, p.common);
  return Finish(r, term, e < p.success_radius, p.common);
}

BaselineMission HoverTask::Baseline(const Simulator& sim) const {
  BaselineMission m;
  m.plan.legs = {MakeLeg(Leg::Kind::kHover, target_.p_W, "hover", params_.common.episode_time)};
  return m;
}

// ---------------------------------------------------------------- PivotTakeoff

void PivotTakeoffParams::Visit(ParamVisitor& v) {
  common.Visit(v);
  v.Real(Spec("altitude", "m", "convention", "target CG height", Pos()), altitude);
  v.Real(DegSpec("reset_tilt_range_deg", "convention", "initial rotor tilt drawn in +-this", Range::Closed(0, 63)),
         reset_tilt_range);
  v.Real(Spec("w_alive", "-", "convention", "reward per step", Range::Any()), w_alive);
  v.Real(Spec("w_pos", "1/m", "convention", "weight on the position error", NonNeg()), w_pos);
  v.Real(Spec("w_vel", "1/(m/s)", "convention", "weight on the speed", NonNeg()), w_vel);
  v.Real(Spec("w_tilt", "-", "convention", "weight on 1 - cos(tilt)", NonNeg()), w_tilt);
  v.Real(Spec("success_radius", "m", "convention", "hover within this of the target is success", Pos()),
         success_radius);
  v.Rule(altitude < common.arena_radius, "altitude, arena_radius",
         "the start must lie inside the arena" + RuleValues({{"altitude", altitude}, {"arena_radius", common.arena_radius}}));
}

InitialCondition PivotTakeoffTask::Reset(Rng& rng, const Airframe& airframe) {
  const PivotTakeoffParams& p = params_;
  const double yaw = rng.Uniform(-kPi, kPi);
  const double tilt = rng.Uniform(-p.reset_tilt_range, p.reset_tilt_range);
  InitialCondition ic = LyingOnGround(airframe, tilt, yaw);
  // Pivoting about the tail brings the CG above it.
  const Vector3d tail_W = ic.body.p_W + ic.body.q_WB * Vector3d(0, 0, airframe.wing.tail_from_cg);
  target_ = TaskTarget{};
  target_.p_W = Vector3d(tail_W.x(), tail_W.y(), -p.altitude);
  target_.yaw = yaw;
  return ic;
}

Outcome PivotTakeoffTask::Evaluate(const StepView& view) {
  const PivotTakeoffParams& p = params_;
  const BodyState& s = view.sim.state();
  const Termination term = CommonTermination(view, p.common, true, target_.p_W);
  const double e = (target_.p_W - s.p_W).norm();
  const double tilt = TiltFromUp(s.q_WB);
  const double r = p.w_alive - p.w_pos * e - p.w_vel * s.v_W.norm() - p.w_tilt * (1.0 - std::cos(tilt)) -
                   Penalties(view, p.common);
  const bool success = e < p.success_radius && tilt < 15.0 * kDegToRad && s.v_W.norm() < 0.5;
  return Finish(r, term, success, p.common);
}

BaselineMission PivotTakeoffTask::Baseline(const Simulator& sim) const {
  BaselineMission m;
  m.on_ground = true;
  m.plan.legs = {MakeLeg(Leg::Kind::kVertical, target_.p_W, "climb"),
                 MakeLeg(Leg::Kind::kHover, target_.p_W, "hover", params_.common.episode_time)};
  return m;
}

// ---------------------------------------------------------------- Transition

void TransitionParams::Visit(ParamVisitor& v) {
  common.Visit(v);
  v.Real(Spec("altitude", "m", "convention", "height to hold", Pos()), altitude);
  v.Real(Spec("airspeed_min", "m/s", "convention", "target airspeed drawn in [min, max]", Pos()), airspeed_min);
  v.Real(Spec("airspeed_max", "m/s", "convention", "target airspeed drawn in [min, max]", Pos()), airspeed_max);
  v.Real(Spec("forward_time", "s", "convention", "end of the forward phase", Pos()), forward_time);
  v.Real(Spec("w_alive", "-", "convention", "reward per step", Range::Any()), w_alive);
  v.Real(Spec("w_vel", "1/(m/s)", "convention", "weight on the velocity error", NonNeg()), w_vel);
  v.Real(Spec("w_alt", "1/m", "convention", "weight on the height error", NonNeg()), w_alt);
  v.Real(Spec("w_tilt", "-", "convention", "weight on 1 - cos(tilt), back phase", NonNeg()), w_tilt);
  v.Real(Spec("max_alt_error", "m", "convention", "height error that terminates", Pos()), max_alt_error);
  v.Rule(airspeed_min <= airspeed_max, "airspeed_min, airspeed_max",
         "min must not exceed max" + RuleValues({{"airspeed_min", airspeed_min}, {"airspeed_max", airspeed_max}}));
  v.Rule(max_alt_error < altitude, "max_alt_error, altitude",
         "must not allow flying into the ground" + RuleValues({{"max_alt_error", max_alt_error}, {"altitude", altitude}}));
}

InitialCondition TransitionTask::Reset(Rng& rng, const Airframe& airframe) {
  const TransitionParams& p = params_;
  const double yaw = rng.Uniform(-kPi, kPi);
  airspeed_ = rng.Uniform(p.airspeed_min, std::nextafter(p.airspeed_max, 1e300));
  heading_W_ = Vector3d(std::cos(yaw), std::sin(yaw), 0.0);
  start_W_ = Vector3d(0, 0, -p.altitude);
  flew_forward_ = false;
  InitialCondition ic = HoverAt(start_W_, yaw);
  SetTrimThrust(airframe, &ic);
  target_ = TaskTarget{};
  target_.yaw = yaw;
  target_.forward = true;
  target_.v_W = airspeed_ * heading_W_;
  target_.p_W = start_W_;
  return ic;
}

void TransitionTask::UpdateTarget(const Simulator& sim) {
  target_.forward = sim.time() < params_.forward_time;
  target_.v_W = target_.forward ? Vector3d(airspeed_ * heading_W_) : Vector3d::Zero();
  // Only the height is held: the horizontal target follows the aircraft.
  const Vector3d& p = sim.state().p_W;
  target_.p_W = Vector3d(p.x(), p.y(), start_W_.z());
}

Outcome TransitionTask::Evaluate(const StepView& view) {
  const TransitionParams& p = params_;
  const BodyState& s = view.sim.state();
  UpdateTarget(view.sim);
  Termination term = CommonTermination(view, p.common, false, start_W_);
  const double alt_error = std::abs(s.p_W.z() - start_W_.z());
  if (term == Termination::kNone && alt_error > p.max_alt_error) term = Termination::kArena;
  const double tilt = TiltFromUp(s.q_WB);
  double r = p.w_alive - p.w_alt * alt_error - Penalties(view, p.common);
  const Vector3d v_air_W = s.v_W - view.sim.wind_W();
  if (target_.forward) {
    r -= p.w_vel * (v_air_W - target_.v_W).norm();
    // The transition was flown: the airspeed along the heading reached most of the target once.
    constexpr double kForwardReached = 0.8;
    if (v_air_W.dot(heading_W_) >= kForwardReached * airspeed_) flew_forward_ = true;
  } else {
    r -= p.w_vel * s.v_W.norm() + p.w_tilt * (1.0 - std::cos(tilt));
  }
  const bool success = flew_forward_ && !target_.forward && s.v_W.norm() < 1.0 && tilt < 15.0 * kDegToRad;
  return Finish(r, term, success, p.common);
}

void TransitionTask::ExtraObservation(const Simulator& sim, const Vector3d&, float* out) const {
  out[0] = ClipObs(target_.v_W.x() / kObsSpeedScale, kObsBound);
  out[1] = ClipObs(target_.v_W.y() / kObsSpeedScale, kObsBound);
  out[2] = target_.forward ? 1.0f : 0.0f;
  out[3] = ClipObs((params_.forward_time - sim.time()) / 5.0, kObsBound);
}

BaselineMission TransitionTask::Baseline(const Simulator& sim) const {
  // About 2 s of the forward phase go into the transition itself.
  constexpr double kTransitionTime = 2.0;  // s
  const double length = airspeed_ * std::max(1.0, params_.forward_time - kTransitionTime);
  const Vector3d end_W = start_W_ + length * heading_W_;
  BaselineMission m;
  m.cruise_airspeed = airspeed_;
  m.plan.legs = {MakeLeg(Leg::Kind::kRoute, end_W, "forward"), MakeLeg(Leg::Kind::kGoto, end_W, "stop"),
                 MakeLeg(Leg::Kind::kHover, end_W, "hover", params_.common.episode_time)};
  return m;
}

// ---------------------------------------------------------------- Waypoints

void WaypointsParams::Visit(ParamVisitor& v) {
  common.Visit(v);
  v.Integer(Spec("num_waypoints", "-", "convention", "waypoints after the start", Range::Closed(1, kMaxWaypoints)),
            num_waypoints);
  v.Real(Spec("leg_min", "m", "convention", "leg length drawn in [min, max]", Pos()), leg_min);
  v.Real(Spec("leg_max", "m", "convention", "leg length drawn in [min, max]", Pos()), leg_max);
  v.Real(DegSpec("turn_max_deg", "convention", "heading change per leg in +-this", Range::Closed(0, 180)), turn_max);
  v.Real(Spec("altitude_min", "m", "convention", "waypoint height drawn in [min, max]", Pos()), altitude_min);
  v.Real(Spec("altitude_max", "m", "convention", "waypoint height drawn in [min, max]", Pos()), altitude_max);
  v.Real(Spec("accept_radius", "m", "convention", "a waypoint is reached inside this", Pos()), accept_radius);
  v.Real(Spec("w_progress", "1/m", "convention", "reward per metre of approach", NonNeg()), w_progress);
  v.Real(Spec("reach_bonus", "-", "convention", "reward per waypoint reached", NonNeg()), reach_bonus);
  v.Rule(leg_min <= leg_max, "leg_min, leg_max", "min must not exceed max" + RuleValues({{"leg_min", leg_min}, {"leg_max", leg_max}}));
  v.Rule(altitude_min <= altitude_max, "altitude_min, altitude_max",
         "min must not exceed max" + RuleValues({{"altitude_min", altitude_min}, {"altitude_max", altitude_max}}));
  v.Rule(leg_max + (altitude_max - altitude_min) < common.arena_radius, "leg_max, altitude_min, altitude_max, arena_radius",
         "every leg must fit in the arena around its waypoint (leg_max + altitude_max - altitude_min < arena_radius)" +
             RuleValues({{"leg_max", leg_max}, {"altitude_min", altitude_min}, {"altitude_max", altitude_max},
                         {"arena_radius", common.arena_radius}}));
}

InitialCondition WaypointsTask::Reset(Rng& rng, const Airframe& airframe) {
  const WaypointsParams& p = params_;
  auto height = [&] { return rng.Uniform(p.altitude_min, std::nextafter(p.altitude_max, 1e300)); };
  double heading = rng.Uniform(-kPi, kPi);
  const double first_heading = heading;
  waypoints_.fill(Vector3d::Zero());
  waypoints_[0] = Vector3d(0, 0, -height());
  for (int k = 1; k <= p.num_waypoints; ++k) {
    if (k > 1) heading += rng.Uniform(-p.turn_max, p.turn_max);
    const double leg = rng.Uniform(p.leg_min, std::nextafter(p.leg_max, 1e300));
    const Vector3d& prev = waypoints_[k - 1];
    waypoints_[k] = Vector3d(prev.x() + leg * std::cos(heading), prev.y() + leg * std::sin(heading), -height());
  }
  InitialCondition ic = HoverAt(waypoints_[0], first_heading);
  SetTrimThrust(airframe, &ic);
  current_ = 1;
  distance_ = (waypoints_[1] - waypoints_[0]).norm();
  target_ = TaskTarget{};
  target_.p_W = waypoints_[1];
  target_.yaw = first_heading;
  return ic;
}

Outcome WaypointsTask::Evaluate(const StepView& view) {
  const WaypointsParams& p = params_;
  const BodyState& s = view.sim.state();
  Termination term = CommonTermination(view, p.common, false, waypoints_[current_]);
  const double d = (waypoints_[current_] - s.p_W).norm();
  double r = (std::isfinite(d) ? p.w_progress * (distance_ - d) : 0.0) - Penalties(view, p.common);
  distance_ = d;
  bool success = false;
  if (term == Termination::kNone && d < p.accept_radius) {
    r += p.reach_bonus;
    if (current_ == p.num_waypoints) {
      success = true;
      term = Termination::kSuccess;
    } else {
      ++current_;
      distance_ = (waypoints_[current_] - s.p_W).norm();
      const Vector3d leg = waypoints_[current_] - waypoints_[current_ - 1];
      target_.p_W = waypoints_[current_];
      target_.yaw = std::atan2(leg.y(), leg.x());
    }
  }
  return Finish(r, term, success, p.common);
}

void WaypointsTask::ExtraObservation(const Simulator&, const Vector3d& p_obs_W, float* out) const {
  // The waypoint after the current one (the current one again on the last leg).
  const int next = std::min(current_ + 1, params_.num_waypoints);
  const Vector3d e = (waypoints_[next] - p_obs_W) / kObsPosScale;
  for (int i = 0; i < 3; ++i) out[i] = ClipObs(e[i], kObsBound);
  out[3] = static_cast<float>(params_.num_waypoints - current_ + 1) / static_cast<float>(params_.num_waypoints);
}

BaselineMission WaypointsTask::Baseline(const Simulator& sim) const {
  BaselineMission m;
  for (int k = 1; k <= params_.num_waypoints; ++k) m.plan.legs.push_back(MakeLeg(Leg::Kind::kGoto, waypoints_[k], "wp"));
  m.plan.legs.push_back(
      MakeLeg(Leg::Kind::kHover, waypoints_[params_.num_waypoints], "hover", params_.common.episode_time));
  return m;
}

// ---------------------------------------------------------------- PivotLanding

void PivotLandingParams::Visit(ParamVisitor& v) {
  common.Visit(v);
  v.Real(Spec("height_min", "m", "convention", "initial CG height drawn in [min, max]", Pos()), height_min);
  v.Real(Spec("height_max", "m", "convention", "initial CG height drawn in [min, max]", Pos()), height_max);
  v.Real(Spec("reset_offset", "m", "convention", "initial horizontal offset components in +-this", NonNeg()),
         reset_offset);
  v.Real(Spec("w_alive", "-", "convention", "reward per step", Range::Any()), w_alive);
  v.Real(Spec("w_pos", "1/m", "convention", "weight on the distance to the resting CG", NonNeg()), w_pos);
  v.Real(Spec("w_belly", "-", "convention", "weight on 1 - x_B . down", NonNeg()), w_belly);
  v.Real(Spec("landed_speed", "m/s", "convention", "CG speed below which a rest counts as landed", Pos()),
         landed_speed);
  v.Real(Spec("landed_rate", "rad/s", "convention", "rate norm below which a rest counts as landed", Pos()),
         landed_rate);
  v.Rule(height_min <= height_max, "height_min, height_max",
         "min must not exceed max" + RuleValues({{"height_min", height_min}, {"height_max", height_max}}));
  v.Rule(height_max + reset_offset < common.arena_radius, "height_max, reset_offset, arena_radius",
         "the start must lie inside the arena (height_max + reset_offset < arena_radius)" +
             RuleValues({{"height_max", height_max}, {"reset_offset", reset_offset}, {"arena_radius", common.arena_radius}}));
}

InitialCondition PivotLandingTask::Reset(Rng& rng, const Airframe& airframe) {
  const PivotLandingParams& p = params_;
  const double h = rng.Uniform(p.height_min, std::nextafter(p.height_max, 1e300));
  const double ox = rng.Uniform(-p.reset_offset, p.reset_offset);
  const double oy = rng.Uniform(-p.reset_offset, p.reset_offset);
  const double yaw = rng.Uniform(-kPi, kPi);
  InitialCondition ic = HoverAt(Vector3d(ox, oy, -h), yaw);
  SetTrimThrust(airframe, &ic);
  // Resting pose: belly down after pivoting forward about the tail, which
  // touches below the CG; the CG ends tail_from_cg ahead of it.
  const InitialCondition rest = LyingOnGround(airframe, 0.0, yaw);
  target_ = TaskTarget{};
  target_.p_W = Vector3d(ox + airframe.wing.tail_from_cg * std::cos(yaw),
                         oy + airframe.wing.tail_from_cg * std::sin(yaw), rest.body.p_W.z());
  target_.yaw = yaw;
  return ic;
}

Outcome PivotLandingTask::Evaluate(const StepView& view) {
  const PivotLandingParams& p = params_;
  const BodyState& s = view.sim.state();
  Termination term = CommonTermination(view, p.common, true, target_.p_W);
  const double belly = (s.q_WB * Vector3d::UnitX()).z();  // 1 when x_B points down
  // Coming to rest on the back is a crash however gently.
  if (term == Termination::kNone && view.sim.contacts().any && belly < -0.3) term = Termination::kCrash;
  const double e = (target_.p_W - s.p_W).norm();
  const double r = p.w_alive - p.w_pos * e - p.w_belly * (1.0 - belly) - Penalties(view, p.common);
  const bool landed = view.sim.contacts().any && belly > 0.95 && s.v_W.norm() < p.landed_speed &&
                      s.w_B.norm() < p.landed_rate;
  return Finish(r, term, landed, p.common);
}

BaselineMission PivotLandingTask::Baseline(const Simulator& sim) const {
  const Vector3d& p = sim.state().p_W;
  BaselineMission m;
  m.plan.legs = {MakeLeg(Leg::Kind::kLand, Vector3d(p.x(), p.y(), 0.0), "land")};
  return m;
}

}  // namespace tiltsitter::envs
