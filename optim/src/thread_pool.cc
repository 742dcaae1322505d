#include "tiltsitter/optim/thread_pool.h"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace tiltsitter::optim {

struct ThreadPool::Batch {
  const std::function<void(std::size_t)>* fn = nullptr;
  std::size_t n = 0;
  std::size_t next = 0;       // next index to start (guarded by the pool mutex)
  std::size_t done = 0;       // finished tasks (guarded by the pool mutex)
  std::vector<std::exception_ptr> errors;  // per index
  std::condition_variable finished;
};

ThreadPool::ThreadPool(int threads)
    : sync_(std::make_unique<Sync>()), mu_(sync_->mu), cv_(sync_->cv), owner_pid_(getpid()) {
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  try {
    workers_.reserve(threads);
    for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { Work(); });
  } catch (const std::exception& e) {
    // The system refused a thread: stop and join the ones started, then report it (a vector of
    // joinable threads destroyed by the unwinding would terminate the program).
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    const std::size_t started = workers_.size();
    for (auto& t : workers_) t.join();
    throw std::runtime_error("thread pool: could not start worker thread " + std::to_string(started + 1) + " of " +
                             std::to_string(threads) + " (" + e.what() + "); ask for fewer threads");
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
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::ParallelFor(std::size_t n, const std::function<void(std::size_t)>& fn) {
  if (n == 0) return;
  if (getpid() != owner_pid_)
    throw std::runtime_error("the thread pool's " + std::to_string(workers_.size()) + " worker thread(s) belong to process " +
                             std::to_string(owner_pid_) + ", and this is its child " + std::to_string(getpid()) +
                             " after fork(), which has none: make the tuner in the child");
  Batch b;
  b.fn = &fn;
  b.n = n;
  b.errors.resize(n);
  std::unique_lock<std::mutex> lock(mu_);
  queue_.push_back(&b);
  cv_.notify_all();
  b.finished.wait(lock, [&] { return b.done == b.n; });
  lock.unlock();
  for (auto& e : b.errors)
    if (e) std::rethrow_exception(e);
}

void ThreadPool::Work() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_ && queue_.empty()) return;
    Batch* b = queue_.front();
    const std::size_t i = b->next++;
    if (b->next == b->n) queue_.erase(queue_.begin());
    lock.unlock();
    try {
      (*b->fn)(i);
    } catch (...) {
      b->errors[i] = std::current_exception();  // own slot: no lock needed
    }
    lock.lock();
    if (++b->done == b->n) b->finished.notify_all();
  }
}

}  // namespace tiltsitter::optim
