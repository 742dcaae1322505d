// The batched env: bitwise identical for any thread count and to N single
// envs driven with the same seeds and the next-step autoreset rule.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "env_test_util.h"
#include "tiltsitter/envs/vector_env.h"

namespace tiltsitter::envs {
namespace {

using testing::ActionStream;
using testing::ConfigFor;

constexpr int kEnvs = 6;
constexpr int kSteps = 1000;

struct Trace {
  std::vector<float> obs;        // kSteps x N x obs_dim
  std::vector<double> reward;    // kSteps x N
  std::vector<std::uint8_t> done;  // kSteps x N, terminated or truncated
};

std::vector<float> Actions(int n, int dim, std::uint64_t seed) {
  ActionStream s(seed);
  std::vector<float> a(static_cast<std::size_t>(kSteps) * n * dim);
  for (auto& x : a) x = s.Next();
  return a;
}

Trace RunVector(const EnvConfig& c, int threads, const std::vector<float>& actions) {
  VectorEnv venv(c, kEnvs, threads);
  std::vector<std::uint64_t> seeds(kEnvs);
  for (int i = 0; i < kEnvs; ++i) seeds[i] = 1000 + i;
  venv.Reset(seeds.data(), nullptr);
  Trace t;
  const int n_act = kEnvs * venv.action_dim();
  for (int k = 0; k < kSteps; ++k) {
    venv.Step(actions.data() + static_cast<std::size_t>(k) * n_act);
    const VectorBuffers& b = venv.buffers(venv.current());
    t.obs.insert(t.obs.end(), b.obs.begin(), b.obs.end());
    t.reward.insert(t.reward.end(), b.reward.begin(), b.reward.end());
    for (int i = 0; i < kEnvs; ++i) t.done.push_back(b.terminated[i] || b.truncated[i]);
  }
  return t;
}

// The reference: N independent single envs, autoreset by hand as documented.
Trace RunSingles(const EnvConfig& c, const std::vector<float>& actions) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < kEnvs; ++i) {
    envs.push_back(std::make_unique<Env>(c));
    envs[i]->Seed(1000 + i);
  }
  const int obs_dim = envs[0]->observation_dim(), act_dim = envs[0]->action_dim();
  std::vector<float> obs(obs_dim);
  for (auto& e : envs) e->Reset(obs.data());
  std::vector<bool> pending(kEnvs, false);
  Trace t;
  for (int k = 0; k < kSteps; ++k) {
    for (int i = 0; i < kEnvs; ++i) {
      double reward = 0.0;
      bool done = false;
      if (pending[i]) {
        envs[i]->Reset(obs.data());
        pending[i] = false;
      } else {
        const StepResult r =
            envs[i]->Step(actions.data() + (static_cast<std::size_t>(k) * kEnvs + i) * act_dim, obs.data());
        reward = r.reward;
        done = pending[i] = r.terminated || r.truncated;
      }
      t.obs.insert(t.obs.end(), obs.begin(), obs.end());
      t.reward.push_back(reward);
      t.done.push_back(done);
    }
  }
  return t;
}

bool BitwiseEqual(const Trace& a, const Trace& b) {
  return a.obs.size() == b.obs.size() && a.reward.size() == b.reward.size() &&
         std::memcmp(a.obs.data(), b.obs.data(), a.obs.size() * sizeof(float)) == 0 &&
         std::memcmp(a.reward.data(), b.reward.data(), a.reward.size() * sizeof(double)) == 0 && a.done == b.done;
}

class VectorEveryTask : public ::testing::TestWithParam<std::string> {};

TEST_P(VectorEveryTask, IdenticalForOneTwoFourEightThreadsAndToSingleEnvs) {
  const EnvConfig c = ConfigFor(GetParam());
  const int act_dim = Env(c).action_dim();
  const std::vector<float> actions = Actions(kEnvs, act_dim, 42);
  const Trace t1 = RunVector(c, 1, actions);
  const Trace t2 = RunVector(c, 2, actions);
  const Trace t4 = RunVector(c, 4, actions);
  const Trace t8 = RunVector(c, 8, actions);
  const Trace single = RunSingles(c, actions);
  EXPECT_TRUE(BitwiseEqual(t1, t2));
  EXPECT_TRUE(BitwiseEqual(t1, t4));
  EXPECT_TRUE(BitwiseEqual(t1, t8));
  EXPECT_TRUE(BitwiseEqual(t1, single));
  // Random actions end episodes, so the autoreset path was exercised.
  int episodes = 0;
  for (auto d : t1.done) episodes += d;
  EXPECT_GT(episodes, kEnvs) << "the test should cover autoresets";
}

TEST_P(VectorEveryTask, RandomisedPlantAndWindIsStillThreadCountIndependent) {
  EnvConfig c = ConfigFor(GetParam());
  c.randomization.enabled = true;
  c.randomization.wind_presets = {"calm", "north_4", "paper_outdoor"};
  const std::vector<float> actions = Actions(kEnvs, 6, 43);
  EXPECT_TRUE(BitwiseEqual(RunVector(c, 1, actions), RunVector(c, 2, actions)));
}

INSTANTIATE_TEST_SUITE_P(Tasks, VectorEveryTask,
                         ::testing::Values("Hover", "PivotTakeoff", "Transition", "Waypoints", "PivotLanding"));

TEST(VectorEnv, DifferentSeedsDiffer) {
  VectorEnv venv(ConfigFor("Hover"), 4, 2);
  std::vector<std::uint64_t> seeds = {5, 5, 6, 7};
  venv.Reset(seeds.data(), nullptr);
  const auto& obs = venv.buffers(venv.current()).obs;
  const int d = venv.observation_dim();
  EXPECT_TRUE(std::equal(obs.begin(), obs.begin() + d, obs.begin() + d));
  EXPECT_FALSE(std::equal(obs.begin() + d, obs.begin() + 2 * d, obs.begin() + 2 * d));
  EXPECT_FALSE(std::equal(obs.begin() + 2 * d, obs.begin() + 3 * d, obs.begin() + 3 * d));
}

TEST(VectorEnv, StepAfterTheEndResetsWithZeroRewardAndIgnoresTheAction) {
  EnvConfig c = ConfigFor("Hover");
  c.task_options = {{"episode_time", 0.05}};  // 5 steps
  VectorEnv a(c, 2, 1), b(c, 2, 1);
  a.Reset(nullptr, nullptr);
  b.Reset(nullptr, nullptr);
  std::vector<float> act(12, 0.1f), other(12, -0.7f);
  for (int k = 0; k < 5; ++k) a.Step(act.data()), b.Step(act.data());
  EXPECT_EQ(a.buffers(a.current()).truncated[0], 1);
  EXPECT_EQ(a.buffers(a.current()).termination[0], static_cast<std::int8_t>(Termination::kTimeLimit));
  a.Step(act.data());
  b.Step(other.data());  // a different action on the reset step changes nothing
  const VectorBuffers& ba = a.buffers(a.current());
  const VectorBuffers& bb = b.buffers(b.current());
  EXPECT_EQ(ba.obs, bb.obs);
  EXPECT_EQ(ba.reward[0], 0.0);
  EXPECT_EQ(ba.truncated[0], 0);
  EXPECT_EQ(ba.terminated[0], 0);
  EXPECT_EQ(ba.t[0], 0.0);  // a fresh episode
  // The reset observation equals a single env's second episode with the same seed.
  Env single(c);
  single.Seed(0);
  std::vector<float> obs(single.observation_dim());
  single.Reset(obs.data());
  single.Reset(obs.data());
  EXPECT_TRUE(std::equal(obs.begin(), obs.end(), ba.obs.begin()));
}

TEST(VectorEnv, NonFiniteActionNamesTheEnvAndStepsNothing) {
  VectorEnv venv(ConfigFor("Hover"), 3, 2);
  venv.Reset(nullptr, nullptr);
  const int before = venv.current();
  const std::vector<float> obs_before = venv.buffers(before).obs;
  std::vector<float> act(18, 0.0f);
  act[2 * 6 + 1] = INFINITY;
  try {
    venv.Step(act.data());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("env 2"), std::string::npos) << e.what();
  }
  EXPECT_EQ(venv.current(), before);
  EXPECT_EQ(venv.buffers(before).obs, obs_before);
  EXPECT_EQ(venv.env(0).info().episode_steps, 0);
}

TEST(VectorEnv, MaskedResetKeepsTheOtherRows) {
  VectorEnv venv(ConfigFor("Hover"), 3, 2);
  venv.Reset(nullptr, nullptr);
  std::vector<float> act(18, 0.0f);
  venv.Step(act.data());
  const std::vector<float> stepped = venv.buffers(venv.current()).obs;
  const std::uint8_t mask[3] = {0, 1, 0};
  venv.Reset(nullptr, mask);
  const auto& obs = venv.buffers(venv.current()).obs;
  const int d = venv.observation_dim();
  EXPECT_TRUE(std::equal(obs.begin(), obs.begin() + d, stepped.begin()));
  EXPECT_FALSE(std::equal(obs.begin() + d, obs.begin() + 2 * d, stepped.begin() + d));
  EXPECT_TRUE(std::equal(obs.begin() + 2 * d, obs.end(), stepped.begin() + 2 * d));
  EXPECT_EQ(venv.env(1).info().episode_steps, 0);
  EXPECT_EQ(venv.env(0).info().episode_steps, 1);
}

TEST(VectorEnv, BadSizesAreRejected) {
  EXPECT_THROW(VectorEnv(ConfigFor("Hover"), 0, 1), ConfigError);
  EXPECT_THROW(VectorEnv(ConfigFor("Hover"), 2, 0), std::invalid_argument);
}

}  // namespace
}  // namespace tiltsitter::envs
