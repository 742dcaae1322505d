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

// The action that keeps each mode hovering (or, motors_off, lying still): the
// trim actuators; zero rates / level attitude at the start heading / zero
// velocity, at hover thrust (or zero thrust); a zero residual.
std::vector<float> HoldAction(const Env& env, bool motors_off) {
  const std::string mode(env.action_mode().name());
  if (mode == "actuators") {
    auto trim = testing::TrimAction(env);
    if (motors_off) trim[2] = trim[3] = -1.0f;
    return trim;
  }
  std::vector<float> a(env.action_dim(), 0.0f);
  if (mode == "rates" || mode == "attitude") a[3] = motors_off ? -1.0f : 0.0f;
  if (mode == "attitude") a[2] = static_cast<float>(env.info().target.yaw / kPi);
  if (mode == "velocity_heading") a[3] = static_cast<float>(env.info().target.yaw / kPi);
  return a;
}

void ExpectNoAllocationPerStep(const std::string& task, const std::string& mode, int threads, bool motors_off) {
  EnvConfig c = testing::ConfigFor(task);
  c.action_mode = mode;
  c.task_options = {{"episode_time", 100.0}};
  VectorEnv venv(c, 8, threads);
  venv.Reset(nullptr, nullptr);
  std::vector<float> act;
  for (int i = 0; i < 8; ++i) {
    const auto hold = HoldAction(venv.env(i), motors_off);
    act.insert(act.end(), hold.begin(), hold.end());
  }
  for (int k = 0; k < 5; ++k) venv.Step(act.data());  // warm up
  const long before = g_news.load();
  for (int k = 0; k < 50; ++k) venv.Step(act.data());
  EXPECT_EQ(g_news.load() - before, 0) << task << ", " << mode << ", " << threads << " threads";
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(venv.env(i).info().episode_steps, 55)
        << "no episode may end: " << mode << ", env " << i << ": "
        << TerminationName(venv.env(i).info().termination);
  }
}

const char* const kModes[] = {"actuators", "rates", "attitude", "velocity", "velocity_heading", "residual"};

TEST(Allocation, NoneInAStepInFlight) {
  for (const char* mode : kModes) {
    ExpectNoAllocationPerStep("Hover", mode, 1, false);
    ExpectNoAllocationPerStep("Hover", mode, 2, false);
  }
}

TEST(Allocation, NoneInAStepOnTheGround) {
  // Lying in resting contact, motors off (the modes with a thrust entry). The
  // velocity modes always keep some thrust, and the residual mode's
  // FlightManager takes off on its own (its phase changes log an event).
  for (const char* mode : {"actuators", "rates", "attitude"}) ExpectNoAllocationPerStep("PivotTakeoff", mode, 2, true);
}

TEST(Allocation, NoneInTheBaselinesTransitionAndWaypointFlight) {
  // The residual mode's FlightManager flying route and go-to legs (no phase change after the start).
  ExpectNoAllocationPerStep("Transition", "residual", 2, false);
  ExpectNoAllocationPerStep("Waypoints", "residual", 2, false);
}

}  // namespace
}  // namespace tiltsitter::envs
