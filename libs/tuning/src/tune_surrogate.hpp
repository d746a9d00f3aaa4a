#pragma once
// Smooth surrogate of Algorithm 1 over episodes, and its Ceres solve (docs/tuning.md).
#include <span>
#include <vector>

#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_episodes.hpp"
#include "tune_parallel.hpp"

namespace dteach::tuning::detail {

struct SurrogateOptions {
  double temperature = 0.1;  ///< dimensionless width of every smooth step
  double fa_weight = 3.0;    ///< weight of a locked negative's squared residual
  double prior_weight = 1e-3;
  double shape_weight = 0.1;  ///< pull of c1's shape (log c1_i - mean) towards the prior's
  double dip = 1.0;           ///< the recognizer's dip (held fixed)
  /// the recognizer's tau_r [s] (held fixed), used when the Space is in c2_mode decay
  double tau_r = 0.078;
  int max_iterations = 50;
  /// evaluates the episodes of one point (null: the caller's thread); the result does not
  /// depend on its thread count
  WorkerPool* pool = nullptr;
  /// stop as soon as an iterate is within `near_tolerance` of one of these points (all
  /// coordinates; closeness as same_point() measures it at this temperature): the start has
  /// reached where another one converged (docs/tuning.md, "Duplicate starts")
  std::vector<std::vector<double>> stop_near;
  double near_tolerance = 0.0;
};

struct SolveResult {
  std::vector<double> x;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  int stopped_near = -1;  ///< index into stop_near of the point it stopped at, or -1
};

/// True when the free coordinates of x and y are within tolerance x T (log coordinates) or
/// tolerance x T x 0.05 s (t1, t2) of each other; tolerance 0: never.
[[nodiscard]] bool near(std::span<const double> x, std::span<const double> y, const Space& space,
                        double temperature, double tolerance);

/// Smooth acceptance probability of episode `e` at coordinates `x` (Space layout); tau_r > 0 [s]:
/// c2_mode decay with that time constant (x then holds log(a_min / a) after log e_f).
[[nodiscard]] double accept_probability(const Episode& e, std::span<const double> x, int dof,
                                        double temperature, double dip, double tau_r = 0.0);

/// Minimises the surrogate from `x0` (inside the box) with Ceres over the free coordinates;
/// deterministic: the same bits for any pool size.
[[nodiscard]] SolveResult solve(const EpisodeSet& episodes, const Space& space,
                                std::vector<double> x0, const SurrogateOptions& options);

}  // namespace dteach::tuning::detail
