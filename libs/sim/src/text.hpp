#pragma once
// Private to libs/sim: number text in the messages and reports of the scenario, signal and
// dataset files.
#include <string>

#include "dteach/core/number.hpp"
#include "dteach/core/random.hpp"

namespace dteach::sim::detail {

/// Shortest text that reads back to the same double.
inline std::string num(double v) { return format_shortest(v); }

/// Fixed decimals, for reports.
inline std::string fmtp(double v, int precision = 3) { return format_fixed(v, precision); }

/// A range as options and messages spell it: `[lo, hi]`.
inline std::string show(const Range& r) { return "[" + num(r.lo) + ", " + num(r.hi) + "]"; }

}  // namespace dteach::sim::detail
