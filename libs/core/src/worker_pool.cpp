#include "dteach/core/worker_pool.hpp"

#include <utility>

#include "dteach/core/interrupt.hpp"

namespace dteach {

WorkerPool::WorkerPool(int threads, Wait wait) : wait_(wait) {
  // A thread starts with its creator's signal mask.
  const detail::SignalBlock held;
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void WorkerPool::run(std::size_t count, const std::function<void(std::size_t)>& fn) {
  if (workers_.empty() || count < 2) {
    for (std::size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    fn_ = &fn;
    count_ = count;
    next_.store(0);
    if (wait_ == Wait::every_worker) busy_ = workers_.size();
    ++generation_;
  }
  wake_.notify_all();
  drain(fn, count);
  std::unique_lock<std::mutex> lock(mutex_);
  if (wait_ == Wait::joined_workers) fn_ = nullptr;  // late workers stay out
  done_.wait(lock, [this] { return busy_ == 0; });
  fn_ = nullptr;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

void WorkerPool::drain(const std::function<void(std::size_t)>& fn, std::size_t count) {
  for (std::size_t i = next_.fetch_add(1); i < count; i = next_.fetch_add(1)) {
    try {
      fn(i);
    } catch (...) {
      next_.store(count);  // no thread starts another index
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
  }
}

void WorkerPool::work() {
  std::size_t seen = 0;
  for (;;) {
    const std::function<void(std::size_t)>* fn = nullptr;
    std::size_t count = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (fn_ == nullptr) continue;  // joined_workers: that loop is over
      fn = fn_;
      count = count_;
      if (wait_ == Wait::joined_workers) ++busy_;
    }
    drain(*fn, count);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      --busy_;
    }
    done_.notify_one();
  }
}

}  // namespace dteach
