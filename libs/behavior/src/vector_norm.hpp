#pragma once
// Internal to libs/behavior: the Euclidean norm both state machines take of tau_ext and dq.
#include <cmath>
#include <span>

namespace dteach::behavior::detail {

/// sqrt(sum v_i^2) of a per-joint vector (span over the caller's fixed-size storage).
[[nodiscard]] inline double norm(std::span<const double> v) noexcept {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

}  // namespace dteach::behavior::detail
