// WorkerPool (dteach/core/worker_pool.hpp) in both wait modes: every index runs exactly once per
// loop on any thread count, a loop's results are complete when run() returns (each index's
// output checked against its own value), and the pool survives many short loops in a row (the
// HDF5 reader's pattern, where late workers must stay out of a finished loop).
#include "dteach/core/worker_pool.hpp"

#include <gtest/gtest.h>

#include <pthread.h>

#include <atomic>
#include <csignal>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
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

// Both the caller's and a worker's exception: run() waits for every thread that joined, stops
// handing out indices, rethrows the first one, and the next loop runs normally.
TEST(WorkerPool, AnExceptionOnAnyThreadIsRethrownByRun) {
  for (const Wait wait : {Wait::every_worker, Wait::joined_workers}) {
    WorkerPool pool(3, wait);
    const auto caller = std::this_thread::get_id();
    for (const bool on_caller : {true, false}) {
      std::atomic<int> started{0};
      try {
        pool.run(1000, [&](std::size_t i) {
          ++started;
          const bool mine = (std::this_thread::get_id() == caller) == on_caller;
          // Without a worker taking part (joined_workers on a busy machine) the caller throws.
          if (i >= 10 && (mine || i == 500)) throw std::runtime_error("index " + std::to_string(i));
          std::this_thread::sleep_for(std::chrono::microseconds(50));
        });
        ADD_FAILURE() << "run() returned without the exception";
      } catch (const std::runtime_error& e) {
        EXPECT_EQ(std::string(e.what()).rfind("index ", 0), 0u);
      }
      EXPECT_LT(started.load(), 1000);  // the rest were not started
      std::atomic<std::size_t> sum{0};
      pool.run(100, [&](std::size_t i) { sum += i; });
      EXPECT_EQ(sum.load(), 4950u);  // 0 + 1 + ... + 99
    }
  }
}

// The workers hold SIGINT, SIGTERM and SIGHUP back, so a process-directed signal is taken by a
// thread that can hold it during an output set's commit (interrupt.hpp).
TEST(WorkerPool, WorkersHoldTheInterruptSignals) {
  sigset_t before;
  sigemptyset(&before);
  pthread_sigmask(SIG_BLOCK, nullptr, &before);
  WorkerPool pool(3, Wait::every_worker);
  const auto caller = std::this_thread::get_id();
  std::atomic<int> checked{0};
  std::atomic<int> open{0};
  // Generous: on a loaded machine (or under a sanitizer) a worker may start late.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  pool.run(64, [&](std::size_t) {
    if (std::this_thread::get_id() == caller) {
      while (checked.load() == 0 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      return;
    }
    sigset_t set;
    sigemptyset(&set);
    pthread_sigmask(SIG_BLOCK, nullptr, &set);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) open += sigismember(&set, sig) ? 0 : 1;
    ++checked;
  });
  EXPECT_GT(checked.load(), 0);
  EXPECT_EQ(open.load(), 0);
  // The caller's own mask is left as it was.
  sigset_t after;
  sigemptyset(&after);
  pthread_sigmask(SIG_BLOCK, nullptr, &after);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP})
    EXPECT_EQ(sigismember(&after, sig), sigismember(&before, sig)) << sig;
}

}  // namespace
}  // namespace dteach
