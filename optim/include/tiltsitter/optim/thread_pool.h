// A fixed pool of worker threads for the flights of one evaluation. Results
// are written by index, so what a caller computes does not depend on the
// number of threads or on the order in which tasks finish. The workers belong
// to the process that made the pool: in a child of fork() (which has none of
// them) ParallelFor throws std::runtime_error instead of waiting for them, and
// the destructor leaves them alone.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <sys/types.h>

namespace tiltsitter::optim {

class ThreadPool {
 public:
  // `threads` workers (>= 1; 0 means std::thread::hardware_concurrency()).
  explicit ThreadPool(int threads = 1);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()); }

  // Calls fn(i) for i in [0, n) on the workers and returns when all are done.
  // The first exception thrown by a task (lowest i) is rethrown here after
  // every task has finished. Safe to call from several threads at once; must
  // not be called from inside a task.
  void ParallelFor(std::size_t n, const std::function<void(std::size_t)>& fn);

 private:
  struct Batch;
  void Work();
  // The mutex and the condition variable live on the heap: a child of fork() must not destroy
  // them (a condition variable the parent's workers waited on at the fork never lets its
  // destruction finish), so there the destructor leaves them, as it leaves the workers.
  struct Sync {
    std::mutex mu;
    std::condition_variable cv;
  };
  std::unique_ptr<Sync> sync_;
  std::mutex& mu_;
  std::condition_variable& cv_;
  std::vector<std::thread> workers_;
  pid_t owner_pid_;  // the process whose threads workers_ are
  std::vector<Batch*> queue_;  // batches with tasks not yet started
  bool stop_ = false;
};

}  // namespace tiltsitter::optim
