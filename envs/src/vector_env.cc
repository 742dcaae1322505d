#include "tiltsitter/envs/vector_env.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tiltsitter::envs {

void VectorBuffers::Resize(int n, int obs_dim) {
  obs.assign(static_cast<std::size_t>(n) * obs_dim, 0.0f);
  reward.assign(n, 0.0);
  terminated.assign(n, 0);
  truncated.assign(n, 0);
  action_clipped.assign(n, 0);
  success.assign(n, 0);
  termination.assign(n, 0);
  divergence.assign(n, 0);
  t.assign(n, 0.0);
  for (auto* v : {&p_W, &v_W, &w_B, &wind_W, &target_W}) v->assign(3 * n, 0.0);
  q_WB.assign(4 * n, 0.0);
  actuator_state.assign(6 * n, 0.0);
  contact.assign(n, 0);
}

namespace {

// Threads beyond the number of envs would have nothing to step: the pool has at most num_envs.
int PoolSize(int num_threads, int num_envs) {
  if (num_threads < 1) throw std::invalid_argument("num_threads = " + std::to_string(num_threads) + ": must be >= 1");
  return std::min(num_threads, std::max(num_envs, 1));
}

}  // namespace

VectorEnv::VectorEnv(const EnvConfig& config, int num_envs, int num_threads)
    : pool_(PoolSize(num_threads, num_envs)) {
  if (num_envs < 1) throw ConfigError("num_envs = " + std::to_string(num_envs) + ": must be >= 1");
  envs_.reserve(num_envs);
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<Env>(config));
  obs_dim_ = envs_[0]->observation_dim();
  act_dim_ = envs_[0]->action_dim();
  for (auto& b : buffers_) b.Resize(num_envs, obs_dim_);
  needs_reset_.assign(num_envs, 0);
  errors_.assign(num_envs, nullptr);
  for (int i = 0; i < num_envs; ++i) envs_[i]->Seed(static_cast<std::uint64_t>(i));
}

VectorEnv::~VectorEnv() = default;

void VectorEnv::WriteInfo(int i, VectorBuffers& b) const {
  const EnvInfo& info = envs_[i]->info();
  b.action_clipped[i] = info.action_clipped;
  b.success[i] = info.success;
  b.termination[i] = static_cast<std::int8_t>(info.termination);
  b.divergence[i] = static_cast<std::int8_t>(info.divergence);
  b.t[i] = info.t;
  for (int k = 0; k < 3; ++k) {
    b.p_W[3 * i + k] = info.body.p_W[k];
    b.v_W[3 * i + k] = info.body.v_W[k];
    b.w_B[3 * i + k] = info.body.w_B[k];
    b.wind_W[3 * i + k] = info.wind_W[k];
    b.target_W[3 * i + k] = info.target.p_W[k];
  }
  const Quaterniond& q = info.body.q_WB;
  b.q_WB[4 * i + 0] = q.w();
  b.q_WB[4 * i + 1] = q.x();
  b.q_WB[4 * i + 2] = q.y();
  b.q_WB[4 * i + 3] = q.z();
  for (int k = 0; k < 6; ++k) b.actuator_state[6 * i + k] = info.actuator_state[k];
  b.contact[i] = info.contact.any;
}

void VectorEnv::CopyRow(int i, const VectorBuffers& from, VectorBuffers& to) const {
  auto row = [i](const auto& src, auto& dst, int width) {
    std::copy_n(src.begin() + static_cast<std::ptrdiff_t>(i) * width, width,
                dst.begin() + static_cast<std::ptrdiff_t>(i) * width);
  };
  row(from.obs, to.obs, obs_dim_);
  row(from.reward, to.reward, 1);
  row(from.terminated, to.terminated, 1);
  row(from.truncated, to.truncated, 1);
  row(from.action_clipped, to.action_clipped, 1);
  row(from.success, to.success, 1);
  row(from.termination, to.termination, 1);
  row(from.divergence, to.divergence, 1);
  row(from.t, to.t, 1);
  row(from.p_W, to.p_W, 3);
  row(from.v_W, to.v_W, 3);
  row(from.w_B, to.w_B, 3);
  row(from.wind_W, to.wind_W, 3);
  row(from.target_W, to.target_W, 3);
  row(from.q_WB, to.q_WB, 4);
  row(from.actuator_state, to.actuator_state, 6);
  row(from.contact, to.contact, 1);
}

void VectorEnv::RethrowWorkerError() {
  for (auto& e : errors_) {
    if (e) {
      std::exception_ptr err = e;
      std::fill(errors_.begin(), errors_.end(), nullptr);
      std::rethrow_exception(err);
    }
  }
}

void VectorEnv::Reset(const std::uint64_t* seeds, const std::uint8_t* mask) {
  const VectorBuffers& prev = buffers_[current_];
  VectorBuffers& b = buffers_[1 - current_];
  auto job = [&](int i) {
    try {
      if (mask && !mask[i]) {
        CopyRow(i, prev, b);
        return;
      }
      if (seeds) envs_[i]->Seed(seeds[i]);
      envs_[i]->Reset(b.obs.data() + static_cast<std::ptrdiff_t>(i) * obs_dim_);
      b.reward[i] = 0.0;
      b.terminated[i] = 0;
      b.truncated[i] = 0;
      needs_reset_[i] = 0;
      WriteInfo(i, b);
    } catch (...) {
      errors_[i] = std::current_exception();
    }
  };
  pool_.ParallelFor(num_envs(), job);
  current_ = 1 - current_;
  RethrowWorkerError();
}

void VectorEnv::Step(const float* actions) {
  for (int i = 0; i < num_envs(); ++i) {
    const float* a = actions + static_cast<std::ptrdiff_t>(i) * act_dim_;
    const int bad = Env::FirstNonFinite(a, act_dim_);
    if (bad >= 0) {
      throw std::invalid_argument("actions[" + std::to_string(i) + ", " + std::to_string(bad) +
                                  "] = " + std::to_string(a[bad]) + " (env " + std::to_string(i) +
                                  "): must be finite");
    }
  }
  VectorBuffers& b = buffers_[1 - current_];
  auto job = [&](int i) {
    try {
      float* obs = b.obs.data() + static_cast<std::ptrdiff_t>(i) * obs_dim_;
      if (needs_reset_[i]) {  // next-step autoreset: the action is ignored
        envs_[i]->Reset(obs);
        b.reward[i] = 0.0;
        b.terminated[i] = 0;
        b.truncated[i] = 0;
        needs_reset_[i] = 0;
      } else {
        const StepResult r = envs_[i]->Step(actions + static_cast<std::ptrdiff_t>(i) * act_dim_, obs);
        b.reward[i] = r.reward;
        b.terminated[i] = r.terminated;
        b.truncated[i] = r.truncated;
        needs_reset_[i] = r.terminated || r.truncated;
      }
      WriteInfo(i, b);
    } catch (...) {
      errors_[i] = std::current_exception();
    }
  };
  pool_.ParallelFor(num_envs(), job);
  current_ = 1 - current_;
  RethrowWorkerError();
}

}  // namespace tiltsitter::envs
