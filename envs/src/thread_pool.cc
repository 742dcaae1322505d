#include "tiltsitter/envs/thread_pool.h"

#include <stdexcept>
#include <string>
#include <utility>

#include <unistd.h>

namespace tiltsitter::envs {

ThreadPool::ThreadPool(int num_threads)
    : sync_(std::make_unique<Sync>()),
      mutex_(sync_->mutex),
      start_cv_(sync_->start_cv),
      done_cv_(sync_->done_cv),
      owner_pid_(getpid()) {
  if (num_threads < 1) throw std::invalid_argument("num_threads = " + std::to_string(num_threads) + ": must be >= 1");
  try {
    workers_.reserve(num_threads - 1);
    for (int i = 1; i < num_threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
  } catch (const std::exception& e) {
    // The system refused a thread: stop and join the ones started, then report it (a vector of
    // joinable threads destroyed by the unwinding would terminate the program).
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_cv_.notify_all();
    const std::size_t started = workers_.size();
    for (auto& t : workers_) t.join();
    throw std::runtime_error("thread pool: could not start worker thread " + std::to_string(started + 1) + " of " +
                             std::to_string(num_threads - 1) + " (" + e.what() + "); ask for fewer threads");
  }
}

ThreadPool::~ThreadPool() {
  if (getpid() != owner_pid_) {
    // A child of fork(): the workers are the parent's threads, which do not run here (joining them
    // would wait forever, and the mutex may have been held at the fork). Their handles and the
    // synchronisation objects are left as they are, in memory never freed.
    new std::vector<std::thread>(std::move(workers_));
    static_cast<void>(sync_.release());
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::Drain() {
  for (int i = next_.fetch_add(1, std::memory_order_relaxed); i < n_; i = next_.fetch_add(1, std::memory_order_relaxed)) {
    try {
      fn_(ctx_, i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_ || i < error_index_) {  // the lowest index's, whichever thread ran it
        error_ = std::current_exception();
        error_index_ = i;
      }
    }
  }
}

void ThreadPool::Run(int n, void (*fn)(void*, int), void* ctx) {
  if (n <= 0) return;
  const bool parallel = !workers_.empty() && n > 1;
  if (parallel && getpid() != owner_pid_)
    throw std::runtime_error("the thread pool's " + std::to_string(workers_.size()) + " worker thread(s) belong to process " +
                             std::to_string(owner_pid_) + ", and this is its child " + std::to_string(getpid()) +
                             " after fork(), which has none: make the env in the child, or use num_threads = 1");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    ctx_ = ctx;
    n_ = n;
    next_.store(0, std::memory_order_relaxed);
    error_ = nullptr;
    error_index_ = -1;
    active_ = parallel ? static_cast<int>(workers_.size()) : 0;
    if (parallel) ++generation_;
  }
  if (parallel) start_cv_.notify_all();
  Drain();
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [this] { return active_ == 0; });  // no thread is inside fn any more
    error = std::exchange(error_, nullptr);
  }
  if (error) std::rethrow_exception(error);
}

void ThreadPool::WorkerLoop() {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    Drain();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--active_ == 0) done_cv_.notify_one();
    }
  }
}

}  // namespace tiltsitter::envs
