// Helpers shared by the env tests.
#pragma once

#include <cstdint>
#include <vector>

#include "tiltsitter/envs/env.h"
#include "tiltsitter/model/actuators.h"

namespace tiltsitter::envs::testing {

// Normalised action that holds the current actuators of a hover at trim
// thrust (tilt and elevons 0, both motors carrying half the weight).
inline std::vector<float> TrimAction(const Env& env) {
  const Airframe& a = env.simulator().config().airframe;
  const double t = 0.5 * a.mass.mass * kGravity;
  const double x = 2.0 * t / a.rotor.max_thrust() - 1.0;
  return {0.0f, 0.0f, static_cast<float>(x), static_cast<float>(x), 0.0f, 0.0f};
}

// Deterministic pseudo-random actions in [-1.2, 1.2] (so some get clipped),
// independent of everything under test (splitmix64).
class ActionStream {
 public:
  explicit ActionStream(std::uint64_t seed) : s_(seed) {}
  float Next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<float>(2.4 * (static_cast<double>(z >> 11) * 0x1.0p-53) - 1.2);
  }

 private:
  std::uint64_t s_;
};

inline EnvConfig ConfigFor(const std::string& task) {
  EnvConfig c;
  c.task = task;
  return c;
}

}  // namespace tiltsitter::envs::testing
