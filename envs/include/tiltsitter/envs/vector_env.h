// N envs stepped by a fixed thread pool into preallocated contiguous buffers,
// with Gymnasium's next-step autoreset: the step after an env terminated or
// truncated resets it instead (reset observation, reward 0, not done, the
// action ignored). Results do not depend on the thread count: each env owns
// its simulator and random streams, and each buffer row is written by
// exactly one env.
//
// The buffers come in two sets used alternately, so the arrays of one call
// stay valid (and unchanged) through the next call; the call after that
// overwrites them. Python sees them as numpy views (no copies).
#pragma once

#include <cstdint>
#include <exception>
#include <memory>
#include <vector>

#include "tiltsitter/envs/env.h"
#include "tiltsitter/envs/thread_pool.h"

namespace tiltsitter::envs {

// One set of output buffers; every array is row-major with num_envs rows.
struct VectorBuffers {
  std::vector<float> obs;             // (N x obs_dim)
  std::vector<double> reward;         // (N)
  std::vector<std::uint8_t> terminated, truncated;  // (N) 0/1
  // Info (privileged).
  std::vector<std::uint8_t> action_clipped;  // (N) 0/1
  std::vector<std::uint8_t> success;         // (N) 0/1
  std::vector<std::int8_t> termination;      // (N) Termination code
  std::vector<std::int8_t> divergence;       // (N) Divergence code of the simulator (0: none)
  std::vector<double> t;              // (N) s
  std::vector<double> p_W, v_W, w_B, wind_W, target_W;  // (N x 3) m, m/s, rad/s, m/s, m
  std::vector<double> q_WB;           // (N x 4) w, x, y, z
  std::vector<double> actuator_state; // (N x 6) physical units
  std::vector<std::uint8_t> contact;  // (N) 0/1
  void Resize(int n, int obs_dim);
};

class VectorEnv {
 public:
  // num_threads >= 1 (std::invalid_argument otherwise); the pool has min(num_threads, num_envs).
  VectorEnv(const EnvConfig& config, int num_envs, int num_threads);
  ~VectorEnv();

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_threads() const { return pool_.num_threads(); }
  int observation_dim() const { return obs_dim_; }
  int action_dim() const { return act_dim_; }
  const Env& env(int i) const { return *envs_[i]; }

  // Resets the envs whose mask entry is true (all if mask is null), seeding
  // env i with seeds[i] first when seeds is not null. Rows of envs not reset
  // keep their previous values. Switches to the other buffer set.
  void Reset(const std::uint64_t* seeds, const std::uint8_t* mask);
  // One step of every env; actions is (N x action_dim) row-major. Throws
  // std::invalid_argument naming the first env and entry with a non-finite
  // action before stepping anything. Switches to the other buffer set.
  void Step(const float* actions);

  // The buffer set written by the last Reset/Step (0 or 1), and both sets.
  int current() const { return current_; }
  VectorBuffers& buffers(int k) { return buffers_[k]; }

 private:
  void WriteInfo(int i, VectorBuffers& b) const;
  void CopyRow(int i, const VectorBuffers& from, VectorBuffers& to) const;
  void RethrowWorkerError();

  std::vector<std::unique_ptr<Env>> envs_;
  ThreadPool pool_;
  int obs_dim_ = 0, act_dim_ = 0;
  VectorBuffers buffers_[2];
  int current_ = 0;
  std::vector<std::uint8_t> needs_reset_;  // (N) the next step resets
  std::vector<std::exception_ptr> errors_;  // (N) per-env exception of the last parallel call
};

}  // namespace tiltsitter::envs
