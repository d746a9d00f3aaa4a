// WorkerPool (dteach/core/worker_pool.hpp) in both wait modes: every index runs exactly once per
// loop on any thread count, a loop's results are complete when run() returns (each index's
// output checked against its own value), and the pool survives many short loops in a row (the
// HDF5 reader's pattern, where late workers must stay out of a finished loop).
#include "dteach/core/worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace dteach {
namespace {

using Wait = WorkerPool::Wait;

TEST(WorkerPool, EveryIndexOnceInBothModes) {
  for (const Wait wait : {Wait::every_worker, Wait::joined_workers}) {
    for (int threads = 1; threads <= 4; ++threads) {
      WorkerPool pool(threads, wait);
      EXPECT_EQ(pool.threads(), threads);
      for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{997}}) {
        std::vector<std::atomic<int>> calls(count);
        std::vector<std::size_t> out(count, 0);
        pool.run(count, [&](std::size_t i) {
          ++calls[i];
          out[i] = i * i + 1;  // each index writes only its own slot
        });
        for (std::size_t i = 0; i < count; ++i) {
          ASSERT_EQ(calls[i].load(), 1) << "threads " << threads << ", index " << i;
          ASSERT_EQ(out[i], i * i + 1);
        }
      }
    }
  }
}

TEST(WorkerPool, ManyShortLoopsInARow) {
  for (const Wait wait : {Wait::every_worker, Wait::joined_workers}) {
    WorkerPool pool(3, wait);
    std::atomic<long> total{0};
    for (int loop = 0; loop < 2000; ++loop) {
      pool.run(3, [&](std::size_t i) { total += static_cast<long>(i) + 1; });
    }
    EXPECT_EQ(total.load(), 2000L * (1 + 2 + 3));
  }
}

TEST(WorkerPool, LoopsRunOnSeveralThreads) {
  // Each index waits until two distinct threads have entered the loop (all giving up at one
  // deadline, so a failure cannot hang): with three threads some index must run off the caller's.
  WorkerPool pool(3, Wait::every_worker);
  std::mutex m;
  std::set<std::thread::id> seen;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  pool.run(64, [&](std::size_t) {
    {
      const std::lock_guard<std::mutex> lock(m);
      seen.insert(std::this_thread::get_id());
    }
    while (std::chrono::steady_clock::now() < deadline) {
      {
        const std::lock_guard<std::mutex> lock(m);
        if (seen.size() >= 2) return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  EXPECT_GE(seen.size(), 2u);
}

}  // namespace
}  // namespace dteach
