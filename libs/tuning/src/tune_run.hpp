#pragma once
// Pieces of Tune() shared with tune.cpp and the tests: the prior with the fixes applied, and the
// rule that drops duplicate starts (docs/tuning.md, "Duplicate starts").
#include <span>
#include <string>
#include <vector>

#include "dteach/tuning/tune.hpp"

namespace dteach::tuning::detail {

/// Whether `--fix` (TuneOptions::fixed) holds the parameter `name`.
[[nodiscard]] bool is_fixed(const TuneOptions& o, const std::string& name);

/// The prior with the fixed values applied.
[[nodiscard]] recognizer::Params fixed_prior(const TuneOptions& o);

/// Where one start stands after a temperature.
struct StartState {
  int start = 0;
  std::vector<double> x;  ///< coordinates after the temperature's solve
  Metrics last;           ///< exact training result of x
  Metrics incumbent;      ///< its best exact training result so far (ties: the earlier stage)
  bool converged = true;  ///< its solve ran to convergence (it did not stop near another start)
};

/// Equal exact training counts: tp, fp, fn and false activations while locked.
[[nodiscard]] bool same_counts(const Metrics& a, const Metrics& b);

/// True when a and b are the same point to the surrogate at `temperature`: equal exact training
/// counts (tp, fp, fn, fa_locked) and every free coordinate within tolerance x T (log
/// coordinates) or tolerance x T x 0.05 s (t1, t2), a fraction of the width of the surrogate's
/// logistic steps. tolerance 0: never.
[[nodiscard]] bool same_point(const StartState& a, const StartState& b, const Space& space,
                              double temperature, double tolerance);

/// For each state (in start order), the index into `states` of the one it is merged into, or
/// its own index when it goes on. Each state is compared with the states kept before it, in
/// order; at the first match the one with the better incumbent (better(); a tie keeps the
/// earlier start) goes on and the other is dropped. Deterministic: a function of the states only.
[[nodiscard]] std::vector<std::size_t> merge_duplicates(std::span<const StartState> states,
                                                        const Space& space, double temperature,
                                                        double tolerance);

}  // namespace dteach::tuning::detail
