// Step-rate benchmarks: the full plant step against a bare one-body Bullet step.
// Run: build/py/bench/bench_step --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <btBulletDynamicsCommon.h>

#include "tiltsitter/sim/simulator.h"

using namespace tiltsitter;

// Baseline: one free body in a float64 world with a ground plane, no forces.
static void BM_BareBulletStep(benchmark::State& state) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, 0, 0));
  btBoxShape box(btVector3(0.01, 0.25, 0.08));
  btBoxShape slab(btVector3(1e4, 1e4, 1.0));  // same ground as the simulator
  btRigidBody::btRigidBodyConstructionInfo gi(0, nullptr, &slab);
  gi.m_startWorldTransform.setOrigin(btVector3(0, 0, 1.0));
  btRigidBody ground(gi);
  world.addRigidBody(&ground);
  btDefaultMotionState ms(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -10)));
  btRigidBody body(0.489, &ms, &box, btVector3(0.0095, 0.0021, 0.0075));
  body.setActivationState(DISABLE_DEACTIVATION);
  world.addRigidBody(&body);
  for (auto _ : state) {
    body.applyCentralForce(btVector3(0, 0, 0));
    world.stepSimulation(0.001, 0, 0.001);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BareBulletStep);

// Full plant: actuators, aero + propwash, paper_outdoor wind (Dryden + gusts), all sensors.
static void BM_FullStep(benchmark::State& state) {
  SimConfig c;
  c.wind = WindPreset("paper_outdoor");
  Simulator sim(c);
  // High above the ground (no contact) but inside the divergence bound sim.max_distance.
  InitialCondition ic = HoverAt(Vector3d(0, 0, -0.5 * c.sim.max_distance));
  ic.actuators = {0, 0, 2.45, 2.45, 0, 0};
  sim.Reset(1, ic);
  const ActuatorVector u{0.05, -0.05, 2.45, 2.45, 0.1, -0.1};
  std::int64_t k = 0;
  for (auto _ : state) {
    sim.Step(u);
    if (sim.diverged()) {
      state.SkipWithError("the simulator diverged: the benchmark would time a no-op");
      break;
    }
    if (++k % 5000 == 0) {  // every 5 s back to hover (the open-loop command drifts off), untimed
      state.PauseTiming();
      sim.Reset(1, ic);
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FullStep);

// The force model alone.
static void BM_AeroCompute(benchmark::State& state) {
  Airframe a;
  AeroModel m(a);
  BodyState b;
  b.v_W = Vector3d(3, 1, -2);
  b.w_B = Vector3d(0.1, 0.2, 0.3);
  const ActuatorVector u{0.1, -0.2, 2.4, 2.5, 0.1, -0.1};
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.Compute(b, u, {}, Vector3d(1, 2, 0)));
  }
}
BENCHMARK(BM_AeroCompute);

BENCHMARK_MAIN();
