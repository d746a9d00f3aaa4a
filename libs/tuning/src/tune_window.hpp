#pragma once
// The dip / s stage of Tune() (docs/tuning.md, "dip and s"): both are searched on a grid with the
// exact recognizer after the surrogate stages, not by the surrogate. s is a window length in
// samples (its exact result is a step function of s / dt) and dip a between-taps condition the
// episodes record only through their valleys, so a grid of exact evaluations sees every value
// that makes a difference where the smooth surrogate would see none.
#include <span>
#include <vector>

#include "dteach/log/log.hpp"
#include "tune_margin.hpp"

namespace dteach::tuning::detail {

/// The values the stage tries, increasing.
struct WindowGrid {
  std::vector<double> s;    ///< [s]; only the start's value when s is held
  std::vector<double> dip;  ///< [-]; only the start's value when dip is held
  bool s_free = false, dip_free = false;
};

/// The smallest median sample period of the logs, rounded to 1 us (0.01 s when none has two
/// samples) [s].
[[nodiscard]] double sample_period(std::span<const log::JointLog> logs);

/// s at multiples of `dt` [s] inside options.s_range, at most 16 values (a coarser step, a
/// multiple of dt, when the range holds more); dip from dip_range.hi down by dip_step to
/// dip_range.lo; each with the start's value added when it lies inside its range. A held
/// parameter (options.fixed) has only the start's value.
[[nodiscard]] WindowGrid make_window_grid(const TuneOptions& options,
                                          const recognizer::Params& start, double dt);

/// `start` with s and dip set; e_v and e_f (unless held) scaled by s / start.s, so that the
/// precondition keeps its mean speed and mean force per second of window (clamped to their
/// boxes).
[[nodiscard]] recognizer::Params with_window(const TuneOptions& options,
                                             const recognizer::Params& start, double s, double dip);

struct WindowResult {
  recognizer::Params params;  ///< the start when no grid point is better
  Metrics metrics;            ///< never worse than the start's
  long long evaluations = 0;
};

/// Evaluates every grid point exactly; moves to the best one (better(); among equal results the
/// nearest to the start in grid steps, then the first in s-then-dip order) only when it beats
/// the start. With `centre` (the safe margin), then moves along s and then along dip inside the
/// run of grid values with the same training result, `fraction` of its width from the
/// permissive end (short s, high dip), when the run is bounded by failing values on both sides;
/// from the start itself (nothing better) only with `centre_at_start` (the tuner beat the prior,
/// as the margin stage requires).
[[nodiscard]] WindowResult search_window(const TuneOptions& options, const WindowGrid& grid,
                                         const recognizer::Params& start,
                                         const Metrics& start_metrics,
                                         const ExactEvaluation& exact, bool centre,
                                         bool centre_at_start);

/// Margins of dip and s at `params` (on the grid): along each free axis, the nearest grid value
/// below and above whose exact training result is worse than `metrics`, the other held.
[[nodiscard]] std::vector<ThresholdMargin> window_margins(const TuneOptions& options,
                                                          const WindowGrid& grid,
                                                          const recognizer::Params& params,
                                                          const Metrics& metrics,
                                                          const ExactEvaluation& exact,
                                                          long long& evaluations);

}  // namespace dteach::tuning::detail
