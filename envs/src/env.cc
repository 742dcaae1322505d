#include "tiltsitter/envs/env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tiltsitter/model/actuators.h"
#include "tiltsitter/model/config_io.h"

namespace tiltsitter::envs {
namespace {

// Random streams of an env, all derived from its seed: the episode stream
// gives one 64-bit episode seed per reset; the episode seed seeds the
// simulator (wind, sensors) and, on their own streams, the task's reset
// draws and the plant randomisation. So switching randomisation on or off
// leaves the initial conditions and the wind of an episode unchanged.
constexpr std::uint64_t kEpisodeStream = 100;
constexpr std::uint64_t kTaskStream = 101;
constexpr std::uint64_t kPlantStream = 102;

}  // namespace

Env::Env(const EnvConfig& config) : config_(config) {
  task_ = MakeTask(config_.task);
  ApplyOptions(config_.task_options, "task_options (" + config_.task + ")", VisitFn::Of(*task_));
  Validate(*task_, "task_options (" + config_.task + ")");
  if (config_.physics_steps_per_action < 1) {
    throw ConfigError("physics_steps_per_action = " + std::to_string(config_.physics_steps_per_action) +
                      ": must be >= 1");
  }
  if (config_.observation_source == "state") {
    source_ = ObservationSource::kState;
  } else if (config_.observation_source == "sensors") {
    source_ = ObservationSource::kSensors;
  } else {
    throw ConfigError("observation_source = '" + config_.observation_source + "': must be 'state' or 'sensors'");
  }
  ValidateRandomization(config_.randomization);
  if (const auto low = task_->lowest_start()) {
    // Upright, the tail touches the ground tail_from_cg below the CG: a start lower than that is
    // inside the ground (the first step would end the episode as a crash or a divergence).
    const double tail = config_.sim.airframe.wing.tail_from_cg;
    if (!(low->height > tail)) {
      throw ConfigError("task_options (" + config_.task + "): " + low->from + " = " + ShortestDecimal(low->height) +
                        " m: the lowest start must be above the tail's " + ShortestDecimal(tail) +
                        " m below the CG (the aircraft would start inside the ground)");
    }
  }
  sim_ = std::make_unique<Simulator>(config_.sim);  // validates the plant
  mode_ = MakeActionMode(config_.action_mode, config_.sim, config_.residual_scale);
  sim_->set_sensors_enabled(SensorsNeeded());
  act_dim_ = mode_->dim();
  obs_dim_ = kObsCommonDim + act_dim_ + task_->extra_obs_dim();
  ObservationBounds(*task_, act_dim_, &obs_low_, &obs_high_);
  action_.assign(act_dim_, 0.0f);
  prev_action_.assign(act_dim_, 0.0f);
  if (!(control_dt() <= task_->common().episode_time)) {
    // The episode is round(episode_time / period) steps (at least one): a period above the episode
    // time would fly past it in one step (a 0.01 Hz control rate stepped 100 s of a 10 s episode,
    // and nothing could interrupt it).
    throw ConfigError("control period " + ShortestDecimal(control_dt()) + " s (" +
                      std::to_string(config_.physics_steps_per_action) + " physics steps) is longer than the episode: " +
                      "task_options episode_time = " + ShortestDecimal(task_->common().episode_time) +
                      " s (" + config_.task + "); raise the control rate or the episode time");
  }
  max_steps_ = std::max<std::int64_t>(1, std::llround(task_->common().episode_time / control_dt()));
  Seed(0);
}

Env::~Env() = default;

double Env::control_dt() const { return config_.sim.sim.physics_dt * config_.physics_steps_per_action; }

bool Env::SensorsNeeded() const { return source_ == ObservationSource::kSensors || mode_->needs_sensors(); }

void Env::Seed(std::uint64_t seed) { episode_rng_.Seed(seed, kEpisodeStream); }

void Env::Reset(float* obs) {
  const std::uint64_t episode_seed = episode_seed_ = episode_rng_.engine()();
  thrust_scale_ = 1.0;
  if (config_.randomization.enabled) {
    Rng plant_rng(episode_seed, kPlantStream);
    RandomizedPlant plant = Randomize(config_.sim, config_.randomization, plant_rng);
    sim_ = std::make_unique<Simulator>(plant.config);
    sim_->set_sensors_enabled(SensorsNeeded());
    thrust_scale_ = plant.thrust_scale;
  }
  Rng task_rng(episode_seed, kTaskStream);
  const InitialCondition ic = task_->Reset(task_rng, sim_->config().airframe);
  sim_->Reset(episode_seed, ic);
  // The autopilot knows the start state of its actuators (it commands them there).
  modelled_.Reset(config_.sim.airframe, sim_->actuator_state());
  p_start_W_ = ic.body.p_W;
  v_start_W_ = ic.body.v_W;
  mode_->Reset(*sim_, *task_);
  if (!mode_->ActionFromActuators(sim_->actuator_state(), *sim_, prev_action_.data())) {
    std::fill(prev_action_.begin(), prev_action_.end(), 0.0f);
  }
  episode_steps_ = 0;
  has_episode_ = true;
  info_.termination = Termination::kNone;
  info_.success = false;
  info_.action_clipped = false;
  FillInfo();
  Observe(obs);
}

int Env::FirstNonFinite(const float* action, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(action[i])) return i;
  }
  return -1;
}

StepResult Env::Step(const float* action, float* obs) {
  if (!has_episode_) throw std::logic_error("Env::Step before the first Reset: reset the env to start an episode");
  const int bad = FirstNonFinite(action, act_dim_);
  if (bad >= 0) {
    throw std::invalid_argument("action[" + std::to_string(bad) + "] = " + std::to_string(action[bad]) +
                                ": must be finite");
  }
  bool clipped = false;
  for (int i = 0; i < act_dim_; ++i) {
    const float a = action[i];
    action_[i] = a < -1.0f ? -1.0f : (a > 1.0f ? 1.0f : a);
    clipped |= action_[i] != a;
  }
  mode_->SetAction(action_.data(), *sim_, task_->target());
  double contact_speed = 0.0;  // see StepView::contact_speed
  for (int k = 0; k < config_.physics_steps_per_action; ++k) {
    const ActuatorVector u = mode_->Command(*sim_, task_->target());
    const double speed_before = sim_->state().v_W.norm();
    sim_->Step(u);
    if (source_ == ObservationSource::kSensors) modelled_.Step(u, config_.sim.sim.physics_dt);
    if (sim_->diverged() || !StateIsSane(sim_->state())) break;  // the task terminates it as diverged
    if (sim_->contacts().any) contact_speed = std::max({contact_speed, speed_before, sim_->state().v_W.norm()});
  }
  ++episode_steps_;
  const Outcome o =
      task_->Evaluate(StepView{*sim_, action_.data(), prev_action_.data(), act_dim_, contact_speed});
  prev_action_.swap(action_);
  StepResult r;
  r.reward = o.reward;
  r.terminated = o.termination != Termination::kNone;
  r.truncated = !r.terminated && episode_steps_ >= max_steps_;
  info_.termination = r.truncated ? Termination::kTimeLimit : o.termination;
  info_.success = o.success;
  info_.action_clipped = clipped;
  FillInfo();
  Observe(obs);
  return r;
}

void Env::FillInfo() {
  info_.t = sim_->time();
  info_.episode_steps = episode_steps_;
  info_.body = sim_->state();
  info_.wind_W = sim_->wind_W();
  info_.contact = sim_->contacts();
  info_.actuator_state = sim_->actuator_state();
  info_.target = task_->target();
  info_.divergence = sim_->divergence();
  info_.thrust_scale = thrust_scale_;
  info_.mass = sim_->config().airframe.mass.mass;
}

void Env::Observe(float* obs) {
  BuildObservation(*sim_, *task_, source_, prev_action_.data(), act_dim_, p_start_W_, v_start_W_,
                   source_ == ObservationSource::kSensors ? modelled_.state() : sim_->actuator_state(), obs);
}

}  // namespace tiltsitter::envs
