// Task logic of the single env: reset distributions, rewards, termination,
// truncation, option and action validation, seeding, randomisation.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "env_test_util.h"
#include "tiltsitter/envs/tasks.h"

namespace tiltsitter::envs {
namespace {

using testing::ActionStream;
using testing::ConfigFor;
using testing::TrimAction;

bool InBounds(const Env& env, const std::vector<float>& obs) {
  for (int i = 0; i < env.observation_dim(); ++i) {
    if (!(obs[i] >= env.observation_low()[i] && obs[i] <= env.observation_high()[i])) return false;
  }
  return true;
}

class EveryTask : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryTask, SameSeedSameTrajectoryDifferentSeedDiffers) {
  Env a(ConfigFor(GetParam())), b(ConfigFor(GetParam())), c(ConfigFor(GetParam()));
  std::vector<float> oa(a.observation_dim()), ob(oa.size()), oc(oa.size());
  a.Seed(7), b.Seed(7), c.Seed(8);
  a.Reset(oa.data()), b.Reset(ob.data()), c.Reset(oc.data());
  EXPECT_EQ(oa, ob);
  EXPECT_NE(oa, oc);
  ActionStream actions(1);
  std::vector<float> act(a.action_dim());
  for (int k = 0; k < 200; ++k) {
    for (auto& x : act) x = actions.Next();
    const StepResult ra = a.Step(act.data(), oa.data());
    const StepResult rb = b.Step(act.data(), ob.data());
    ASSERT_EQ(oa, ob) << "step " << k;
    ASSERT_EQ(ra.reward, rb.reward) << "step " << k;
    ASSERT_TRUE(InBounds(a, oa)) << "step " << k;
    if (ra.terminated || ra.truncated) {
      a.Reset(oa.data()), b.Reset(ob.data());
      ASSERT_EQ(oa, ob);
    }
  }
}

TEST_P(EveryTask, ResetObservationIsInsideTheBoundsAndHasTheDocumentedSize) {
  Env env(ConfigFor(GetParam()));
  EXPECT_EQ(env.observation_dim(), kObsCommonDim + 6 + env.task().extra_obs_dim());
  std::vector<float> obs(env.observation_dim());
  for (int seed = 0; seed < 20; ++seed) {
    env.Seed(seed);
    env.Reset(obs.data());
    EXPECT_TRUE(InBounds(env, obs)) << "seed " << seed;
    EXPECT_EQ(env.info().termination, Termination::kNone);
  }
}

TEST_P(EveryTask, NonFiniteActionThrowsAndOutOfRangeIsClippedAndFlagged) {
  Env env(ConfigFor(GetParam()));
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  std::vector<float> act = TrimAction(env);
  act[3] = std::nanf("");
  try {
    env.Step(act.data(), obs.data());
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("action[3]"), std::string::npos) << e.what();
  }
  act[3] = act[2];
  env.Step(act.data(), obs.data());
  EXPECT_FALSE(env.info().action_clipped);
  act[4] = 3.0f;
  env.Step(act.data(), obs.data());
  EXPECT_TRUE(env.info().action_clipped);
  // The previous-action entries of the observation show the clipped value.
  EXPECT_EQ(obs[kObsCommonDim + 4], 1.0f);
}

INSTANTIATE_TEST_SUITE_P(Tasks, EveryTask,
                         ::testing::Values("Hover", "PivotTakeoff", "Transition", "Waypoints", "PivotLanding"));

TEST(Hover, ResetStartsWithinTheResetRadiusOfTheTarget) {
  EnvConfig c = ConfigFor("Hover");
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  double max_offset = 0;
  for (int seed = 0; seed < 50; ++seed) {
    env.Seed(seed);
    env.Reset(obs.data());
    const double e = (env.info().target.p_W - env.info().body.p_W).norm();
    max_offset = std::max(max_offset, e);
    // The observation carries the same error, scaled by kObsPosScale.
    EXPECT_NEAR(obs[15] * kObsPosScale, env.info().target.p_W.x() - env.info().body.p_W.x(), 1e-5);
  }
  EXPECT_LE(max_offset, 1.0);
  EXPECT_GT(max_offset, 0.5);  // the ball is actually used
}

// reset_distance puts the start exactly that far from the target, in every
// direction (used to evaluate policies "started 1 m from the target").
TEST(Hover, ResetDistanceStartsExactlyThatFar) {
  EnvConfig c = ConfigFor("Hover");
  c.task_options = {{"reset_distance", 1.0}};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  Vector3d sum = Vector3d::Zero();
  for (int seed = 0; seed < 50; ++seed) {
    env.Seed(seed);
    env.Reset(obs.data());
    const Vector3d d = env.info().body.p_W - env.info().target.p_W;
    EXPECT_NEAR(d.norm(), 1.0, 1e-12) << "seed " << seed;
    sum += d;
  }
  EXPECT_LT(sum.norm() / 50, 0.4);  // directions spread, not one fixed offset
  EnvConfig bad = ConfigFor("Hover");
  bad.task_options = {{"reset_distance", 50.0}};  // beyond the 10 m arena
  EXPECT_THROW(Env{bad}, ConfigError);
}

TEST(Hover, TrimmedLevelHoverSurvivesUntilTheTimeLimitExactly) {
  EnvConfig c = ConfigFor("Hover");
  c.task_options = {{"episode_time", 0.5}, {"reset_tilt_deg", 0}, {"reset_rate", 0}, {"reset_speed", 0},
                    {"reset_radius", 0}};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  const std::vector<float> act = TrimAction(env);
  for (int k = 1; k <= 50; ++k) {
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_FALSE(r.terminated) << "step " << k << " " << TerminationName(env.info().termination);
    ASSERT_EQ(r.truncated, k == 50) << "step " << k;
    // Hovering in place: close to the alive bonus (1 per step).
    EXPECT_GT(r.reward, 0.8) << "step " << k;
  }
  EXPECT_EQ(env.info().termination, Termination::kTimeLimit);
  EXPECT_TRUE(env.info().success);
}

TEST(Hover, MotorsOffFallsAndCrashesWithThePenalty) {
  EnvConfig c = ConfigFor("Hover");
  // A wing without thrust tumbles: lift the tilt limit so the ground ends it.
  c.task_options = {{"arena_radius", 30}, {"max_tilt_deg", 180}};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  std::vector<float> act = TrimAction(env);
  act[2] = act[3] = -1.0f;  // zero thrust
  StepResult r;
  int k = 0;
  for (; k < 300 && !r.terminated; ++k) r = env.Step(act.data(), obs.data());
  ASSERT_TRUE(r.terminated);
  // Falling 10 m takes at least the drag-free sqrt(2 h / g) = 1.43 s (less
  // the 1 m reset radius); drag makes it longer.
  EXPECT_GE(k * env.control_dt(), std::sqrt(2 * 9.0 / kGravity));
  EXPECT_LT(k * env.control_dt(), 3.0);
  EXPECT_EQ(env.info().termination, Termination::kCrash);
  EXPECT_LT(r.reward, -90.0);  // crash_penalty 100 dominates the step reward
}

TEST(PivotTakeoff, LyingStillIsNotACrashAndEarnsLessThanHovering) {
  Env env(ConfigFor("PivotTakeoff"));
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  EXPECT_NEAR(obs[18] * kObsPosScale, 0.01, 0.01);  // CG just above the ground
  std::vector<float> act = TrimAction(env);
  act[2] = act[3] = -1.0f;
  for (int k = 0; k < 100; ++k) {
    const StepResult r = env.Step(act.data(), obs.data());
    ASSERT_FALSE(r.terminated) << TerminationName(env.info().termination);
    // Less than hovering at the target (up to 1 per step), but above 0: waiting on the ground
    // must return more than a crash (-100) that ends the episode early.
    EXPECT_GT(r.reward, 0.0);
    EXPECT_LT(r.reward, 0.5);
    EXPECT_TRUE(env.info().contact.any);
  }
  EXPECT_FALSE(env.info().success);
  // The target is above the tail, altitude 2 m.
  EXPECT_NEAR(env.info().target.p_W.z(), -2.0, 1e-12);
  const Vector3d d = env.info().target.p_W - env.info().body.p_W;
  EXPECT_NEAR(std::hypot(d.x(), d.y()), env.simulator().config().airframe.wing.tail_from_cg, 0.02);
}

TEST(PivotLanding, DroppingFromOneMetreIsAHardContact) {
  Env env(ConfigFor("PivotLanding"));
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  std::vector<float> act = TrimAction(env);
  act[2] = act[3] = -1.0f;
  StepResult r;
  for (int k = 0; k < 200 && !r.terminated; ++k) r = env.Step(act.data(), obs.data());
  ASSERT_TRUE(r.terminated);
  EXPECT_EQ(env.info().termination, Termination::kCrash);
}

TEST(Transition, TargetSwitchesFromForwardToHoverAtForwardTime) {
  EnvConfig c = ConfigFor("Transition");
  c.task_options = {{"forward_time", 0.2}};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  const int extra = kObsCommonDim + env.action_dim();
  EXPECT_EQ(obs[extra + 2], 1.0f);
  const double v = std::hypot(obs[extra], obs[extra + 1]) * kObsSpeedScale;
  EXPECT_GE(v, 12.0 - 1e-5);
  EXPECT_LE(v, 16.0 + 1e-5);
  const std::vector<float> act = TrimAction(env);
  for (int k = 1; k <= 25; ++k) {
    env.Step(act.data(), obs.data());
    EXPECT_EQ(obs[extra + 2], k * env.control_dt() < 0.2 - 1e-9 ? 1.0f : 0.0f) << "step " << k;
  }
  EXPECT_EQ(obs[extra], 0.0f);
}

TEST(Waypoints, ReachingEveryWaypointEndsTheEpisodeWithSuccess) {
  EnvConfig c = ConfigFor("Waypoints");
  // Acceptance radius larger than any leg: one waypoint is reached per step.
  // Legs of 10 m: every waypoint lies within 49 m of the start.
  c.task_options = {{"num_waypoints", 3}, {"accept_radius", 49}, {"leg_max", 10}, {"leg_min", 10}};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  env.Reset(obs.data());
  const auto& task = static_cast<const WaypointsTask&>(env.task());
  for (int k = 1; k <= 3; ++k) {
    EXPECT_NEAR((task.waypoint(k) - task.waypoint(k - 1)).head<2>().norm(), 10.0, 1e-9);
  }
  const std::vector<float> act = TrimAction(env);
  StepResult r = env.Step(act.data(), obs.data());
  EXPECT_FALSE(r.terminated);
  EXPECT_GT(r.reward, 9.0);  // reach bonus 10
  r = env.Step(act.data(), obs.data());
  EXPECT_FALSE(r.terminated);
  r = env.Step(act.data(), obs.data());
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(env.info().termination, Termination::kSuccess);
  EXPECT_TRUE(env.info().success);
}

TEST(Options, UnknownKeyAndOutOfRangeValueAreRejectedByName) {
  EnvConfig c = ConfigFor("Hover");
  c.task_options = {{"altitud", 5}};
  try {
    Env env(c);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("altitud"), std::string::npos) << m;
    EXPECT_NE(m.find("valid keys: episode_time"), std::string::npos) << m;
  }
  c.task_options = {{"altitude", -5}};
  try {
    Env env(c);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("altitude = -5: must be > 0"), std::string::npos) << e.what();
  }
  c.task_options = {{"num_waypoints", 2.5}};
  c.task = "Waypoints";
  EXPECT_THROW(Env{c}, ConfigError);
}

TEST(Options, BadModeTaskAndSizesAreRejected) {
  EnvConfig m = ConfigFor("Hover");
  m.action_mode = "joystick";
  EXPECT_THROW(Env{m}, ConfigError);
  EnvConfig c = ConfigFor("Hoover");
  EXPECT_THROW(Env{c}, ConfigError);
  c = ConfigFor("Hover");
  c.physics_steps_per_action = 0;
  EXPECT_THROW(Env{c}, ConfigError);
  c = ConfigFor("Hover");
  c.randomization.wind_presets = {"hurricane"};
  EXPECT_THROW(Env{c}, ConfigError);
}

TEST(Randomization, DrawsThePlantPerEpisodeWithinItsRangeAndKeepsTheInitialState) {
  EnvConfig c = ConfigFor("Hover");
  Env nominal(c);
  c.randomization.enabled = true;
  Env a(c), b(c);
  std::vector<float> obs(a.observation_dim());
  const double m0 = c.sim.airframe.mass.mass;
  std::vector<double> masses;
  for (int k = 0; k < 10; ++k) {
    a.Reset(obs.data());
    b.Reset(obs.data());
    nominal.Reset(obs.data());
    masses.push_back(a.info().mass);
    EXPECT_EQ(a.info().mass, b.info().mass);  // same seed, same plant
    EXPECT_GE(a.info().mass, 0.9 * m0);
    EXPECT_LE(a.info().mass, 1.1 * m0);
    EXPECT_GE(a.info().thrust_scale, 0.9);
    EXPECT_LE(a.info().thrust_scale, 1.1);
    // Randomisation has its own stream: the initial state does not move.
    EXPECT_EQ(a.info().body.p_W, nominal.info().body.p_W);
    EXPECT_EQ(nominal.info().mass, m0);
  }
  EXPECT_NE(masses.front(), masses.back());
}

TEST(Randomization, WindPresetsAreDrawnFromTheList) {
  EnvConfig c = ConfigFor("Hover");
  c.randomization.enabled = true;
  c.randomization.wind_presets = {"calm", "paper_outdoor"};
  Env env(c);
  std::vector<float> obs(env.observation_dim());
  int calm = 0, windy = 0;
  for (int k = 0; k < 40; ++k) {
    env.Reset(obs.data());
    (env.simulator().config().wind.mean_speed == 0.0 ? calm : windy)++;
  }
  EXPECT_GT(calm, 5);
  EXPECT_GT(windy, 5);
}

TEST(Sensors, SensorObservationsDifferFromTheTruthButStayInBounds) {
  EnvConfig c = ConfigFor("Hover");
  Env truth(c);
  c.observation_source = "sensors";
  Env sensed(c);
  std::vector<float> ot(truth.observation_dim()), os(ot.size());
  truth.Reset(ot.data());
  sensed.Reset(os.data());
  const std::vector<float> act = TrimAction(truth);
  for (int k = 0; k < 50; ++k) {
    truth.Step(act.data(), ot.data());
    sensed.Step(act.data(), os.data());
  }
  // Same plant and seed, so the true states agree; the gyro entries do not.
  EXPECT_EQ(truth.info().body.p_W, sensed.info().body.p_W);
  EXPECT_NE(ot[9], os[9]);
  EXPECT_NEAR(ot[9], os[9], 0.05);  // gyro noise and bias are a few mrad/s, scaled by 1/5
  EXPECT_TRUE(InBounds(sensed, os));
}

}  // namespace
}  // namespace tiltsitter::envs
