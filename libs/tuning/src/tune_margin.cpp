// The safe-margin stage (docs/tuning.md, "Safe margin"): with 0 training errors the surrogate
// optimum sits where the loss stops falling, which is often right at a negative about to fire
// (a ringing peak 0.01 Nm under a * p1). The exact result is piecewise constant in each
// threshold, so along each coordinate there is an interval of values with the same (or a better)
// exact result; the stage places the threshold inside it, further from the edge where false
// activations appear than from the one where misses appear.
#include "tune_margin.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tune_run.hpp"

namespace dteach::tuning::detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Lowering c1, a, t1, a_min / a or raising t2, e_v, e_f lets more candidates through.
bool permissive_above(const Space& space, int i) {
  return i == space.dof + 2 || i == space.dof + 3 || i == space.dof + 4;
}

bool is_log(const Space& space, int i) { return i != space.dof + 1 && i != space.dof + 2; }

/// Value of coordinate i in the threshold's own unit.
double value_of(const Space& space, int i, double u) { return is_log(space, i) ? std::exp(u) : u; }

double param_value(const recognizer::Params& p, const Space& space, int i) {
  if (i < space.dof) return p.c1[static_cast<std::size_t>(i)];
  // c2_mode decay's extra coordinate is the floor as a ratio, log(a_min / a) (Space::to_x).
  const double v[] = {p.a, p.t1, p.t2, p.e_v, p.e_f, p.a_min / p.a};
  return v[i - space.dof];
}

const char* unit_of(const Space& space, int i) {
  if (i < space.dof) return "Nm";
  static const char* const kUnits[] = {"", "s", "s", "deg", "Nm s", ""};
  return kUnits[i - space.dof];
}

/// The search along one coordinate with the others held.
class Line {
 public:
  Line(const Space& space, const recognizer::Params& base, std::vector<double> x, int i,
       const ExactEvaluation& exact, const Metrics& ref, long long& evaluations)
      : space_(space),
        base_(base),
        x_(std::move(x)),
        i_(static_cast<std::size_t>(i)),
        exact_(exact),
        ref_(ref),
        evaluations_(evaluations) {}

  /// Metrics at coordinate value u.
  Metrics at(double u) {
    std::vector<double> y = x_;
    y[i_] = u;
    ++evaluations_;
    return exact_(space_.to_params(y, base_));
  }
  bool ok(double u) { return not_worse(at(u), ref_); }

  /// Walks from x[i] in direction `dir` (+1 / -1) with doubling steps until the result gets
  /// worse or the box ends, then bisects the last step. Returns {last acceptable value, first
  /// failing value or NaN when the box edge is acceptable}.
  std::pair<double, double> edge(int dir, double step0, double tol) {
    const double u0 = x_[i_];
    const double bound = dir > 0 ? space_.upper[i_] : space_.lower[i_];
    double good = u0;
    double bad = kNaN;
    for (double step = step0;; step *= 2.0) {
      const double u = dir > 0 ? std::min(u0 + step, bound) : std::max(u0 - step, bound);
      if (u == good) break;  // at the box edge already
      if (!ok(u)) {
        bad = u;
        break;
      }
      good = u;
      if (u == bound) break;
    }
    if (std::isnan(bad)) return {good, kNaN};
    while (std::abs(bad - good) > tol) {
      const double mid = 0.5 * (good + bad);
      (ok(mid) ? good : bad) = mid;
    }
    return {good, bad};
  }

 private:
  const Space& space_;
  const recognizer::Params& base_;
  std::vector<double> x_;
  std::size_t i_;
  const ExactEvaluation& exact_;
  Metrics ref_;
  long long& evaluations_;
};

struct Interval1 {
  double good_lo, good_hi;  ///< acceptable extent
  double bad_lo, bad_hi;    ///< first failing values (NaN: none inside the box)
};

Interval1 measure(Line& line, const Space& space, int i, const MarginOptions& o) {
  const bool lg = is_log(space, i);
  const double tol = lg ? o.log_tolerance : o.time_tolerance;
  // First step: 1 % in a log coordinate, 5 ms (half a 100 Hz sample) in a time.
  const double step0 = lg ? 0.01 : 0.005;
  const auto [glo, blo] = line.edge(-1, step0, tol);
  const auto [ghi, bhi] = line.edge(+1, step0, tol);
  return {glo, ghi, blo, bhi};
}

}  // namespace

bool not_worse(const Metrics& m, const Metrics& ref) {
  return better(m, ref) || same_counts(m, ref);
}

MarginResult centre_thresholds(const Space& space, const recognizer::Params& start,
                               const Metrics& start_metrics, const ExactEvaluation& exact,
                               const MarginOptions& options) {
  MarginResult res;
  res.params = start;
  res.metrics = start_metrics;
  std::vector<double> x = space.to_x(start);
  // A measurement is a function of (x, res.metrics), which change together and only when a
  // coordinate moves: each coordinate's last one, with the number of moves before it, is reused
  // by the final sweep when no move came after it (the whole last round when nothing moved).
  int moves = 0;
  std::vector<Interval1> measured(static_cast<std::size_t>(space.size()));
  std::vector<int> measured_after(static_cast<std::size_t>(space.size()), -1);
  for (int round = 0; round < options.rounds; ++round) {
    const int moves_before = moves;
    for (int i = 0; i < space.size(); ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (space.fixed[ui]) continue;
      Line line(space, start, x, i, exact, res.metrics, res.evaluations);
      const Interval1 iv = measure(line, space, i, options);
      measured[ui] = iv;
      measured_after[ui] = moves;
      // The box edge is not data: a side without a failing value inside it says nothing of
      // where the nearest negative (or positive) lies, so only an interval the training data
      // bounds on both sides is centred (moving towards an open permissive side let teaching
      // through on fresh logs: docs/tuning.md, "Safe margin").
      if (std::isnan(iv.bad_lo) || std::isnan(iv.bad_hi)) continue;
      // Placed `fraction` of the acceptable interval from its permissive edge.
      const bool up = permissive_above(space, i);
      const double perm = up ? iv.good_hi : iv.good_lo;
      const double strict = up ? iv.good_lo : iv.good_hi;
      double target = perm + options.fraction * (strict - perm);
      // A value between two probes can still fail (a failing pocket narrower than a step):
      // halve back towards the current value, which is acceptable by construction.
      for (int k = 0; k < 4 && target != x[ui]; ++k) {
        std::vector<double> y = x;
        y[ui] = target;
        const recognizer::Params p = space.to_params(y, start);
        ++res.evaluations;
        const Metrics m = exact(p);
        if (not_worse(m, res.metrics)) {
          ++moves;  // target != x[ui] (the loop's condition): a real move
          x = std::move(y);
          res.params = p;
          res.metrics = m;
          break;
        }
        target = 0.5 * (target + x[ui]);
      }
    }
    if (moves == moves_before) break;
  }
  // The margins at the final point, each coordinate with the others held there.
  for (int i = 0; i < space.size(); ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (space.fixed[ui]) continue;
    Interval1 iv = measured[ui];
    if (measured_after[ui] != moves) {
      Line line(space, start, x, i, exact, res.metrics, res.evaluations);
      iv = measure(line, space, i, options);
    }
    ThresholdMargin tm;
    tm.name = space.name(i);
    tm.unit = unit_of(space, i);
    tm.before = param_value(start, space, i);
    tm.value = param_value(res.params, space, i);
    tm.fails_below = std::isnan(iv.bad_lo) ? kNaN : value_of(space, i, iv.bad_lo);
    tm.fails_above = std::isnan(iv.bad_hi) ? kNaN : value_of(space, i, iv.bad_hi);
    tm.box_below = value_of(space, i, space.lower[ui]);
    tm.box_above = value_of(space, i, space.upper[ui]);
    tm.permissive_above = permissive_above(space, i);
    res.margins.push_back(std::move(tm));
  }
  return res;
}

}  // namespace dteach::tuning::detail
