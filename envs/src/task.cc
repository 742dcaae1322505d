#include "tiltsitter/envs/task.h"

#include <algorithm>
#include <cmath>

#include "tiltsitter/envs/tasks.h"

namespace tiltsitter::envs {

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kNone: return "none";
    case Termination::kSuccess: return "success";
    case Termination::kCrash: return "crash";
    case Termination::kAttitude: return "attitude";
    case Termination::kArena: return "arena";
    case Termination::kDiverged: return "diverged";
    case Termination::kTimeLimit: return "time_limit";
  }
  return "?";
}

void CommonTaskParams::Visit(ParamVisitor& v) {
  v.Real(Spec("episode_time", "s", "convention", "truncation time", Range::Positive()), episode_time);
  v.Real(Spec("crash_penalty", "-", "convention", "reward subtracted on a failure termination",
              Range::NonNegative()), crash_penalty);
  v.Real(Spec("crash_speed", "m/s", "convention", "impact speed (CG, per physics step) above which a ground contact is a crash",
              Range::Positive()), crash_speed);
  v.Real(DegSpec("max_tilt_deg", "convention", "thrust-axis angle from up that terminates",
                 Range{0, 180, true, false}), max_tilt);
  v.Real(Spec("arena_radius", "m", "convention", "distance from the arena centre that terminates",
              Range::Positive()), arena_radius);
  v.Real(Spec("w_rate", "1/(rad/s)", "convention", "reward weight on |w_B|", Range::NonNegative()), w_rate);
  v.Real(Spec("w_smooth", "-", "convention", "reward weight on the mean squared action change",
              Range::NonNegative()), w_smooth);
}

const std::vector<std::string>& TaskNames() {
  static const std::vector<std::string> names = {"Hover", "PivotTakeoff", "Transition", "Waypoints",
                                                 "PivotLanding"};
  return names;
}

std::unique_ptr<Task> MakeTask(std::string_view name) {
  if (name == "Hover") return std::make_unique<HoverTask>();
  if (name == "PivotTakeoff") return std::make_unique<PivotTakeoffTask>();
  if (name == "Transition") return std::make_unique<TransitionTask>();
  if (name == "Waypoints") return std::make_unique<WaypointsTask>();
  if (name == "PivotLanding") return std::make_unique<PivotLandingTask>();
  std::string valid;
  for (const auto& n : TaskNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("task = '" + std::string(name) + "': unknown; valid tasks: " + valid);
}

double TiltFromUp(const Quaterniond& q_WB) {
  // Thrust axis -z_B in W; up is -z_W, so cos(tilt) = (R_WB e_z).z.
  const double c = (q_WB * Vector3d::UnitZ()).z();
  return std::acos(std::clamp(c, -1.0, 1.0));
}

bool StateIsSane(const BodyState& s) {
  // The bounds are the simulator's ([sim] max_speed, max_body_rate, max_distance: diverged()).
  return s.p_W.allFinite() && s.v_W.allFinite() && s.w_B.allFinite() && s.q_WB.coeffs().allFinite();
}

double ActionChange(const StepView& view) {
  double sum = 0.0;
  for (int i = 0; i < view.action_dim; ++i) {
    const double d = static_cast<double>(view.action[i]) - view.prev_action[i];
    sum += d * d;
  }
  return view.action_dim > 0 ? sum / view.action_dim : 0.0;
}

Termination CommonTermination(const StepView& view, const CommonTaskParams& p, bool contact_allowed,
                              const Vector3d& arena_center_W) {
  const Simulator& sim = view.sim;
  const BodyState& s = sim.state();
  // A diverged simulator keeps its last good state, so its flag is what tells.
  if (sim.diverged() || !StateIsSane(s)) return Termination::kDiverged;
  if (sim.contacts().any && !contact_allowed) return Termination::kCrash;
  if (view.contact_speed > p.crash_speed) return Termination::kCrash;  // max over the physics steps, Env::Step
  if (TiltFromUp(s.q_WB) > p.max_tilt) return Termination::kAttitude;
  if ((s.p_W - arena_center_W).norm() > p.arena_radius) return Termination::kArena;
  return Termination::kNone;
}

Vector3d UniformInBall(Rng& rng, double r) {
  // Rejection from the cube; bounded so the number of draws stays finite.
  Vector3d v = Vector3d::Zero();
  for (int k = 0; k < 64; ++k) {
    v = Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    if (v.squaredNorm() <= 1.0) break;
  }
  return r * v;
}

}  // namespace tiltsitter::envs
