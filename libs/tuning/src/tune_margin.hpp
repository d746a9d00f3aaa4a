#pragma once
// The safe-margin stage of Tune(): after the surrogate stages, every free threshold is moved from
// the edge of the surrogate optimum into the interval over which the exact training result does
// not get worse, weighted away from the permissive edge (docs/tuning.md, "Safe margin").
#include <functional>
#include <span>
#include <vector>

#include "dteach/tuning/tune.hpp"

namespace dteach::tuning::detail {

/// Exact training result of a parameter set (the real recognizer and libs/scoring).
using ExactEvaluation = std::function<Metrics(const recognizer::Params&)>;

struct MarginOptions {
  /// position in the acceptable interval, as the fraction of its width (in the coordinate: log
  /// for c1, a, e_v, e_f) from its permissive edge, where false activations appear; in (0, 1)
  double fraction = 0.75;
  int rounds = 3;                ///< coordinate rounds; >= 1
  double log_tolerance = 1e-3;   ///< edge precision of a log coordinate (0.1 %) [-]
  double time_tolerance = 1e-4;  ///< edge precision of t1, t2 [s]
};

struct MarginResult {
  recognizer::Params params;  ///< the centred parameters (the start when nothing moved)
  Metrics metrics;            ///< their exact training result: never worse than the start's
  std::vector<ThresholdMargin> margins;  ///< per free coordinate, measured at `params`
  long long evaluations = 0;             ///< exact evaluations the stage made
};

/// True when `m` is not worse than `ref`: better() or the same counts (tp, fp, fn, fa_locked).
/// Equal-cost trades (a miss exchanged for a false activation) are worse: they change counts.
[[nodiscard]] bool not_worse(const Metrics& m, const Metrics& ref);

/// Moves each free coordinate of `space` (c1_i, a, t1, t2, e_v, e_f in turn, `rounds` times) to
/// `fraction` of its acceptable interval from the permissive edge, holding the others; a
/// coordinate with no failing value inside the box on one side (or both) stays. Single-threaded and
/// a function of the numbers only: the same bits for any thread count of the surrogate.
[[nodiscard]] MarginResult centre_thresholds(const Space& space, const recognizer::Params& start,
                                             const Metrics& start_metrics,
                                             const ExactEvaluation& exact,
                                             const MarginOptions& options);

}  // namespace dteach::tuning::detail
