// Helpers shared by the env tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "tiltsitter/envs/env.h"
#include "tiltsitter/envs/vector_env.h"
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

// What a trajectory run records: `envs` envs, env i seeded with first_seed + i,
// stepped `steps` times.
struct TraceSpec {
  int envs = 4;
  int steps = 250;
  std::uint64_t first_seed = 0;
};

// Everything an env returns per step and env, in step-major, env-minor order:
// observation, reward, flags, and the privileged info (the vector env's info
// buffers; the same fields of Env::info() for single envs).
struct Trace {
  static constexpr int kInfoReals = 23;  // t, p_W, v_W, q_WB (w x y z), w_B, wind_W, actuator_state
  static constexpr int kInfoCodes = 7;   // terminated, truncated, termination, divergence, success, clipped, contact
  int obs_dim = 0;
  std::vector<float> obs;
  std::vector<double> reward;
  std::vector<double> info;         // kInfoReals per step and env
  std::vector<std::int8_t> codes;   // kInfoCodes per step and env
  int Episodes() const {  // steps that ended an episode
    int n = 0;
    for (size_t k = 0; k < codes.size(); k += kInfoCodes) n += codes[k] || codes[k + 1];
    return n;
  }
};

inline void AppendInfo(Trace& t, const EnvInfo& info, bool terminated, bool truncated) {
  const BodyState& b = info.body;
  const double reals[Trace::kInfoReals] = {info.t,        b.p_W.x(),     b.p_W.y(),     b.p_W.z(),
                                           b.v_W.x(),     b.v_W.y(),     b.v_W.z(),     b.q_WB.w(),
                                           b.q_WB.x(),    b.q_WB.y(),    b.q_WB.z(),    b.w_B.x(),
                                           b.w_B.y(),     b.w_B.z(),     info.wind_W.x(), info.wind_W.y(),
                                           info.wind_W.z(), info.actuator_state[0], info.actuator_state[1],
                                           info.actuator_state[2], info.actuator_state[3], info.actuator_state[4],
                                           info.actuator_state[5]};
  t.info.insert(t.info.end(), reals, reals + Trace::kInfoReals);
  const std::int8_t codes[Trace::kInfoCodes] = {static_cast<std::int8_t>(terminated),
                                                static_cast<std::int8_t>(truncated),
                                                static_cast<std::int8_t>(info.termination),
                                                static_cast<std::int8_t>(info.divergence),
                                                static_cast<std::int8_t>(info.success),
                                                static_cast<std::int8_t>(info.action_clipped),
                                                static_cast<std::int8_t>(info.contact.any)};
  t.codes.insert(t.codes.end(), codes, codes + Trace::kInfoCodes);
}

// steps x envs x dim actions from ActionStream(seed), times `scale`.
inline std::vector<float> StreamActions(const TraceSpec& s, int dim, std::uint64_t seed, float scale = 1.0f) {
  ActionStream stream(seed);
  std::vector<float> a(static_cast<std::size_t>(s.steps) * s.envs * dim);
  for (auto& x : a) x = scale * stream.Next();
  return a;
}

// A VectorEnv of s.envs envs on `threads` threads, reset with the seeds and
// stepped with `actions` (its next-step autoreset included).
inline Trace RunVector(const EnvConfig& c, const TraceSpec& s, int threads, const std::vector<float>& actions) {
  VectorEnv venv(c, s.envs, threads);
  std::vector<std::uint64_t> seeds(s.envs);
  for (int i = 0; i < s.envs; ++i) seeds[i] = s.first_seed + i;
  venv.Reset(seeds.data(), nullptr);
  Trace t;
  t.obs_dim = venv.observation_dim();
  const int n_act = s.envs * venv.action_dim();
  for (int k = 0; k < s.steps; ++k) {
    venv.Step(actions.data() + static_cast<std::size_t>(k) * n_act);
    const VectorBuffers& b = venv.buffers(venv.current());
    t.obs.insert(t.obs.end(), b.obs.begin(), b.obs.end());
    t.reward.insert(t.reward.end(), b.reward.begin(), b.reward.end());
    for (int i = 0; i < s.envs; ++i) {
      const double reals[Trace::kInfoReals] = {
          b.t[i], b.p_W[3 * i], b.p_W[3 * i + 1], b.p_W[3 * i + 2], b.v_W[3 * i], b.v_W[3 * i + 1],
          b.v_W[3 * i + 2], b.q_WB[4 * i], b.q_WB[4 * i + 1], b.q_WB[4 * i + 2], b.q_WB[4 * i + 3], b.w_B[3 * i],
          b.w_B[3 * i + 1], b.w_B[3 * i + 2], b.wind_W[3 * i], b.wind_W[3 * i + 1], b.wind_W[3 * i + 2],
          b.actuator_state[6 * i], b.actuator_state[6 * i + 1], b.actuator_state[6 * i + 2],
          b.actuator_state[6 * i + 3], b.actuator_state[6 * i + 4], b.actuator_state[6 * i + 5]};
      t.info.insert(t.info.end(), reals, reals + Trace::kInfoReals);
      const std::int8_t codes[Trace::kInfoCodes] = {
          static_cast<std::int8_t>(b.terminated[i]), static_cast<std::int8_t>(b.truncated[i]), b.termination[i],
          b.divergence[i], static_cast<std::int8_t>(b.success[i]), static_cast<std::int8_t>(b.action_clipped[i]),
          static_cast<std::int8_t>(b.contact[i])};
      t.codes.insert(t.codes.end(), codes, codes + Trace::kInfoCodes);
    }
  }
  return t;
}

// The reference: s.envs independent single envs, autoreset by hand as the
// vector env documents (the step after the end resets: reward 0, not done).
inline Trace RunSingles(const EnvConfig& c, const TraceSpec& s, const std::vector<float>& actions) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < s.envs; ++i) {
    envs.push_back(std::make_unique<Env>(c));
    envs[i]->Seed(s.first_seed + i);
  }
  const int obs_dim = envs[0]->observation_dim(), act_dim = envs[0]->action_dim();
  std::vector<float> obs(obs_dim);
  for (auto& e : envs) e->Reset(obs.data());
  std::vector<bool> pending(s.envs, false);
  Trace t;
  t.obs_dim = obs_dim;
  for (int k = 0; k < s.steps; ++k) {
    for (int i = 0; i < s.envs; ++i) {
      StepResult r;
      if (pending[i]) {
        envs[i]->Reset(obs.data());
        pending[i] = false;
      } else {
        r = envs[i]->Step(actions.data() + (static_cast<std::size_t>(k) * s.envs + i) * act_dim, obs.data());
        pending[i] = r.terminated || r.truncated;
      }
      t.obs.insert(t.obs.end(), obs.begin(), obs.end());
      t.reward.push_back(r.reward);
      AppendInfo(t, envs[i]->info(), r.terminated, r.truncated);
    }
  }
  return t;
}

// Bitwise equality of every recorded value; on failure names the first
// differing entry (row = step x envs + env).
inline ::testing::AssertionResult BitwiseEqual(const Trace& a, const Trace& b) {
  if (a.obs.empty() || a.obs_dim != b.obs_dim || a.obs.size() != b.obs.size() || a.reward.size() != b.reward.size() ||
      a.info.size() != b.info.size() || a.codes.size() != b.codes.size())
    return ::testing::AssertionFailure() << "traces of different sizes (or empty)";
  auto first_diff = [](const auto& x, const auto& y) {
    for (size_t i = 0; i < x.size(); ++i)
      if (std::memcmp(&x[i], &y[i], sizeof(x[i])) != 0) return static_cast<long>(i);
    return -1L;
  };
  if (long i = first_diff(a.obs, b.obs); i >= 0)
    return ::testing::AssertionFailure() << "obs differ at row " << i / a.obs_dim << " entry " << i % a.obs_dim << ": "
                                         << a.obs[i] << " vs " << b.obs[i];
  if (long i = first_diff(a.reward, b.reward); i >= 0)
    return ::testing::AssertionFailure() << "reward differs at row " << i << ": " << a.reward[i] << " vs " << b.reward[i];
  if (long i = first_diff(a.info, b.info); i >= 0)
    return ::testing::AssertionFailure() << "info differs at row " << i / Trace::kInfoReals << " value "
                                         << i % Trace::kInfoReals << ": " << a.info[i] << " vs " << b.info[i];
  if (long i = first_diff(a.codes, b.codes); i >= 0)
    return ::testing::AssertionFailure() << "flags differ at row " << i / Trace::kInfoCodes << " flag "
                                         << i % Trace::kInfoCodes << ": " << int(a.codes[i]) << " vs " << int(b.codes[i]);
  return ::testing::AssertionSuccess();
}

}  // namespace tiltsitter::envs::testing
