#pragma once
/// A fixed set of worker threads that runs one index loop at a time, the caller's thread working
/// too (the tuner's candidate evaluations, the HDF5 reader's chunk decoding, identification's
/// regressor blocks). Each index must write only its own outputs, so which thread ran which index
/// never shows in a result: both give the same bits for any thread count. The workers hold
/// SIGINT, SIGTERM and SIGHUP back (they live on, e.g. the HDF5 reader's pool): those signals go
/// to a thread that can be told to hold them, so an output set's commit is never cut short by a
/// signal taken on a worker (interrupt.hpp).
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dteach {

class WorkerPool {
 public:
  /// Which workers run() waits for before it returns.
  enum class Wait {
    /// Every worker, each of which takes part in every loop (the tuner: few, long loops).
    every_worker,
    /// Only those that joined the loop before the caller ran out of indices; later ones stay
    /// out. On a loaded machine a worker not yet scheduled would otherwise stall the caller of
    /// many short loops (the HDF5 reader's chunk batches).
    joined_workers,
  };

  /// `threads` >= 1 threads in all, the caller's included (threads - 1 are started).
  explicit WorkerPool(int threads, Wait wait = Wait::every_worker);
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool();

  [[nodiscard]] int threads() const noexcept { return static_cast<int>(workers_.size()) + 1; }

  /// Calls fn(i) once for every i in [0, count), spread over the threads; returns when all are
  /// done. Fewer than two indices, or no workers: all on the caller's thread. When fn throws (on
  /// any thread), the other threads start at most the one index each had already taken, and the
  /// first exception is rethrown here once no thread runs fn any more; the pool stays usable.
  void run(std::size_t count, const std::function<void(std::size_t)>& fn);

 private:
  void drain(const std::function<void(std::size_t)>& fn, std::size_t count);
  void work();

  const Wait wait_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t busy_ = 0;  ///< workers run() still waits for
  std::size_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;  ///< the first exception of the current loop
};

}  // namespace dteach
