// No heap allocation in a vector-env step: every operator new of this test
// binary is counted, then a batch of hover steps (no episode ends, so no
// reset, which does allocate a fresh Bullet world) must not move the count.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "env_test_util.h"
#include "tiltsitter/envs/vector_env.h"

namespace {
std::atomic<long> g_news{0};
}

void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace tiltsitter::envs {
namespace {

TEST(Allocation, CountingWorks) {
  const long before = g_news.load();
  auto* p = new std::vector<int>(100);
  delete p;
  EXPECT_GE(g_news.load() - before, 2);
}

void ExpectNoAllocationPerStep(const std::string& task, int threads, bool motors_off) {
  EnvConfig c = testing::ConfigFor(task);
  c.task_options = {{"episode_time", 100.0}};
  VectorEnv venv(c, 8, threads);
  venv.Reset(nullptr, nullptr);
  std::vector<float> act;
  for (int i = 0; i < 8; ++i) {
    auto trim = testing::TrimAction(venv.env(i));
    if (motors_off) trim[2] = trim[3] = -1.0f;
    act.insert(act.end(), trim.begin(), trim.end());
  }
  for (int k = 0; k < 5; ++k) venv.Step(act.data());  // warm up
  const long before = g_news.load();
  for (int k = 0; k < 50; ++k) venv.Step(act.data());
  EXPECT_EQ(g_news.load() - before, 0) << task << ", " << threads << " threads";
  for (int i = 0; i < 8; ++i) EXPECT_EQ(venv.env(i).info().episode_steps, 55) << "no episode may end";
}

TEST(Allocation, NoneInAStepInFlight) {
  ExpectNoAllocationPerStep("Hover", 1, false);
  ExpectNoAllocationPerStep("Hover", 2, false);
}

TEST(Allocation, NoneInAStepOnTheGround) {
  ExpectNoAllocationPerStep("PivotTakeoff", 2, true);  // lying in resting contact, motors off
}

}  // namespace
}  // namespace tiltsitter::envs
