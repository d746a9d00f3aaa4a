// Algorithm 1 for sampled data. The numbered choices (R1..R10) are explained in
// docs/recognizer.md; the comments here name them so code and document stay in step.
#include "dteach/recognizer/recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/units.hpp"
#include "dteach/core/validate.hpp"
#include "row.hpp"
#include "simd.hpp"
#include "window.hpp"

namespace dteach::recognizer {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using detail::kTimeEps;
}  // namespace

double Recognizer::window_entries(double s, double min_dt_hint) noexcept {
  return std::ceil(s / min_dt_hint) + 2.0;
}

Recognizer::Recognizer(Params params, int dof, double min_dt_hint)
    : params_(std::move(params)), dof_(dof) {
  params_.validate(dof);
  detail::check_simd_setting();
  Validator("recognizer").positive("min_dt_hint", min_dt_hint);
  const double entries = window_entries(params_.s, min_dt_hint);
  if (entries > kMaxWindowEntries) {
    Validator("recognizer parameter")
        .fail("s", params_.s,
              "over samples as close as min_dt_hint = " + format_shortest(min_dt_hint) +
                  " s needs a window of " + format_shortest(entries) + " entries, more than " +
                  format_shortest(kMaxWindowEntries) + "; shorten s or raise min_dt_hint");
  }
  c1_.fill(std::numeric_limits<double>::infinity());
  for (int i = 0; i < dof_; ++i) c1_[static_cast<size_t>(i)] = params_.c1[static_cast<size_t>(i)];
  const auto joints = static_cast<size_t>(dof_);
  for (size_t m = 0; m < joints * kScanRows; ++m)
    scan_limit_[m] = std::min(c1_[m % joints], detail::kFastLimit);
  e_v_rad_ = units::deg_to_rad(params_.e_v);
  state_.window.resize(static_cast<size_t>(entries));
  window_cap_ = state_.window.size();
  // 1e6 [rad] or [Nm s] in one interval is far past any threshold; the cap of a full window of
  // entries keeps the int64 sums from overflowing on absurd values or gaps (>= 2 units per
  // entry at the largest window, ~1.8e4 at 500 entries).
  const auto by_window =
      std::numeric_limits<std::int64_t>::max() / static_cast<std::int64_t>(state_.window.size());
  entry_limit_ = std::min(static_cast<std::int64_t>(1e6 / kWindowQuantum), by_window);
  packed_max_ = detail::packed_quanta_max(entry_limit_);
  reset();
}

void Recognizer::reset() noexcept {
  std::vector<WindowEntry> keep = std::move(state_.window);
  state_ = State{};
  state_.window = std::move(keep);
}

bool Recognizer::quiet() const noexcept {
  // A capped entry stands for more than any threshold the cap allows to be compared with.
  if (quiet_proven_) return true;
  return state_.capped == 0 && static_cast<double>(state_.sum_v) * kWindowQuantum < e_v_rad_ &&
         static_cast<double>(state_.sum_f) * kWindowQuantum < params_.e_f;
}

double Recognizer::c2_at(double t_v) const noexcept {
  const Params& p = params_;
  if (p.c2_mode == C2Mode::constant) return state_.cand.c2;
  // Beyond the paper: the scale follows the ringing's envelope down to its floor (one exp per
  // tested second peak, never per sample).
  return state_.cand.p1 * std::max(p.a_min, p.a * std::exp(-t_v / p.tau_r));
}

Reason Recognizer::late_reason() const noexcept {
  return state_.best_small_p2 > 0.0 ? Reason::second_peak_too_small : Reason::timeout;
}

const Event* Recognizer::finish(Reason reason, double t) noexcept {
  State& st = state_;
  Event& e = decided_;
  e = st.cand;
  e.recognized = reason == Reason::none;
  e.reason = reason;
  e.t_decided = t;
  if (reason == Reason::second_peak_too_small) {
    e.p2 = st.best_small_p2;
    e.t_p2 = st.best_small_t;
    e.t_v = st.best_small_t - e.t_p1;
    e.c2 = st.best_small_c2;
  }
  st.phase = Phase::holdoff;
  st.holdoff_needs_quiet = e.recognized;  // R8
  st.best_small_p2 = 0.0;
  return &e;
}

std::optional<Event> Recognizer::step(const Sample& sample) noexcept {
  if (sample.dq.size() < static_cast<size_t>(dof_) ||
      sample.tau_ext.size() < static_cast<size_t>(dof_)) {
    ++state_.skipped;
    return std::nullopt;
  }
  // An idle sample only sets the optional's flag: the Event is copied only when one is decided.
  if (const Event* e = with_dof([&](auto dof) {
        return step_impl<true>(sample.t, sample.dq.data(), sample.tau_ext.data(), dof);
      }))
    return *e;
  return std::nullopt;
}

template <bool kLive, typename Dof>
const Event* Recognizer::step_impl(double t, const double* dq, const double* tau,
                                   Dof dof_value) noexcept {
  State& st = state_;
  // Inputs are validated by the readers; a caller feeding bad samples gets them skipped (R10).
  if (!std::isfinite(t) || (st.have_prev && !(t > st.t_prev))) {
    ++st.skipped;
    return nullptr;
  }
  const std::size_t dof = dof_value;
  double v2 = 0.0;
  double f2 = 0.0;
  std::array<double, kMaxJoints> af;  // |f_i| [Nm]
  const detail::RowFlags flags = detail::row_flags(dq, tau, c1_.data(), dof, af.data());
  const bool over = flags.over;  // any |f_i| > c1_i
  // Without the window only the sums' finiteness matters, and values within kFastLimit have
  // finite squares: the sums are formed only for a row with a larger value, NaN or Inf.
  if (kLive || !flags.within) {
    detail::square_sums(dq, tau, dof, v2, f2);
    if (!std::isfinite(v2) || !std::isfinite(f2)) {
      ++st.skipped;
      return nullptr;
    }
  }
  ++st.samples;
  if (over) st.t_last_over = t;
  if constexpr (kLive) {
    if (st.have_prev) evict();
  }
  // Idle and under every threshold: nothing but the window moves.
  const Event* out = nullptr;
  if (st.phase != Phase::idle || over) out = advance(t, af, over, dof_value);
  if constexpr (kLive) {
    if (st.have_prev) {
      const double dt = t - st.t_prev;
      double cv = 0.0;
      double cf = 0.0;
      detail::window_terms(v2, f2, dt, cv, cf);
      push_window(st.t_prev, cv, cf);
    }
  }
  st.t_prev = t;
  st.have_prev = true;
  return out;
}

// Both forms for each joint-count type with_dof() hands out (block.cpp calls them too).
template const Event* Recognizer::step_impl<true>(double, const double*, const double*,
                                                  Dof6) noexcept;
template const Event* Recognizer::step_impl<false>(double, const double*, const double*,
                                                   Dof6) noexcept;
template const Event* Recognizer::step_impl<true>(double, const double*, const double*,
                                                  Dof7) noexcept;
template const Event* Recognizer::step_impl<false>(double, const double*, const double*,
                                                   Dof7) noexcept;
template const Event* Recognizer::step_impl<true>(double, const double*, const double*,
                                                  std::size_t) noexcept;
template const Event* Recognizer::step_impl<false>(double, const double*, const double*,
                                                   std::size_t) noexcept;

template <typename Dof>
[[gnu::always_inline]] inline const Event* Recognizer::advance(
    double t, const std::array<double, kMaxJoints>& af, bool over, Dof dof_value) noexcept {
  State& st = state_;
  const std::size_t dof = dof_value;
  const Event* out = nullptr;
  const Params& p = params_;
  const auto k = static_cast<size_t>(std::max(st.cand.joint, 0));
  // Between the taps: wait for the dip, or for a second peak when |f_j| is under dip * c1_j
  // already; a rise in wait_dip is measured from this sample.
  const auto enter_gap = [&](size_t j) {
    st.phase = af[j] < p.dip * c1_[j] ? Phase::wait_second : Phase::wait_dip;
    st.exc_max = 0.0;
    st.dip_low = af[j];
  };
  switch (st.phase) {
    case Phase::idle: {
      if (over) {
        // R2/R3: preconditions are judged on the s-window that ends where this excursion began,
        // so the tap cannot veto itself.
        st.cand = Event{};
        st.cand.t_start = t;
        st.cand.int_v = units::rad_to_deg(static_cast<double>(st.sum_v) * kWindowQuantum);
        st.cand.int_f = static_cast<double>(st.sum_f) * kWindowQuantum;
        st.cand.t_p2 = kNaN;
        st.cand.p2 = kNaN;
        st.cand.t_v = kNaN;
        for (std::size_t u = 0; u < dof; ++u) {
          st.run_max[u] = af[u];
          st.run_max_t[u] = t;
        }
        st.phase = Phase::first_peak;
      }
      break;
    }
    case Phase::first_peak: {
      // R1: a peak is a local maximum confirmed by the first lower sample. The receptor joint is
      // the one with the largest running p_i / c1_i (ties: lowest joint).
      for (std::size_t u = 0; u < dof; ++u) {
        if (af[u] > st.run_max[u]) {
          st.run_max[u] = af[u];
          st.run_max_t[u] = t;
        }
      }
      // The quotients first (two per packed division: the same IEEE quotients), then the
      // scalar argmax over them.
      std::array<double, kMaxJoints> ratio{};
      size_t u0 = 0;
#if defined(__SSE2__)
      for (; u0 + 2 <= dof; u0 += 2) {
        _mm_storeu_pd(ratio.data() + u0, _mm_div_pd(_mm_loadu_pd(st.run_max.data() + u0),
                                                   _mm_loadu_pd(c1_.data() + u0)));
      }
#endif
      for (; u0 < dof; ++u0) ratio[u0] = st.run_max[u0] / c1_[u0];
      size_t lead = 0;
      double best = ratio[0];
      for (std::size_t u = 1; u < dof; ++u) {
        const double r = ratio[u];
        if (r > best) {
          best = r;
          lead = u;
        }
      }
      if (af[lead] < st.run_max[lead]) {
        Event& c = st.cand;
        c.joint = static_cast<int>(lead);
        c.p1 = st.run_max[lead];
        c.t_p1 = st.run_max_t[lead];
        c.ratio = best;
        c.c2 = p.a * c.p1;
        // R3: Algorithm 1 checks the preconditions before peak detection; judging them here,
        // once p1 is known, lets the rejection carry the peak's numbers.
        if (c.int_v >= p.e_v) {
          out = finish(Reason::moving, t);
        } else if (c.int_f >= p.e_f) {
          out = finish(Reason::loaded, t);
        } else {
          st.best_small_p2 = 0.0;
          enter_gap(lead);
        }
      }
      break;
    }
    case Phase::wait_dip:
      // R5: the two taps must be two peaks: |f_k| has to fall below dip * c1_k in between.
      if (t - st.cand.t_p1 >= p.t2 - kTimeEps) {
        out = finish(late_reason(), t);
      } else if (af[k] < p.dip * c1_[k]) {
        st.phase = Phase::wait_second;
      } else if (p.c2_mode == C2Mode::decay &&
                 (st.exc_max > 0.0 || t - st.cand.t_p1 <= p.t1 + kTimeEps)) {
        // R7 without a dip (decay mode only): c2(t) follows the ringing's envelope, so a peak
        // that rises from a low before t1 above c2 is no ringing but a too fast second tap, even
        // when |f_k| never fell below dip * c1_k in between (two taps merged by the first one's
        // ringing). A constant c2 = a p1 is tuned low for weak second taps, and early ringing
        // peaks pass it: there only a dip tells a tap from ringing (docs/recognizer.md).
        if (st.exc_max == 0.0) {
          if (af[k] < st.dip_low) {
            st.dip_low = af[k];
          } else if (af[k] > st.dip_low) {
            st.exc_max = af[k];
            st.exc_max_t = t;
          }
        } else if (af[k] > st.exc_max) {
          st.exc_max = af[k];
          st.exc_max_t = t;
        } else if (af[k] < st.exc_max) {
          const double tv = st.exc_max_t - st.cand.t_p1;
          if (const double c2 = c2_at(tv); tv <= p.t1 + kTimeEps && st.exc_max > c2) {
            st.cand.c2 = c2;
            st.cand.p2 = st.exc_max;
            st.cand.t_p2 = st.exc_max_t;
            st.cand.t_v = tv;
            out = finish(Reason::too_early, t);
          } else {
            st.exc_max = 0.0;
            st.dip_low = af[k];
          }
        }
      }
      break;
    case Phase::wait_second:
      // R4: t_v is measured from the first peak's sample; a second peak must lie strictly inside
      // (t1, t2), so once t - t_p1 >= t2 nothing later can qualify.
      if (t - st.cand.t_p1 >= p.t2 - kTimeEps) {
        out = finish(late_reason(), t);
      } else if (af[k] > p.dip * c1_[k]) {
        st.exc_max = af[k];
        st.exc_max_t = t;
        st.phase = Phase::second_peak;
      }
      break;
    case Phase::second_peak: {
      if (af[k] > st.exc_max) {
        st.exc_max = af[k];
        st.exc_max_t = t;
      } else if (af[k] < st.exc_max) {
        const double p2 = st.exc_max;
        const double tv = st.exc_max_t - st.cand.t_p1;
        if (tv >= p.t2 - kTimeEps) {
          out = finish(late_reason(), t);
        } else if (const double c2 = c2_at(tv); p2 > c2) {
          st.cand.c2 = c2;
          st.cand.p2 = p2;
          st.cand.t_p2 = st.exc_max_t;
          st.cand.t_v = tv;
          // R7: a second tap as strong as c2 before t1 is a real (too fast) second tap, not
          // resonance, which decays below a * p1 by the choice of a (paper eq. 1).
          out = finish(tv > p.t1 + kTimeEps ? Reason::none : Reason::too_early, t);
        } else {
          // R6: a spike below c2 is resonance (or a weak tap); remembered if inside (t1, t2): the
          // largest, or in decay mode the one nearest its own threshold (largest p2 / c2).
          const bool nearer =
              p.c2_mode == C2Mode::constant
                  ? p2 > st.best_small_p2
                  : st.best_small_p2 == 0.0 || p2 * st.best_small_c2 > st.best_small_p2 * c2;
          if (tv > p.t1 + kTimeEps && nearer) {
            st.best_small_p2 = p2;
            st.best_small_t = st.exc_max_t;
            st.best_small_c2 = c2;
          }
          enter_gap(k);
        }
      }
      if (!out && st.phase == Phase::second_peak && t - st.cand.t_p1 >= p.t2 - kTimeEps) {
        // Still rising at t2: its peak comes too late.
        out = finish(late_reason(), t);
      }
      break;
    }
    case Phase::holdoff:
      // R8: no new first peak until every joint has stayed under its threshold for s (a ringing
      // tail crosses zero, so one sample under c1 proves nothing) and, after a recognition, the
      // preconditions hold again: a tap's tail never starts a candidate.
      if (!over && t - st.t_last_over >= p.s - kTimeEps && (!st.holdoff_needs_quiet || quiet())) {
        st.phase = Phase::idle;
      }
      break;
  }

  return out;
}

std::string describe(const Event& e) {
  char buf[512];
  const int joint = e.joint + 1;
  if (e.recognized) {
    std::snprintf(buf, sizeof buf,
                  "t=%.3f s recognized: joint %d, p1=%.3f Nm at %.3f s (%.2f x c1), p2=%.3f Nm > "
                  "c2=%.3f Nm, t_v=%.3f s",
                  e.t_decided, joint, e.p1, e.t_p1, e.ratio, e.p2, e.c2, e.t_v);
    return buf;
  }
  const std::string head = "t=" +
                           [&] {
                             char b[32];
                             std::snprintf(b, sizeof b, "%.3f", e.t_decided);
                             return std::string(b);
                           }() +
                           " s rejected (" + std::string(to_string(e.reason)) + "): ";
  switch (e.reason) {
    case Reason::moving:
      std::snprintf(buf, sizeof buf,
                    "joint %d, p1=%.3f Nm at %.3f s; integral of |dq| over s = %.3f deg >= e_v",
                    joint, e.p1, e.t_p1, e.int_v);
      break;
    case Reason::loaded:
      std::snprintf(
          buf, sizeof buf,
          "joint %d, p1=%.3f Nm at %.3f s; integral of |tau_ext| over s = %.3f Nm s >= e_f", joint,
          e.p1, e.t_p1, e.int_f);
      break;
    case Reason::too_early:
      std::snprintf(buf, sizeof buf,
                    "joint %d, p1=%.3f Nm at %.3f s, p2=%.3f Nm after t_v=%.3f s <= t1", joint,
                    e.p1, e.t_p1, e.p2, e.t_v);
      break;
    case Reason::second_peak_too_small:
      std::snprintf(buf, sizeof buf,
                    "joint %d, p1=%.3f Nm at %.3f s, best p2=%.3f Nm at t_v=%.3f s <= c2=%.3f Nm",
                    joint, e.p1, e.t_p1, e.p2, e.t_v, e.c2);
      break;
    case Reason::timeout:
    case Reason::none:
      std::snprintf(buf, sizeof buf, "joint %d, p1=%.3f Nm at %.3f s, no second peak within t2",
                    joint, e.p1, e.t_p1);
      break;
  }
  return head + buf;
}

}  // namespace dteach::recognizer
