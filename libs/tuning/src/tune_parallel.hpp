#pragma once
// The tuner's threads: the shared pool (dteach/core/worker_pool.hpp) in its default mode, every
// worker in every loop. Each index writes only its own outputs, so the tuner's figures are the
// same bits for any thread count (docs/tuning.md, "Threads").
#include "dteach/core/worker_pool.hpp"

namespace dteach::tuning::detail {

using WorkerPool = dteach::WorkerPool;

}  // namespace dteach::tuning::detail
