// Same seeds -> bitwise the same env trajectories (observations, rewards,
// flags and the privileged info) for 1, 2, 4 and 8 threads and for N single
// envs stepped by hand, for every task, through autoresets, with the nominal
// and with a randomised plant and wind; other seeds give other trajectories.
#include <gtest/gtest.h>

#include "../envs/env_test_util.h"
#include "tiltsitter/envs/task.h"

namespace tiltsitter::envs {
namespace {

using testing::BitwiseEqual;
using testing::ConfigFor;
using testing::RunSingles;
using testing::RunVector;
using testing::StreamActions;
using testing::Trace;
using testing::TraceSpec;

EnvConfig Randomised(const std::string& task) {
  EnvConfig c = ConfigFor(task);
  c.randomization.enabled = true;
  c.randomization.wind_presets = {"calm", "north_4", "paper_outdoor"};
  return c;
}

class EnvDeterminismEveryTask : public ::testing::TestWithParam<std::string> {};

TEST_P(EnvDeterminismEveryTask, NominalPlantIdenticalForOneTwoFourEightThreadsAndToSingleEnvs) {
  const EnvConfig c = ConfigFor(GetParam());
  const TraceSpec spec{6, 1000, 1000};
  const std::vector<float> actions = StreamActions(spec, Env(c).action_dim(), 42);
  const Trace t1 = RunVector(c, spec, 1, actions);
  for (int threads : {2, 4, 8}) EXPECT_TRUE(BitwiseEqual(t1, RunVector(c, spec, threads, actions))) << threads;
  EXPECT_TRUE(BitwiseEqual(t1, RunSingles(c, spec, actions)));
  // Random actions end episodes, so the autoreset path was exercised.
  EXPECT_GT(t1.Episodes(), spec.envs) << "the test should cover autoresets";
}

TEST_P(EnvDeterminismEveryTask, RandomisedPlantIdenticalForOneTwoEightThreadsAndToSingleEnvs) {
  const EnvConfig c = Randomised(GetParam());
  const TraceSpec spec{6, 500, 2000};
  const std::vector<float> actions = StreamActions(spec, Env(c).action_dim(), 43);
  const Trace t1 = RunVector(c, spec, 1, actions);
  for (int threads : {2, 8}) EXPECT_TRUE(BitwiseEqual(t1, RunVector(c, spec, threads, actions))) << threads;
  EXPECT_TRUE(BitwiseEqual(t1, RunSingles(c, spec, actions)));
  EXPECT_GT(t1.Episodes(), spec.envs) << "the test should cover autoresets";
  // The randomisation is active: the nominal plant flies otherwise.
  EXPECT_FALSE(BitwiseEqual(t1, RunVector(ConfigFor(GetParam()), spec, 2, actions)));
}

TEST_P(EnvDeterminismEveryTask, OtherSeedsGiveOtherTrajectories) {
  const EnvConfig c = Randomised(GetParam());
  const TraceSpec spec{4, 100, 2000}, other{4, 100, 3000};
  const std::vector<float> actions = StreamActions(spec, Env(c).action_dim(), 44);
  EXPECT_FALSE(BitwiseEqual(RunVector(c, spec, 2, actions), RunVector(c, other, 2, actions)));
}

INSTANTIATE_TEST_SUITE_P(Tasks, EnvDeterminismEveryTask, ::testing::ValuesIn(TaskNames()));

TEST(EnvDeterminism, EveryTaskIsCovered) {
  EXPECT_EQ(TaskNames(), (std::vector<std::string>{"Hover", "PivotTakeoff", "Transition", "Waypoints", "PivotLanding"}));
}

}  // namespace
}  // namespace tiltsitter::envs
