// A fixed pool of worker threads for the flights of one evaluation. Results
// are written by index, so what a caller computes does not depend on the
// number of threads or on the order in which tasks finish.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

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
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Batch*> queue_;  // batches with tasks not yet started
  bool stop_ = false;
};

}  // namespace tiltsitter::optim
