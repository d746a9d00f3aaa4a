#pragma once
// Jobs on worker threads, results consumed in job order on the calling thread: the output of
// `score` does not depend on the thread count, and the first failure in log order is the one
// reported, exactly as one thread reports it.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace dteach::scoring::detail {

/// Runs job(i) for i in [0, n) on min(threads, n) workers and calls take(i, result) for
/// i = 0, 1, ... on this thread as soon as result i is there. A job's exception is rethrown
/// here when its turn comes (later jobs are abandoned); so is take's. One thread or one job: all
/// on this thread, no worker started.
template <class Result, class Job, class Take>
void run_in_order(std::size_t n, int threads, const Job& job, const Take& take) {
  if (threads <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) take(i, job(i));
    return;
  }
  std::vector<std::optional<Result>> results(n);
  std::vector<std::exception_ptr> errors(n);
  std::vector<char> done(n, 0);
  std::mutex m;
  std::condition_variable ready;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  const auto work = [&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      std::optional<Result> r;
      std::exception_ptr e;
      try {
        r.emplace(job(i));
      } catch (...) {
        e = std::current_exception();
      }
      {
        const std::lock_guard<std::mutex> lock(m);
        results[i] = std::move(r);
        errors[i] = e;
        done[i] = 1;
      }
      ready.notify_all();
    }
  };
  const auto workers = static_cast<std::size_t>(std::max(1, threads));
  std::vector<std::jthread> pool;
  // Declared after the pool, so destroyed first: on any way out the workers stop, then join.
  struct StopOnExit {
    std::atomic<bool>& stop;
    ~StopOnExit() { stop = true; }
  } stop_on_exit{stop};
  for (std::size_t w = 0; w < std::min(workers, n); ++w) pool.emplace_back(work);
  for (std::size_t i = 0; i < n; ++i) {
    std::optional<Result> r;
    std::exception_ptr e;
    {
      std::unique_lock<std::mutex> lock(m);
      ready.wait(lock, [&] { return done[i] != 0; });
      r = std::move(results[i]);
      e = errors[i];
    }
    if (e) std::rethrow_exception(e);
    take(i, std::move(*r));
  }
}

}  // namespace dteach::scoring::detail
