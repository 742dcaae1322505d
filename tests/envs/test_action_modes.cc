// The controller-backed action modes (rates, attitude, velocity,
// velocity_heading, residual): every mode builds and steps with every task,
// is deterministic for any thread count, rejects bad actions, and flies what
// it is asked to (behaviour checks on the true state, not just "it runs").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "env_test_util.h"
#include "tiltsitter/envs/tasks.h"
#include "tiltsitter/envs/vector_env.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/wind.h"
#include "tiltsitter/sim/flight.h"

namespace tiltsitter::envs {
namespace {

using testing::ActionStream;
using testing::ConfigFor;

const std::vector<std::string> kControllerModes = {"rates", "attitude", "velocity", "velocity_heading", "residual"};
const std::vector<std::string> kTasks = {"Hover", "PivotTakeoff", "Transition", "Waypoints", "PivotLanding"};

int ExpectedDim(const std::string& mode) {
  if (mode == "velocity") return 3;
  if (mode == "rates" || mode == "attitude" || mode == "velocity_heading") return 4;
  return 6;
}

EnvConfig ModeConfig(const std::string& task, const std::string& mode) {
  EnvConfig c = ConfigFor(task);
  c.action_mode = mode;
  return c;
}

// A still start: on the target, level, at rest (Hover), so behaviour checks see only the command.
EnvConfig StillHover(const std::string& mode) {
  EnvConfig c = ModeConfig("Hover", mode);
  c.task_options = {{"reset_tilt_deg", 0}, {"reset_rate", 0}, {"reset_speed", 0}, {"reset_radius", 0}};
  return c;
}

bool InBounds(const Env& env, const std::vector<float>& obs) {
  for (int i = 0; i < env.observation_dim(); ++i) {
    if (!(obs[i] >= env.observation_low()[i] && obs[i] <= env.observation_high()[i])) return false;
  }
  return true;
}

double Wrap(double a) { return std::remainder(a, 2.0 * kPi); }  // to [-pi, pi]
double Tilt(const Env& env) { return TiltFromUp(env.info().body.q_WB); }
EulerZXY Euler(const Env& env) { return EulerZXYFromQuat(env.info().body.q_WB); }

// ---------------------------------------------------------------- every mode x every task

class ModeTask : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(ModeTask, MakesStepsStaysInBoundsAndRejectsBadActions) {
  const auto& [mode, task] = GetParam();
  Env env(ModeConfig(task, mode));
  ASSERT_EQ(env.action_dim(), ExpectedDim(mode));
  EXPECT_EQ(env.observation_dim(), kObsCommonDim + ExpectedDim(mode) + env.task().extra_obs_dim());
  std::vector<float> obs(env.observation_dim()), act(env.action_dim(), 0.0f);
  env.Seed(3);
  env.Reset(obs.data());
  ASSERT_TRUE(InBounds(env, obs));
  // Non-finite: rejected naming the entry, nothing stepped.
  act[1] = std::nanf("");
  try {
    env.Step(act.data(), obs.data());
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("action[1]"), std::string::npos) << e.what();
  }
  EXPECT_EQ(env.info().episode_steps, 0);
  act[1] = INFINITY;
  EXPECT_THROW(env.Step(act.data(), obs.data()), std::invalid_argument);
  // Out of range: clipped and flagged.
  act[1] = 0.0f;
  act[0] = -4.0f;
  env.Step(act.data(), obs.data());
  EXPECT_TRUE(env.info().action_clipped);
  EXPECT_EQ(obs[kObsCommonDim + 0], -1.0f) << "the previous-action entry shows the clipped value";
  // Random actions, through terminations and resets.
  ActionStream s(9);
  int episodes = 0;
  for (int k = 0; k < 300; ++k) {
    for (auto& x : act) x = s.Next();
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_TRUE(InBounds(env, obs)) << "step " << k;
    ASSERT_TRUE(std::isfinite(r.reward)) << "step " << k;
    if (r.terminated || r.truncated) {
      ++episodes;
      env.Reset(obs.data());
      ASSERT_TRUE(InBounds(env, obs));
    }
  }
  RecordProperty("episodes", episodes);
}

// 4 envs seeded 500.., 250 steps; actions a hover-ish bias plus noise, so episodes last a while but still end.
constexpr testing::TraceSpec kSpec{4, 250, 500};

TEST_P(ModeTask, VectorIsIdenticalForOneAndTwoThreadsAndToSingleEnvs) {
  const auto& [mode, task] = GetParam();
  EnvConfig c = ModeConfig(task, mode);
  c.sim.wind = WindPreset("paper_outdoor");  // turbulence and gusts: the wind streams matter too
  const std::vector<float> actions = testing::StreamActions(kSpec, ExpectedDim(mode), 77, 0.5f);
  const testing::Trace t1 = testing::RunVector(c, kSpec, 1, actions);
  EXPECT_TRUE(testing::BitwiseEqual(t1, testing::RunVector(c, kSpec, 2, actions)));
  EXPECT_TRUE(testing::BitwiseEqual(t1, testing::RunSingles(c, kSpec, actions)));
  // Different seeds give different trajectories.
  std::vector<std::uint64_t> seeds = {1, 2};
  VectorEnv v(c, 2, 2);
  v.Reset(seeds.data(), nullptr);
  const auto& o = v.buffers(v.current()).obs;
  EXPECT_FALSE(std::equal(o.begin(), o.begin() + v.observation_dim(), o.begin() + v.observation_dim()));
}

INSTANTIATE_TEST_SUITE_P(Modes, ModeTask,
                         ::testing::Combine(::testing::ValuesIn(kControllerModes), ::testing::ValuesIn(kTasks)),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_" + std::get<1>(info.param);
                         });

TEST(ActionModes, UnknownModeListsEveryAvailableOne) {
  EnvConfig c = ModeConfig("Hover", "joystick");
  try {
    Env env(c);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'joystick': unknown"), std::string::npos) << m;
    EXPECT_NE(m.find("'actuators', 'rates', 'attitude', 'velocity', 'velocity_heading', 'residual'"),
              std::string::npos)
        << m;
  }
  c = ModeConfig("Hover", "rates");
  c.sim.controller.variant = "xyz";
  EXPECT_THROW(Env{c}, ConfigError);
  c = ModeConfig("Hover", "residual");
  c.residual_scale = 0.0;
  EXPECT_THROW(Env{c}, ConfigError);
  c.residual_scale = std::nan("");
  EXPECT_THROW(Env{c}, ConfigError);
}

// ---------------------------------------------------------------- behaviour

// The thrust action that carries the plant's weight: the controller's
// specific thrust is for its own mass model (0.4561 kg, the airframe file),
// the plant weighs 0.489 kg (the paper), so hover is a little above g.
float HoverThrustAction(const Env& env) {
  const SimConfig& c = env.simulator().config();
  return static_cast<float>(c.airframe.mass.mass / c.controller.model.mass - 1.0);
}

// Zero body-rate setpoints at hover thrust: the INDI rate loop holds the
// aircraft upright (it only integrates the gyro bias, ~0.005 rad/s), the
// thrust setpoint carries the weight.
TEST(RatesMode, ZeroRatesAtHoverThrustStaysUprightForFiveSeconds) {
  Env env(StillHover("rates"));
  std::vector<float> obs(env.observation_dim());
  env.Seed(1);
  env.Reset(obs.data());
  const double z0 = env.info().body.p_W.z();
  const std::vector<float> act = {0, 0, 0, HoverThrustAction(env)};
  double max_tilt = 0, max_rate = 0;
  for (int k = 0; k < 500; ++k) {
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_FALSE(r.terminated) << "step " << k << ": " << TerminationName(env.info().termination);
    max_tilt = std::max(max_tilt, Tilt(env));
    max_rate = std::max(max_rate, env.info().body.w_B.norm());
  }
  EXPECT_LT(max_tilt, 3.0 * kDegToRad);  // bias x 5 s is 1.4 deg; the tolerance leaves room for the filters
  EXPECT_LT(max_rate, 0.1);
  // Open loop in height (no position loop): drag and the rotors' slipstream on
  // the wing change the balance a little, so allow a slow drift, not a fall
  // (at g, the controller's own hover thrust, it falls 8.7 m in these 5 s).
  EXPECT_LT(std::abs(env.info().body.p_W.z() - z0), 1.5);
  std::printf("rates hover: max tilt %.2f deg, max rate %.3f rad/s, dz %.2f m, drift %.2f m\n", max_tilt * kRadToDeg,
              max_rate, env.info().body.p_W.z() - z0, (env.info().body.p_W - env.info().target.p_W).norm());
}

TEST(RatesMode, ARollRateCommandRollsTheRightWay) {
  Env env(StillHover("rates"));
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  const float p_cmd = 0.2f;  // x 100 deg/s = 20 deg/s about x_B
  const std::vector<float> act = {p_cmd, 0, 0, 0};
  for (int k = 0; k < 50; ++k) env.Step(act.data(), obs.data());  // 0.5 s
  const double roll = Euler(env).roll;
  // 20 deg/s for 0.5 s is 10 deg, less the rate loop's rise (1 / ref_rate = 0.125 s).
  EXPECT_GT(roll, 6.0 * kDegToRad);
  EXPECT_LT(roll, 11.0 * kDegToRad);
}

TEST(AttitudeMode, ATenDegreeRollCommandIsReachedAndHeld) {
  Env env(StillHover("attitude"));
  std::vector<float> obs(env.observation_dim());
  env.Seed(2);
  env.Reset(obs.data());
  const double yaw0 = env.info().target.yaw;  // the start heading
  const GuidanceParams& gp = env.simulator().config().controller.guidance;
  const std::vector<float> act = {static_cast<float>(10.0 * kDegToRad / gp.max_roll), 0.0f,
                                  static_cast<float>(yaw0 / kPi), 0.0f};
  for (int k = 0; k < 150; ++k) {
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_FALSE(r.terminated) << "step " << k;
    if (k >= 100) {  // after 1 s
      const EulerZXY e = Euler(env);
      EXPECT_NEAR(e.roll, 10.0 * kDegToRad, 1.5 * kDegToRad) << "step " << k;
      EXPECT_NEAR(e.pitch, 0.0, 1.5 * kDegToRad) << "step " << k;
      EXPECT_NEAR(Wrap(e.yaw - yaw0), 0.0, 2.0 * kDegToRad) << "step " << k;
    }
  }
  // Banked right (roll > 0 about x_B... y_B down-right): the thrust pulls towards +y_B, i.e. right of the heading.
  const Vector3d right_W(-std::sin(yaw0), std::cos(yaw0), 0.0);
  EXPECT_GT(env.info().body.v_W.dot(right_W), 0.5);
}

TEST(AttitudeMode, PitchScalingIsPiecewiseLinearThroughHover) {
  GuidanceParams g;
  EXPECT_EQ(ScalePitch(0.0f, g), 0.0);
  EXPECT_DOUBLE_EQ(ScalePitch(-1.0f, g), g.max_pitch_down);
  EXPECT_DOUBLE_EQ(ScalePitch(1.0f, g), g.max_pitch_up);
  EXPECT_DOUBLE_EQ(ScalePitch(-0.5f, g), 0.5 * g.max_pitch_down);
  EXPECT_DOUBLE_EQ(ScaleThrust(0.0f), kGravity);
  EXPECT_DOUBLE_EQ(ScaleThrust(-1.0f), 0.0);
}

TEST(VelocityMode, OneMetrePerSecondNorthMovesNorth) {
  Env env(StillHover("velocity"));
  std::vector<float> obs(env.observation_dim());
  env.Seed(4);
  env.Reset(obs.data());
  const Vector3d p0 = env.info().body.p_W;
  const GuidanceParams& gp = env.simulator().config().controller.guidance;
  const std::vector<float> act = {static_cast<float>(1.0 / gp.max_airspeed), 0.0f, 0.0f};
  Vector3d v_mean = Vector3d::Zero();
  for (int k = 0; k < 500; ++k) {
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_FALSE(r.terminated) << "step " << k << ": " << TerminationName(env.info().termination);
    if (k >= 300) v_mean += env.info().body.v_W / 200.0;  // the last 2 s
  }
  // The speed loop (gain 2/s) settles in ~2 s; the INS feeds it from GPS at 10 Hz.
  EXPECT_NEAR(v_mean.x(), 1.0, 0.2);
  EXPECT_NEAR(v_mean.y(), 0.0, 0.2);
  EXPECT_NEAR(v_mean.z(), 0.0, 0.2);
  const Vector3d d = env.info().body.p_W - p0;
  EXPECT_GT(d.x(), 3.0);  // >= 5 s at 1 m/s less the ~1 s rise
  EXPECT_LT(std::abs(d.y()), 1.0);
  EXPECT_LT(Tilt(env), 10.0 * kDegToRad);
}

TEST(VelocityMode, HeadingCommandTurnsTheAircraftInPlace) {
  Env env(StillHover("velocity_heading"));
  std::vector<float> obs(env.observation_dim());
  env.Seed(5);
  env.Reset(obs.data());
  const double yaw0 = env.info().target.yaw;
  const double yaw_cmd = Wrap(yaw0 + 60.0 * kDegToRad);
  const std::vector<float> act = {0.0f, 0.0f, 0.0f, static_cast<float>(yaw_cmd / kPi)};
  const Vector3d p0 = env.info().body.p_W;
  for (int k = 0; k < 800; ++k) env.Step(act.data(), obs.data());
  // Heading rate limit 15 deg/s: 60 deg take 4 s, then the 1/s loop settles.
  EXPECT_NEAR(Wrap(Euler(env).yaw - yaw_cmd), 0.0, 3.0 * kDegToRad);
  EXPECT_LT((env.info().body.p_W - p0).norm(), 1.5);  // zero velocity: it stays roughly in place
}

// Zero residual = the baseline controller alone: bitwise the flight of
// core RunFlight on the same scenario, plant, wind and seed.
TEST(ResidualMode, ZeroResidualReproducesRunFlightBitwise) {
  EnvConfig c = StillHover("residual");
  c.sim.wind = WindPreset("paper_outdoor");
  c.task_options["episode_time"] = 4.0;
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  env.Seed(11);
  env.Reset(obs.data());

  Scenario sc;
  sc.name = "hover";
  sc.start_W = env.info().target.p_W;
  sc.start_yaw = env.info().target.yaw;
  const BaselineMission mission = env.task().Baseline(env.simulator());
  ASSERT_EQ(mission.plan.legs.size(), 1u);
  sc.plan = mission.plan;
  sc.max_time = 4.0;
  FlightOptions opt;
  opt.log_rate = 100.0;  // one row per env step
  const FlightResult ref = RunFlight(c.sim, sc, env.episode_seed(), opt);
  const FlightLog& log = ref.log;
  ASSERT_GE(log.rows(), 390u);
  const char* cols[] = {"p_N", "p_E", "p_D", "v_N", "v_E", "v_D", "p", "q", "r",
                        "act_tilt_L", "act_thrust_L", "act_thrust_R", "act_elevon_R"};
  std::vector<int> idx;
  for (const char* name : cols) {
    idx.push_back(log.column(name));
    ASSERT_GE(idx.back(), 0) << name;
  }
  const std::vector<float> zero(6, 0.0f);
  for (std::size_t j = 1; j < log.rows(); ++j) {  // row j: the state after 10 j physics steps
    const StepResult r = env.Step(zero.data(), obs.data());
    ASSERT_FALSE(r.terminated);
    const EnvInfo& info = env.info();
    const double mine[] = {info.body.p_W.x(), info.body.p_W.y(), info.body.p_W.z(), info.body.v_W.x(),
                           info.body.v_W.y(), info.body.v_W.z(), info.body.w_B.x(), info.body.w_B.y(),
                           info.body.w_B.z(), info.actuator_state[kTiltL], info.actuator_state[kThrustL],
                           info.actuator_state[kThrustR], info.actuator_state[kElevonR]};
    for (std::size_t c2 = 0; c2 < idx.size(); ++c2) {
      ASSERT_EQ(mine[c2], log.columns[idx[c2]][j]) << cols[c2] << " at t = " << info.t;
    }
  }
  // And the baseline actually flies: it holds the hover in the outdoor wind.
  EXPECT_LT((env.info().body.p_W - env.info().target.p_W).norm(), 1.0);
}

TEST(ResidualMode, AThrustResidualIsAddedToTheBaseline) {
  EnvConfig c = StillHover("residual");
  Env base(c), up(c);
  std::vector<float> obs(base.observation_dim());
  base.Reset(obs.data());
  up.Reset(obs.data());
  const std::vector<float> zero(6, 0.0f), more = {0, 0, 1, 1, 0, 0};
  for (int k = 0; k < 30; ++k) base.Step(zero.data(), obs.data()), up.Step(more.data(), obs.data());
  // +0.25 x half the thrust range on each motor, against the baseline's altitude hold: it climbs at first.
  EXPECT_LT(up.info().body.p_W.z(), base.info().body.p_W.z() - 0.1);
  const auto& mode = dynamic_cast<const ResidualMode&>(up.action_mode());
  const Airframe& a = up.simulator().config().airframe;
  const double expected = std::min(mode.baseline_command()[kThrustL] + 0.25 * 0.5 * a.rotor.max_thrust(),
                                   a.rotor.max_thrust());
  EXPECT_NEAR(up.simulator().actuators().command()[kThrustL], expected, 1e-12);
}

// Every task's baseline plan is one the FlightManager can fly: in calm air it
// does the task (Hover, PivotTakeoff, PivotLanding) with zero residual.
TEST(ResidualMode, TheBaselineDoesTheSimpleTasks) {
  for (const char* task : {"Hover", "PivotTakeoff", "PivotLanding"}) {
    Env env(ModeConfig(task, "residual"));
    std::vector<float> obs(env.observation_dim());
    env.Seed(21);
    env.Reset(obs.data());
    const std::vector<float> zero(6, 0.0f);
    StepResult r;
    bool success = false;
    while (!r.terminated && !r.truncated) {
      r = env.Step(zero.data(), obs.data());
      success = env.info().success;
    }
    EXPECT_FALSE(r.terminated && env.info().termination != Termination::kSuccess)
        << task << ": " << TerminationName(env.info().termination) << " at t = " << env.info().t;
    EXPECT_TRUE(success) << task;
  }
}

// ---------------------------------------------------------------- divergence

TEST(Divergence, ASimulatorDivergenceTerminatesWithItsReasonInInfo) {
  for (const char* mode : {"actuators", "rates"}) {
    Env env(StillHover(mode));
    std::vector<float> obs(env.observation_dim());
    env.Reset(obs.data());
    Wrench w;
    w.force_B = Vector3d(std::nan(""), 0, 0);
    const_cast<Simulator&>(env.simulator()).set_disturbance_B(w);  // the NaN hook of the simulator
    std::vector<float> act(env.action_dim(), 0.0f);
    const StepResult r = env.Step(act.data(), obs.data());
    EXPECT_TRUE(r.terminated) << mode;
    EXPECT_EQ(env.info().termination, Termination::kDiverged) << mode;
    EXPECT_EQ(env.info().divergence, Divergence::kNanWrench) << mode;
    EXPECT_TRUE(InBounds(env, obs)) << mode;
    env.Reset(obs.data());
    EXPECT_EQ(env.info().divergence, Divergence::kNone);
  }
}

}  // namespace
}  // namespace tiltsitter::envs
