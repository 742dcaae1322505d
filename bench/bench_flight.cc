// Closed-loop benchmarks: the full mission (plant + baseline controller) on one
// core, reported as a real-time factor, plus the controller step alone and the
// allocations made while flying (counted by a replaced operator new).
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <new>

#include <benchmark/benchmark.h>

#include "tiltsitter/control/flight_manager.h"
#include "tiltsitter/sim/flight.h"

namespace {
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
std::atomic<long> g_allocs{0};
std::atomic<long> g_alloc_ns{0};
bool g_time_allocs = false;
}  // namespace

void* operator new(std::size_t n) {
  if (!g_time_allocs) {
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n)) return p;
    throw std::bad_alloc();
  }
  const auto t0 = std::chrono::steady_clock::now();
  void* p = std::malloc(n);
  g_alloc_ns.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count(),
                       std::memory_order_relaxed);
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (!p) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace tiltsitter;

// The full mission in paper_outdoor wind, no log: sim seconds per wall second.
static void BM_MissionClosedLoop(benchmark::State& state) {
  SimConfig c;
  const Scenario s = MakeScenario("mission");
  c.wind = WindPreset(s.default_wind);
  FlightOptions opt;
  opt.log_rate = 0;
  double sim_time = 0, wall = 0, cpu = 0;
  long allocs = 0, steps = 0;
  for (auto _ : state) {
    const long a0 = g_allocs.load();
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuSeconds();
    const FlightResult r = RunFlight(c, s, 1, opt);
    cpu += ThreadCpuSeconds() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    allocs += g_allocs.load() - a0;
    sim_time += r.summary.duration;
    steps += r.summary.physics_steps;
    if (!r.summary.success) state.SkipWithError(("mission failed: " + r.summary.failure).c_str());
  }
  // Wall clock and this thread's CPU time (the fair figure on a shared, loaded machine).
  state.counters["real_time_factor_wall"] = sim_time / wall;
  state.counters["real_time_factor_cpu"] = sim_time / cpu;
  state.counters["allocs_per_flight"] = static_cast<double>(allocs) / state.iterations();
  state.counters["allocs_per_step"] = static_cast<double>(allocs) / steps;
  state.counters["cpu_us_per_physics_step"] = 1e6 * cpu / steps;
}
BENCHMARK(BM_MissionClosedLoop)->Unit(benchmark::kMillisecond)->Iterations(3)->Repetitions(3)
    ->ReportAggregatesOnly(false);

// The same with the time spent inside operator new measured (clock overhead included:
// an upper bound on the share of time in allocation).
static void BM_MissionAllocationShare(benchmark::State& state) {
  SimConfig c;
  const Scenario s = MakeScenario("mission");
  c.wind = WindPreset(s.default_wind);
  FlightOptions opt;
  opt.log_rate = 0;
  double wall = 0;
  long ns0 = 0;
  for (auto _ : state) {
    g_time_allocs = true;
    ns0 = g_alloc_ns.load();
    const auto t0 = std::chrono::steady_clock::now();
    RunFlight(c, s, 1, opt);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    g_time_allocs = false;
    state.counters["alloc_time_share"] = 1e-9 * (g_alloc_ns.load() - ns0) / wall;
    wall = 0;
  }
}
BENCHMARK(BM_MissionAllocationShare)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3);

// One 500 Hz controller update in forward flight conditions (hover state, mission plan).
static void BM_ControllerUpdate(benchmark::State& state) {
  SimConfig c;
  Simulator sim(c);
  InitialCondition ic = HoverAt(Eigen::Vector3d(0, 0, -15));
  const double t = 0.5 * c.airframe.mass.mass * kGravity;
  ic.actuators = {0, 0, t, t, 0, 0};
  sim.Reset(1, ic);
  FlightManager fm(c.controller, MakeScenario("mission").plan);
  fm.Reset(sim.measurements(), ic.actuators, false, ic.body.p_W, ic.body.v_W);
  ActuatorVector cmd = ic.actuators;
  for (int k = 0; k < 200; ++k) {
    cmd = fm.Update(sim.measurements());
    sim.Step(cmd);
    sim.Step(cmd);
  }
  for (auto _ : state) benchmark::DoNotOptimize(fm.Update(sim.measurements()));
}
BENCHMARK(BM_ControllerUpdate);

BENCHMARK_MAIN();
