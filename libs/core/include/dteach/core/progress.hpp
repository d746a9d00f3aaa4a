#pragma once
/// How a long job (tuning, identification, dataset generation, scoring of many logs) tells its
/// caller how far it is. The tools draw a progress bar with an ETA from it on a terminal or with
/// --progress; the libraries never print.
#include <cstdint>
#include <functional>

namespace dteach {

/// Called with the units of work done so far and the total (both >= 0, done <= total; done never
/// decreases within one job), from the thread that called the job's Run function. An empty
/// function reports nothing. The unit is the job's own (logs, solves, iterations).
using Progress = std::function<void(std::int64_t done, std::int64_t total)>;

}  // namespace dteach
