// The dip / s stage (tune_window.hpp, docs/tuning.md "dip and s").
#include "tune_window.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "tune_run.hpp"

namespace dteach::tuning::detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Most s values of the grid: 16 is every sample of [0.05, 0.2] s at 100 Hz.
constexpr int kMaxS = 16;

/// To 1e-6 of the unit: grid values print as the decimals they stand for (0.07, not
/// 0.07000000000000001).
double micro(double v) { return std::round(v * 1e6) / 1e6; }

void add_sorted(std::vector<double>& v, double x) {
  if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  std::sort(v.begin(), v.end());
}

/// Index of `x` in `v`, or -1.
int index_of(const std::vector<double>& v, double x) {
  const auto it = std::find(v.begin(), v.end(), x);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

/// The run of indices around `at` whose result is not worse than `ref` along one axis, and the
/// first failing index on each side (-1 / n when the grid ends first).
struct Run {
  int lo = 0, hi = 0;  ///< acceptable extent
  int bad_lo = -1, bad_hi = -1;
};

template <class Ok>
Run run_around(int at, int n, Ok ok) {
  Run r{at, at, -1, n};
  for (int i = at - 1; i >= 0; --i) {
    if (!ok(i)) {
      r.bad_lo = i;
      break;
    }
    r.lo = i;
  }
  for (int i = at + 1; i < n; ++i) {
    if (!ok(i)) {
      r.bad_hi = i;
      break;
    }
    r.hi = i;
  }
  return r;
}

}  // namespace

double sample_period(std::span<const log::JointLog> logs) {
  double best = 0.0;
  for (const log::JointLog& lg : logs) {
    const auto& t = lg.samples.t;
    if (t.size() < 2) continue;
    std::vector<double> dt(static_cast<std::size_t>(t.size() - 1));
    for (log::Index i = 1; i < t.size(); ++i) dt[static_cast<std::size_t>(i - 1)] = t[i] - t[i - 1];
    auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
    std::nth_element(dt.begin(), mid, dt.end());
    if (*mid > 0.0 && (best == 0.0 || *mid < best)) best = *mid;
  }
  const double r = micro(best);
  return r > 0.0 ? r : 0.01;
}

WindowGrid make_window_grid(const TuneOptions& o, const recognizer::Params& start, double dt) {
  WindowGrid g;
  g.s_free = o.tune_window && !is_fixed(o, "s");
  g.dip_free = o.tune_window && !is_fixed(o, "dip");
  if (g.s_free) {
    const double width = o.s_range.hi - o.s_range.lo;
    const double step = dt * std::max(1.0, std::ceil(width / (kMaxS - 1) / dt - 1e-9));
    for (double k = std::ceil(o.s_range.lo / step - 1e-9); k * step <= o.s_range.hi + 1e-9; ++k) {
      if (k > 0) add_sorted(g.s, micro(k * step));
    }
  }
  if (g.dip_free) {
    for (double k = 0;; ++k) {
      const double d = micro(o.dip_range.hi - k * o.dip_step);
      if (d < o.dip_range.lo - 1e-12) break;
      add_sorted(g.dip, d);
    }
  }
  if (!g.s_free || (start.s >= o.s_range.lo && start.s <= o.s_range.hi)) add_sorted(g.s, start.s);
  if (g.s.empty()) {
    // A range narrower than the sample period: no window to search, and the start outside it.
    throw ConfigError("tune option s_range = [" + format_shortest(o.s_range.lo) + ", " +
                      format_shortest(o.s_range.hi) +
                      "] s: holds no multiple of the logs' sample "
                      "period (" +
                      format_shortest(dt) + " s), so no window s can be searched");
  }
  if (!g.dip_free || (start.dip >= o.dip_range.lo && start.dip <= o.dip_range.hi)) {
    add_sorted(g.dip, start.dip);
  }
  return g;
}

recognizer::Params with_window(const TuneOptions& o, const recognizer::Params& start, double s,
                               double dip) {
  recognizer::Params p = start;
  p.s = s;
  p.dip = dip;
  if (s != start.s) {
    const double k = s / start.s;
    if (!is_fixed(o, "e_v")) p.e_v = std::clamp(start.e_v * k, o.e_v_range.lo, o.e_v_range.hi);
    if (!is_fixed(o, "e_f")) p.e_f = std::clamp(start.e_f * k, o.e_f_range.lo, o.e_f_range.hi);
  }
  return p;
}

WindowResult search_window(const TuneOptions& o, const WindowGrid& g,
                           const recognizer::Params& start, const Metrics& start_metrics,
                           const ExactEvaluation& exact, bool centre, bool centre_at_start) {
  WindowResult res;
  res.params = start;
  res.metrics = start_metrics;
  const int ns = static_cast<int>(g.s.size());
  const int nd = static_cast<int>(g.dip.size());
  std::vector<Metrics> m(static_cast<std::size_t>(ns * nd));
  auto at = [&](int i, int j) -> Metrics& { return m[static_cast<std::size_t>(i * nd + j)]; };
  for (int i = 0; i < ns; ++i) {
    for (int j = 0; j < nd; ++j) {
      if (g.s[static_cast<std::size_t>(i)] == start.s && g.dip[static_cast<std::size_t>(j)] == start.dip) {
        at(i, j) = start_metrics;  // known: no evaluation
        continue;
      }
      at(i, j) = exact(with_window(o, start, g.s[static_cast<std::size_t>(i)],
                                   g.dip[static_cast<std::size_t>(j)]));
      ++res.evaluations;
    }
  }
  // The start's grid position (the nearest values when it lies outside a range).
  auto nearest = [](const std::vector<double>& v, double x) {
    int best = 0;
    for (int k = 1; k < static_cast<int>(v.size()); ++k) {
      if (std::abs(v[static_cast<std::size_t>(k)] - x) < std::abs(v[static_cast<std::size_t>(best)] - x)) best = k;
    }
    return best;
  };
  const int i0 = nearest(g.s, start.s);
  const int j0 = nearest(g.dip, start.dip);
  // A start outside a searched range is not a result: the best of the grid is, even when the
  // start scored better (the range is what was asked for).
  const bool start_on_grid = index_of(g.s, start.s) >= 0 && index_of(g.dip, start.dip) >= 0;
  Metrics best = start_on_grid ? start_metrics : m.front();
  for (const Metrics& x : m) {
    if (better(x, best)) best = x;
  }
  int bi = -1, bj = -1, bdist = 0;
  if (!start_on_grid || better(best, start_metrics)) {
    for (int i = 0; i < ns; ++i) {
      for (int j = 0; j < nd; ++j) {
        if (!same_counts(at(i, j), best)) continue;
        const int d = std::abs(i - i0) + std::abs(j - j0);
        if (bi < 0 || d < bdist) {
          bi = i;
          bj = j;
          bdist = d;
        }
      }
    }
  } else {
    // Nothing better: the start stays, centred like the other thresholds when asked to.
    bi = index_of(g.s, start.s);
    bj = index_of(g.dip, start.dip);
    if (!centre || !centre_at_start || bi < 0 || bj < 0) return res;
    best = start_metrics;
  }
  if (centre) {
    // Short s (a shorter hold-off, smaller integrals) and a high dip let more through.
    if (g.s_free) {
      const Run r = run_around(bi, ns, [&](int i) { return same_counts(at(i, bj), best); });
      if (r.bad_lo >= 0 && r.bad_hi < ns) {
        bi = static_cast<int>(std::lround(r.lo + o.margin_fraction * (r.hi - r.lo)));
      }
    }
    if (g.dip_free) {
      const Run r = run_around(bj, nd, [&](int j) { return same_counts(at(bi, j), best); });
      if (r.bad_lo >= 0 && r.bad_hi < nd) {
        bj = static_cast<int>(std::lround(r.hi - o.margin_fraction * (r.hi - r.lo)));
      }
    }
  }
  res.params = with_window(o, start, g.s[static_cast<std::size_t>(bi)], g.dip[static_cast<std::size_t>(bj)]);
  res.metrics = at(bi, bj);
  return res;
}

std::vector<ThresholdMargin> window_margins(const TuneOptions& o, const WindowGrid& g,
                                            const recognizer::Params& p, const Metrics& metrics,
                                            const ExactEvaluation& exact, long long& evaluations) {
  std::vector<ThresholdMargin> out;
  auto axis = [&](const std::vector<double>& v, double value, bool is_s) {
    const int at = index_of(v, value);
    if (at < 0) return;  // the start, outside the range, was kept: no grid line through it
    const int n = static_cast<int>(v.size());
    const Run r = run_around(at, n, [&](int k) {
      const double x = v[static_cast<std::size_t>(k)];
      ++evaluations;
      const Metrics mk = exact(is_s ? with_window(o, p, x, p.dip) : with_window(o, p, p.s, x));
      return not_worse(mk, metrics);
    });
    ThresholdMargin tm;
    tm.name = is_s ? "s" : "dip";
    tm.unit = is_s ? "s" : "";
    tm.before = value;
    tm.value = value;
    tm.fails_below = r.bad_lo >= 0 ? v[static_cast<std::size_t>(r.bad_lo)] : kNaN;
    tm.fails_above = r.bad_hi < n ? v[static_cast<std::size_t>(r.bad_hi)] : kNaN;
    tm.box_below = v.front();
    tm.box_above = v.back();
    tm.permissive_above = !is_s;
    out.push_back(std::move(tm));
  };
  if (g.dip_free) axis(g.dip, p.dip, false);
  if (g.s_free) axis(g.s, p.s, true);
  return out;
}

}  // namespace dteach::tuning::detail
