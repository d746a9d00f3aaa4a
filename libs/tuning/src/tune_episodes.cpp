// Candidate episodes under relaxed thresholds (docs/tuning.md, "Episodes").
#include "dteach/tuning/tune_episodes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "dteach/core/error.hpp"
#include "dteach/core/units.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::tuning {

namespace {

/// The recognizer's slack on window edges and timestamps (recognizer.cpp, R2/R4) [s].
constexpr double kTimeEps = 1e-9;

const Validator kEpisodeCheck("episode option");

/// Per-log view: |f| per joint and the precondition prefix sums.
struct LogView {
  const log::JointLog& log;
  int dof;
  log::Index rows;
  std::vector<double> cum_v;  ///< cum_v[j] = sum over intervals 1..j of ||dq_j|| dt_j [rad]
  std::vector<double> cum_f;  ///< same for ||tau_ext|| [Nm s]

  explicit LogView(const log::JointLog& l) : log(l), dof(l.dof()), rows(l.samples.t.size()) {
    const auto& t = l.samples.t;
    const auto& dq = l.samples[log::Channel::dq];
    const auto& f = l.samples[log::Channel::tau_ext];
    cum_v.assign(static_cast<std::size_t>(rows), 0.0);
    cum_f.assign(static_cast<std::size_t>(rows), 0.0);
    for (log::Index j = 1; j < rows; ++j) {
      const double dt = t[j] - t[j - 1];
      const auto u = static_cast<std::size_t>(j);
      cum_v[u] = cum_v[u - 1] + dq.row(j).norm() * dt;
      cum_f[u] = cum_f[u - 1] + f.row(j).norm() * dt;
    }
  }
  [[nodiscard]] double af(log::Index row, int joint) const {
    return std::fabs(log.samples[log::Channel::tau_ext](row, joint));
  }
  [[nodiscard]] double t(log::Index row) const { return log.samples.t[row]; }
  /// R2: the window before sample n holds the intervals (t_{j-1}, t_j], j <= n - 1, that start
  /// no more than s before t_{n-1}.
  void window(log::Index n, double s, double& int_v, double& int_f) const {
    int_v = int_f = 0.0;
    if (n < 2) return;
    const log::Index last = n - 1;
    log::Index j0 = last;  // first interval index in the window
    while (j0 - 1 >= 1 && t(last) - t(j0 - 2) <= s + kTimeEps) --j0;
    const auto a = static_cast<std::size_t>(j0 - 1);
    const auto b = static_cast<std::size_t>(last);
    int_v = units::rad_to_deg(cum_v[b] - cum_v[a]);
    int_f = cum_f[b] - cum_f[a];
  }
};

}  // namespace

void EpisodeOptions::validate() const {
  if (c1_floor.empty()) kEpisodeCheck.fail("c1_floor", "needs one value per joint");
  kEpisodeCheck.positive_each("c1_floor", c1_floor);
  kEpisodeCheck.positive("horizon_s", horizon_s);
  kEpisodeCheck.positive("s", s);
  kEpisodeCheck.non_negative("tol", tol);
}

EpisodeSet extract_episodes(std::span<const log::JointLog> logs, const EpisodeOptions& options) {
  options.validate();
  EpisodeSet out;
  for (std::size_t li = 0; li < logs.size(); ++li) {
    const log::JointLog& lg = logs[li];
    if (static_cast<int>(options.c1_floor.size()) != lg.dof()) {
      kEpisodeCheck.fail("c1_floor", "has " + std::to_string(options.c1_floor.size()) +
                                  " values but log '" + display_value(lg.meta.name) + "' has " +
                                  std::to_string(lg.dof()) + " joints");
    }
    if (!lg.layout.has_channel(log::Channel::tau_ext)) {
      throw InputError("log '" + lg.meta.name + "': has no tau_ext (estimated contact torque)");
    }
    const LogView v(lg);
    const int dof = v.dof;
    const auto& floor = options.c1_floor;
    auto over = [&](log::Index r) {
      for (int i = 0; i < dof; ++i) {
        if (v.af(r, i) > floor[static_cast<std::size_t>(i)]) return true;
      }
      return false;
    };
    // Labels by t_start (stable), as scoring matches them.
    std::vector<std::size_t> by_start(lg.labels.size());
    std::iota(by_start.begin(), by_start.end(), std::size_t{0});
    std::stable_sort(by_start.begin(), by_start.end(), [&](std::size_t x, std::size_t y) {
      return lg.labels[x].t_start < lg.labels[y].t_start;
    });
    std::vector<char> claimed(lg.labels.size(), 0);
    for (const auto& l : lg.labels) {
      if (l.kind == log::LabelKind::double_tap) ++out.double_taps;
    }
    const bool has_state = lg.layout.has_state && lg.samples.state.size() == v.rows;

    log::Index n = 0;
    double t_last_over = -std::numeric_limits<double>::infinity();
    while (n < v.rows) {
      if (!over(n)) {
        ++n;
        continue;
      }
      // First excursion: running maxima until the leader (largest max / floor) falls (R1).
      Episode e;
      e.log = li;
      e.t_start = v.t(n);
      v.window(n, options.s, e.int_v, e.int_f);
      std::vector<double> run(static_cast<std::size_t>(dof));
      std::vector<log::Index> run_at(static_cast<std::size_t>(dof), n);
      for (int i = 0; i < dof; ++i) run[static_cast<std::size_t>(i)] = v.af(n, i);
      log::Index m = n + 1;
      int lead = 0;
      bool confirmed = false;
      for (; m < v.rows; ++m) {
        for (int i = 0; i < dof; ++i) {
          const auto u = static_cast<std::size_t>(i);
          if (v.af(m, i) > run[u]) {
            run[u] = v.af(m, i);
            run_at[u] = m;
          }
        }
        lead = 0;
        for (int i = 1; i < dof; ++i) {
          const auto u = static_cast<std::size_t>(i);
          if (run[u] / floor[u] > run[static_cast<std::size_t>(lead)] /
                                      floor[static_cast<std::size_t>(lead)]) {
            lead = i;
          }
        }
        if (v.af(m, lead) < run[static_cast<std::size_t>(lead)]) {
          confirmed = true;
          break;
        }
      }
      if (!confirmed) break;  // the log ended inside the excursion: no candidate (R9)
      e.t_p1 = v.t(run_at[static_cast<std::size_t>(lead)]);
      e.p1 = run;
      e.spikes.resize(static_cast<std::size_t>(dof));
      for (int i = 0; i < dof; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double tp = v.t(run_at[u]);
        auto& spikes = e.spikes[u];
        double prev = run[u];
        double valley = run[u];
        bool rising = false;
        double cur = 0.0;
        double t_cur = 0.0;
        log::Index r = run_at[u] + 1;
        for (; r < v.rows && v.t(r) - tp <= options.horizon_s + kTimeEps; ++r) {
          const double x = v.af(r, i);
          if (rising) {
            if (x > cur) {
              cur = x;
              t_cur = v.t(r);
            } else if (x < cur) {
              spikes.push_back({t_cur - tp, cur, valley});
              valley = x;
              rising = false;
            }
          } else if (x > prev) {
            rising = true;
            cur = x;
            t_cur = v.t(r);
          } else {
            valley = std::min(valley, x);
          }
          prev = x;
        }
      }
      // Which label holds the first peak (first by t_start), and the state there.
      e.kind = "background";
      for (std::size_t bi : by_start) {
        const log::Label& l = lg.labels[bi];
        if (l.t_start <= e.t_p1 && e.t_p1 <= l.t_end) {
          e.kind = std::string(log::to_string(l.kind));
          if (l.kind == log::LabelKind::double_tap && claimed[bi] == 0) {
            claimed[bi] = 1;
            e.positive = true;
          }
          break;
        }
      }
      if (has_state) {
        const log::Index at = run_at[static_cast<std::size_t>(lead)];
        e.locked = lg.samples.state[at] == static_cast<int>(log::BehaviorState::locked);
      }
      out.episodes.push_back(std::move(e));
      // Resume where the first excursion ends (every |f_i| back under the floor), not after
      // the horizon: the real recognizer's candidate can end as early as p1's confirmation
      // (a moving/loaded rejection) or a too-early second peak, after which a tap inside this
      // episode's horizon is a candidate of its own. Horizons may therefore overlap.
      log::Index end = m;
      while (end < v.rows && over(end)) ++end;
      for (log::Index r = n; r < end; ++r) {
        if (over(r)) t_last_over = v.t(r);
      }
      // Hold-off (R8, relaxed): quiet under the floor for s, or a fresh upward crossing of some
      // joint, which a recognizer with the (higher) real c1 would already treat as a new tap.
      n = end;
      while (n < v.rows) {
        const bool o = over(n);
        if (o) {
          bool crossing = false;
          for (int i = 0; i < dof && n > 0; ++i) {
            const auto u = static_cast<std::size_t>(i);
            crossing |= v.af(n, i) > floor[u] && v.af(n - 1, i) <= floor[u];
          }
          if (crossing) break;
          t_last_over = v.t(n);
        } else if (v.t(n) - t_last_over >= options.s - kTimeEps) {
          break;
        }
        ++n;
      }
    }
    for (std::size_t bi = 0; bi < lg.labels.size(); ++bi) {
      if (lg.labels[bi].kind == log::LabelKind::double_tap && claimed[bi] == 0) ++out.unreachable;
    }
  }
  return out;
}

}  // namespace dteach::tuning
