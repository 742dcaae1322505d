// A fixed pool of worker threads, created once. ParallelFor(n, fn) runs
// fn(i) for every i in [0, n) on the workers and the calling thread and
// returns when all are done; it allocates nothing unless fn throws. Which
// thread runs which index is not fixed, so fn(i) must only touch data of
// index i. An exception thrown by fn(i) does not stop the other indices:
// ParallelFor rethrows it once every thread has left fn (the lowest
// index's when several throw, on any thread count). The workers belong to the
// process that made the pool: in a child of fork() (which has none of them) a
// parallel Run throws std::runtime_error instead of waiting for them, and the
// destructor leaves them alone.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <sys/types.h>

namespace tiltsitter::envs {

class ThreadPool {
 public:
  // num_threads >= 1 counts the calling thread: num_threads - 1 workers are started.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  template <class Fn>
  void ParallelFor(int n, Fn& fn) {
    Run(n, [](void* ctx, int i) { (*static_cast<Fn*>(ctx))(i); }, &fn);
  }
  void Run(int n, void (*fn)(void*, int), void* ctx);

 private:
  void WorkerLoop();
  void Drain();

  // The mutex and the condition variables live on the heap: a child of fork() must not destroy
  // them (a condition variable the parent's workers waited on at the fork never lets its
  // destruction finish), so there the destructor leaves them, as it leaves the workers.
  struct Sync {
    std::mutex mutex;
    std::condition_variable start_cv, done_cv;
  };
  std::unique_ptr<Sync> sync_;
  std::mutex& mutex_;
  std::condition_variable& start_cv_;
  std::condition_variable& done_cv_;
  std::vector<std::thread> workers_;
  pid_t owner_pid_;  // the process whose threads workers_ are
  std::uint64_t generation_ = 0;  // bumped per job (under mutex_)
  int active_ = 0;                // workers still inside the current job (under mutex_)
  bool stop_ = false;
  // Current job.
  void (*fn_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  std::exception_ptr error_;  // the lowest throwing index's exception (under mutex_)
  int error_index_ = -1;
};

}  // namespace tiltsitter::envs
