// The batched env: seeds, next-step autoreset, action validation, masked
// resets. Its bitwise identity for any thread count and to N single envs is
// in the determinism suite (tests/determinism).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../fork_test_util.h"
#include "env_test_util.h"
#include "tiltsitter/envs/thread_pool.h"
#include "tiltsitter/envs/vector_env.h"

namespace tiltsitter::envs {
namespace {

using testing::ConfigFor;
using tiltsitter::testing::InForkedChild;

TEST(Env, StepBeforeTheFirstResetIsRefusedInEveryActionMode) {
  // The residual mode's baseline exists only after a reset; no mode may step a plant that no
  // reset has started (the python wrappers refuse this too; the C++ API must not misbehave).
  for (const char* mode : {"actuators", "rates", "attitude", "velocity", "velocity_heading", "residual"}) {
    EnvConfig c = ConfigFor("Hover");
    c.action_mode = mode;
    Env env(c);
    std::vector<float> act(env.action_dim(), 0.0f), obs(env.observation_dim());
    EXPECT_THROW(env.Step(act.data(), obs.data()), std::logic_error) << mode;
    env.Reset(obs.data());
    EXPECT_NO_THROW(env.Step(act.data(), obs.data())) << mode;
  }
  EnvConfig c = ConfigFor("Hover");
  c.action_mode = "residual";
  VectorEnv venv(c, 2, 2);
  std::vector<float> act(2 * venv.action_dim(), 0.0f);
  EXPECT_THROW(venv.Step(act.data()), std::logic_error);
  const std::uint8_t only_first[2] = {1, 0};
  venv.Reset(nullptr, only_first);
  try {  // env 1 was masked out of the only reset
    venv.Step(act.data());
    ADD_FAILURE() << "stepped an env no reset had started";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("before the first Reset"), std::string::npos) << e.what();
  }
}

TEST(ThreadPool, AThrowingIndexIsRethrownAfterEveryThreadLeftAndTheOthersRun) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    for (int round = 0; round < 20; ++round) {
      std::vector<int> ran(64, 0);
      auto fn = [&](int i) {
        if (i % 7 == 3) throw std::runtime_error("index " + std::to_string(i));
        // Work long enough that the other threads are still inside fn when one throws.
        volatile double x = 0;
        for (int k = 0; k < 2000; ++k) x = x + std::sqrt(static_cast<double>(k + i));
        ran[i] = 1;
      };
      try {
        pool.ParallelFor(64, fn);
        ADD_FAILURE() << "no exception";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "index 3") << threads;  // the lowest throwing index, on any thread count
      }
      for (int i = 0; i < 64; ++i) EXPECT_EQ(ran[i], i % 7 == 3 ? 0 : 1) << i;
    }
    int sum = 0;  // the pool is usable afterwards
    std::vector<int> v(100, 0);
    auto ok = [&](int i) { v[i] = i; };
    pool.ParallelFor(100, ok);
    for (int x : v) sum += x;
    EXPECT_EQ(sum, 4950);
  }
}

TEST(ThreadPool, AChildOfForkGetsAnErrorInsteadOfWaitingForWorkersItDoesNotHave) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    std::vector<int> v(8, 0);
    auto fill = [&](int i) { v[i] = 1; };
    pool.ParallelFor(8, fill);  // the workers exist and have run
    const int code = InForkedChild([&] {
      std::vector<int> w(8, 0);
      auto f = [&](int i) { w[i] = 1; };
      try {
        pool.ParallelFor(8, f);
      } catch (const std::runtime_error& e) {
        return std::string(e.what()).find("after fork()") != std::string::npos ? 10 : 11;
      }
      return w == std::vector<int>(8, 1) ? 20 : 21;  // run on the calling thread alone
    });
    EXPECT_EQ(code, threads == 1 ? 20 : 10) << threads;
    // The child may destroy the pool: it does not wait for the parent's threads, which wait on
    // the pool's condition variable (after a job and a pause, so that they are waiting there).
    auto* heap = new ThreadPool(threads);
    heap->ParallelFor(8, fill);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(InForkedChild([&] {
                delete heap;
                return 0;
              }),
              0)
        << threads;
    delete heap;
    std::fill(v.begin(), v.end(), 0);
    pool.ParallelFor(8, fill);  // the parent's pool is untouched
    EXPECT_EQ(v, std::vector<int>(8, 1));
  }
}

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

TEST(VectorEnv, StartsNoMoreThreadsThanEnvs) {
  EXPECT_EQ(VectorEnv(ConfigFor("Hover"), 2, 8).num_threads(), 2);
  EXPECT_EQ(VectorEnv(ConfigFor("Hover"), 3, 2).num_threads(), 2);
  EXPECT_EQ(VectorEnv(ConfigFor("Hover"), 1, 1 << 30).num_threads(), 1);  // no attempt to start 2^30 threads
}

}  // namespace
}  // namespace tiltsitter::envs
