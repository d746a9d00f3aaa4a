// Recognizer::step_block: step() over rows in memory at the memory bound. Why it is exact is in
// docs/recognizer.md, "Block path"; in short, a row that cannot change the phase changes only
// the counters, t_prev, t_last_over and the s-window (in the peak phases also a running
// maximum), and the window is read only when an idle
// row starts a candidate or a holdoff after a recognition waits for quiet, so the window's
// updates for such rows are replayed (the same evict/push sequence) just before those reads.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>

#include "avx2.hpp"
#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "row.hpp"
#include "simd.hpp"
#include "window.hpp"

namespace dteach::recognizer {

using detail::kFastLimit;
using detail::kTimeEps;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMax = std::numeric_limits<double>::max();
/// How far ahead of its row the scan asks for rows [rows]: three interleaved streams, restarted
/// after every candidate, leave the hardware prefetcher behind (bench_recognizer). Asking for
/// rows further ahead while a candidate computes (up to 2048 rows) measured slower, not faster.
constexpr std::size_t kAheadRows = 128;
}  // namespace

/// Rows [begin, ...) of the current block whose s-window updates are not applied yet.
struct Recognizer::Pending {
  bool active = false;
  std::size_t begin = 0;
  double t_prev = 0.0;  ///< State::t_prev before row `begin` [s]
  bool have_prev = false;
  std::size_t count = 0;  ///< window entries before row `begin`
  bool invalid = false;   ///< a row step() skipped is among them
  double min_dt = kInf;   ///< smallest interval between consecutive accepted rows [s]
};

template <typename Dof>
std::size_t Recognizer::scan(const Rows& rows, std::size_t i, Pending& pend,
                             Dof dof_value) noexcept {
  State& st = state_;
  if (st.phase == Phase::first_peak || st.phase == Phase::second_peak) {
    return scan_peak(rows, i, pend, dof_value);
  }
  const std::size_t n = rows.t.size();
  const std::size_t dof = dof_value;
  const double* T = rows.t.data();
  const double* V = rows.dq.data();
  const double* F = rows.tau_ext.data();
  const std::size_t first = i;
  double tp = st.have_prev ? st.t_prev : -kInf;
  double min_dt = pend.active ? pend.min_dt : kInf;
  double t_over = st.t_last_over;
  // A row step() surely accepts: finite increasing time and values whose squares cannot
  // overflow (`fl.within`).
  const auto accepted = [&](std::size_t r, const detail::RowFlags& fl) {
    return fl.within & (std::fabs(T[r]) <= kMax) & (T[r] > tp);
  };
  const auto flags = [&](std::size_t r) {
    return detail::row_flags(V + r * dof, F + r * dof, c1_.data(), dof);
  };
  const auto take = [&](std::size_t r) {
    min_dt = std::min(min_dt, T[r] - tp);
    tp = T[r];
  };
  // kScanRows rows at a time, one branch-free pass over their values: all under c1 (which also
  // rules out NaN), dq's squares summing finite (detail::all_within), time finite and
  // increasing; `also` adds the phase's test, on the chunk's last time only as those tests are
  // monotone in t.
  const std::size_t m = dof * kScanRows;
  static_assert(kScanRows == 8, "detail::times_increase8 tests a chunk's times");
  const auto chunks = [&](const auto& also) {
    for (; i + kScanRows <= n; i += kScanRows) {
#if defined(__GNUC__)
      // The chunk kAheadRows ahead: one request per cache line of each array (written out here:
      // as a member function the same requests left the idle scan at three quarters of the
      // bound).
      if (i + kAheadRows + kScanRows <= n) {
        const char* v = reinterpret_cast<const char*>(V + (i + kAheadRows) * dof);
        const char* f = reinterpret_cast<const char*>(F + (i + kAheadRows) * dof);
        for (std::size_t b = 0; b < m * sizeof(double); b += 64) {
          __builtin_prefetch(v + b);
          __builtin_prefetch(f + b);
        }
        __builtin_prefetch(T + i + kAheadRows);
      }
#endif
      if (!detail::all_within(V + i * dof, F + i * dof, scan_limit_.data(), m)) return;
      double dt = 0.0;
      if (!detail::times_increase8(T + i, tp, dt) || !also(i)) return;
      min_dt = std::min(min_dt, dt);
      tp = T[i + kScanRows - 1];
    }
  };
  // Chunks while they pass; the chunk that fails row by row (`row` false: stop there), then
  // chunks again: one row over c1 (a ringing tail in holdoff, another joint between the taps)
  // costs its chunk, not the rest of the phase.
  const auto run = [&](const auto& also, const auto& row) {
    for (;;) {
      chunks(also);
      for (const std::size_t stop = std::min(n, i + kScanRows); i < stop; ++i) {
        if (!row(i)) return;
      }
      if (i >= n) return;
    }
  };
  switch (st.phase) {
    case Phase::idle: {
      run([](std::size_t) { return true; },
          [&](std::size_t r) {
            const detail::RowFlags fl = flags(r);
            if (!accepted(r, fl) || fl.over) return false;
            take(r);
            return true;
          });
      break;
    }
    case Phase::wait_dip:
    case Phase::wait_second: {
      // Fast while the deadline is ahead and |f_k| has not crossed dip * c1_k (the same
      // expressions advance() evaluates).
      const auto k = static_cast<std::size_t>(st.cand.joint);
      const double level = params_.dip * c1_[k];
      const double t_p1 = st.cand.t_p1;
      const double deadline = params_.t2 - kTimeEps;
      const bool dip = st.phase == Phase::wait_dip;
      const auto row = [&](std::size_t r) {
        const detail::RowFlags fl = flags(r);
        if (!accepted(r, fl) || T[r] - t_p1 >= deadline) return false;
        const double a = std::fabs(F[r * dof + k]);
        if (dip ? a < level : a > level) return false;
        if (fl.over) t_over = T[r];
        take(r);
        return true;
      };
      if (dip) {
        // Decay mode: until t1 (and to the end of a rise) wait_dip watches for a too fast
        // second tap, which advance() does row by row. Tested once: the scan changes no
        // exc_max, and the time of accepted rows only grows.
        const bool watching = params_.c2_mode == C2Mode::decay && i < n &&
                              (st.exc_max > 0.0 || T[i] - t_p1 <= params_.t1 + kTimeEps);
        // wait_dip lasts while |f_k| stays at or above dip * c1_k, a few rows as a tap falls:
        // row by row.
        if (!watching) {
          while (i < n && row(i)) ++i;
        }
      } else if (!(c1_[k] > level)) {
        // No row over c1 (so t_last_over stays), none of |f_k| above dip * c1_k, deadline
        // ahead. With level >= c1_k (dip = 1, the default) the chunk's |f_k| <= c1_k already
        // says so.
        run([&](std::size_t c) { return !(T[c + kScanRows - 1] - t_p1 >= deadline); }, row);
      } else {
        run(
            [&](std::size_t c) {
              bool under = true;
              for (std::size_t r = 0; r < kScanRows; ++r)
                under &= !(std::fabs(F[(c + r) * dof + k]) > level);
              return under && !(T[c + kScanRows - 1] - t_p1 >= deadline);
            },
            row);
      }
      break;
    }
    case Phase::holdoff: {
      // Fast while a joint is over c1 or the last one was less than s ago.
      const double quiet_after = params_.s - kTimeEps;
      // No row over c1 and the last still less than s after the last one that was.
      run([&](std::size_t c) { return !(T[c + kScanRows - 1] - t_over >= quiet_after); },
          [&](std::size_t r) {
            const detail::RowFlags fl = flags(r);
            if (!accepted(r, fl)) return false;
            if (fl.over) {
              t_over = T[r];
            } else if (T[r] - t_over >= quiet_after) {
              return false;
            }
            take(r);
            return true;
          });
      break;
    }
    case Phase::first_peak:
    case Phase::second_peak:
      break;  // returned at the top: scan_peak
  }
  scanned(pend, first, i, tp, min_dt, t_over);
  return i;
}

void Recognizer::scanned(Pending& pend, std::size_t first, std::size_t end, double t_prev,
                         double min_dt, double t_last_over) noexcept {
  if (end == first) return;
  State& st = state_;
  if (!pend.active) pend = Pending{true, first, st.t_prev, st.have_prev, st.count, false, kInf};
  pend.min_dt = min_dt;
  st.samples += end - first;
  st.t_prev = t_prev;
  st.have_prev = true;
  st.t_last_over = t_last_over;
}

template <typename Dof>
[[gnu::noinline]] std::size_t Recognizer::scan_peak(const Rows& rows, std::size_t i, Pending& pend,
                                                    Dof dof_value) noexcept {
  // Apart from scan() so that the idle scan's loop keeps its registers (with these loops in
  // the same function GCC reloaded its constants in every chunk).
  State& st = state_;
  const std::size_t n = rows.t.size();
  const std::size_t dof = dof_value;
  const double* T = rows.t.data();
  const double* V = rows.dq.data();
  const double* F = rows.tau_ext.data();
  const std::size_t first = i;
  double tp = st.have_prev ? st.t_prev : -kInf;
  double min_dt = pend.active ? pend.min_dt : kInf;
  double t_over = st.t_last_over;
  if (st.phase == Phase::first_peak) {
    // Rows that only raise the running maxima, until the one that confirms the first peak
    // (detail::peak_row): that row, and a row step() would skip or check, go to step_impl.
    double* rm = st.run_max.data();
    double* rmt = st.run_max_t.data();
#if defined(DTEACH_HAVE_AVX2_KERNELS)
    if (detail::use_avx2()) {
      i = detail::peak_rows4(T, V, F, c1_.data(), rm, rmt, i, n, tp, min_dt, t_over, dof_value);
    } else
#endif
    {
      i = detail::peak_rows(T, V, F, c1_.data(), rm, rmt, i, n, tp, min_dt, t_over, dof_value);
    }
  } else {
    // second_peak: rows while |f_k| does not fall (a fall decides the peak) and t2 is ahead;
    // they raise exc_max, as advance() does, and nothing else.
    const auto k = static_cast<std::size_t>(st.cand.joint);
    const double t_p1 = st.cand.t_p1;
    const double deadline = params_.t2 - kTimeEps;
    for (; i < n; ++i) {
      const double t = T[i];
      const detail::RowFlags fl = detail::row_flags(V + i * dof, F + i * dof, c1_.data(), dof);
      if (!(fl.within & (std::fabs(t) <= kMax) & (t > tp)) || t - t_p1 >= deadline) break;
      const double a = std::fabs(F[i * dof + k]);
      if (a < st.exc_max) break;
      if (a > st.exc_max) {
        st.exc_max = a;
        st.exc_max_t = t;
      }
      if (fl.over) t_over = t;
      min_dt = std::min(min_dt, t - tp);
      tp = t;
    }
  }
  scanned(pend, first, i, tp, min_dt, t_over);
  return i;
}

bool Recognizer::merge_free(const Pending& pend) const noexcept {
  // While the pending rows are pushed, a window holds at most the entries it had plus those
  // starting within s + eps of the newest: at most (s + eps) / min_dt + 1 of them (a margin
  // covers rounding). Below capacity no push merges, so pushes and evictions commute with
  // skipping rows whose entries are evicted by the end anyway.
  return static_cast<double>(pend.count) +
             (params_.s + 2.0 * kTimeEps) / pend.min_dt * (1.0 + 1e-9) + 3.0 <
         static_cast<double>(state_.window.size());
}

bool Recognizer::surely_quiet(const Rows& rows, const Pending& pend,
                              std::size_t end) const noexcept {
  // R8's quiet test on the window row `end` would see, bounded from above instead of rebuilt:
  // each entry is at most 1 + ||dq|| dt / quantum <= 1 + ||dq||_1 max_dt / quantum (likewise
  // tau_ext), the entries from before the pending rows sum to at most st.sum_v. When the bound
  // is under the thresholds (with margins far above the rounding of these sums) quiet() is true;
  // otherwise undecided. Needs the exact set of surviving rows, so only without skipped rows or
  // merges.
  const State& st = state_;
  if (pend.invalid || st.capped != 0 || end <= pend.begin || !merge_free(pend)) return false;
  const auto dof = static_cast<std::size_t>(dof_);
  const double* T = rows.t.data();
  const double t_e = st.t_prev;  // the time row `end` evicts at: T[end - 1]
  const double span = params_.s + kTimeEps;
  const auto start = [&](std::size_t r) {
    return r == pend.begin ? pend.t_prev : T[r - 1];
  };
  // Rows [lo, end) have entries evict() keeps (the same comparison as evict()).
  // Times increase, so the evicted rows are a prefix: binary search (row r's entry starts at
  // T[r - 1], row pend.begin's at pend.t_prev and only if pend.have_prev).
  std::size_t lo = pend.have_prev ? pend.begin : pend.begin + 1;
  std::size_t hi = end;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (t_e - start(mid) > span) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  // Every pending row was accepted (no skipped row, see above): times are finite and
  // increasing, so the intervals' maximum needs no NaN care and takes any order.
  double max_dt = 0.0;
  std::size_t r = lo;
  if (r < end && r == pend.begin) {
    max_dt = T[r] - pend.t_prev;
    ++r;
  }
#if defined(__SSE2__)
  if (r + 2 <= end) {
    // Two intervals per instruction (the maximum of the same differences, exact in any order).
    __m128d m = _mm_set1_pd(max_dt);
    for (; r + 2 <= end; r += 2) {
      m = _mm_max_pd(m, _mm_sub_pd(_mm_loadu_pd(T + r), _mm_loadu_pd(T + r - 1)));
    }
    max_dt = std::max(_mm_cvtsd_f64(m), _mm_cvtsd_f64(_mm_unpackhi_pd(m, m)));
  }
#endif
  for (; r < end; ++r) max_dt = std::max(max_dt, T[r] - T[r - 1]);
  // Sums of |value| over the surviving rows, in any order (a bound).
  [[maybe_unused]] const bool avx2 = detail::use_avx2();
  const auto abs_sum = [&](const double* x) {
#if defined(DTEACH_HAVE_AVX2_KERNELS)
    if (avx2) return detail::abs_sum4(x + lo * dof, (end - lo) * dof);
#endif
    return detail::abs_sum(x + lo * dof, (end - lo) * dof);
  };
  constexpr double kMargin = 1.0 + 1e-6;  // rounding of sqrt, sums and products: < 1e-9
  const auto entries = static_cast<double>(end - lo);
  const double bound_v = static_cast<double>(st.sum_v) + entries +
                         abs_sum(rows.dq.data()) * max_dt * kMargin / kWindowQuantum;
  const double bound_f = static_cast<double>(st.sum_f) + entries +
                         abs_sum(rows.tau_ext.data()) * max_dt * kMargin / kWindowQuantum;
  // No entry can reach the cap (so none is counted in `capped`) and both sums are under their
  // thresholds; NaN or Inf anywhere fails these tests.
  const double cap = 0.5 * static_cast<double>(entry_limit_);
  return bound_v < cap && bound_f < cap && bound_v * kWindowQuantum * kMargin < e_v_rad_ &&
         bound_f * kWindowQuantum * kMargin < params_.e_f;
}

namespace {
/// The ring position and the sums append_rows keeps in registers, and push_window's no-merge
/// branch on them: the caller guarantees room for every entry.
struct Appender {
  WindowEntry* w;
  std::size_t at;  ///< one past the newest entry
  std::size_t cap;
  std::int64_t limit;
  double packed_max;
  std::int64_t sum_v;
  std::int64_t sum_f;
  std::size_t capped;
  void put(double t_begin, std::int64_t cv, std::int64_t cf) noexcept {
    w[at] = WindowEntry{t_begin, cv, cf};
    sum_v += cv;
    sum_f += cf;
    capped += static_cast<std::size_t>((cv >= limit) | (cf >= limit));
    if (++at == cap) at = 0;
  }
  /// One row's entry in the one-row form (quantize2 rounds as quantize does).
  void put_row(const double* dq, const double* f, std::size_t dof, double t, double tp) noexcept {
    double v2 = 0.0;
    double f2 = 0.0;
    detail::square_sums(dq, f, dof, v2, f2);
    double cv_real = 0.0;
    double cf_real = 0.0;
    detail::window_terms(v2, f2, t - tp, cv_real, cf_real);
    std::int64_t cv = 0;
    std::int64_t cf = 0;
    detail::quantize2(cv_real, cf_real, limit, packed_max, cv, cf);
    put(tp, cv, cf);
  }
};

#if defined(DTEACH_HAVE_AVX2_KERNELS)
/// Rows [r, end) four at a time with the AVX2 kernels, while four are left; returns the first
/// row not appended, `tp` its interval's start. A group beyond the packed rounding's range or
/// straddling the ring's end goes row by row.
template <typename Dof>
[[gnu::target("avx2")]] std::size_t append_rows4(Appender& app, const double* T, const double* V,
                                                 const double* F, std::size_t r, std::size_t end,
                                                 double& tp, Dof dof_value) noexcept {
  const std::size_t dof = dof_value;
  Appender a = app;
  double t_before = tp;  // a local: stores into the window cannot alias it
  // Lanes (sum_v, sum_f, sum_v, sum_f): the stores' unpacked pairs added up, one register.
  __m256i packed = _mm256_setzero_si256();
  for (; r + 4 <= end; r += 4) {
    __m256d v2;
    __m256d f2;
    detail::square_sums4(V + r * dof, F + r * dof, dof_value, v2, f2);
    __m256d cv_real;
    __m256d cf_real;
    detail::window_terms4(v2, f2, T + r, t_before, cv_real, cf_real);
    __m256i qv;
    __m256i qf;
    const int valid =
        detail::quantize4(cv_real, a.packed_max, qv) & detail::quantize4(cf_real, a.packed_max, qf);
    if (valid == 0xf && a.at + 4 <= a.cap) {
      // Quanta under packed_max stay under the cap (`capped` keeps its count): each entry's
      // (cv, cf) in one 16-byte store, the sums added packed (integers: any order is exact).
      WindowEntry* w = a.w + a.at;
      w[0].t = t_before;
      w[1].t = T[r];
      w[2].t = T[r + 1];
      w[3].t = T[r + 2];
      const __m256i lo = _mm256_unpacklo_epi64(qv, qf);  // (cv, cf) of rows 0 and 2
      const __m256i hi = _mm256_unpackhi_epi64(qv, qf);  // rows 1 and 3
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[0].cv), _mm256_castsi256_si128(lo));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[1].cv), _mm256_castsi256_si128(hi));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[2].cv), _mm256_extracti128_si256(lo, 1));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[3].cv), _mm256_extracti128_si256(hi, 1));
      packed = _mm256_add_epi64(packed, _mm256_add_epi64(lo, hi));
      if ((a.at += 4) == a.cap) a.at = 0;
    } else {
      for (std::size_t k = r; k < r + 4; ++k) {
        a.put_row(V + k * dof, F + k * dof, dof, T[k], t_before);
        t_before = T[k];
      }
    }
    t_before = T[r + 3];
  }
  const __m128i sums =
      _mm_add_epi64(_mm256_castsi256_si128(packed), _mm256_extracti128_si256(packed, 1));
  a.sum_v += _mm_cvtsi128_si64(sums);
  a.sum_f += _mm_cvtsi128_si64(_mm_unpackhi_epi64(sums, sums));
  app = a;
  tp = t_before;
  return r;
}
#endif
}  // namespace

template <typename Dof>
void Recognizer::append_rows(const Rows& rows, std::size_t r, std::size_t end, double tp,
                             Dof dof_value) noexcept {
  // push_window's no-merge branch for rows [r, end) with the ring position and the sums in
  // registers: the caller guarantees room for every entry.
  State& st = state_;
  const std::size_t dof = dof_value;
  const double* T = rows.t.data();
  const double* V = rows.dq.data();
  const double* F = rows.tau_ext.data();
  Appender a{st.window.data(), st.head + st.count, window_cap_, entry_limit_,
             packed_max_,      st.sum_v,           st.sum_f,    st.capped};
  if (a.at >= a.cap) a.at -= a.cap;
  st.count += end - r;
#if defined(DTEACH_HAVE_AVX2_KERNELS)
  if (detail::use_avx2()) r = append_rows4(a, T, V, F, r, end, tp, dof_value);
#endif
#if defined(__SSE2__) && defined(__x86_64__)
  static_assert(offsetof(WindowEntry, cf) == offsetof(WindowEntry, cv) + sizeof(std::int64_t),
                "the packed stores write cv and cf together");
  __m128i packed_v = _mm_setzero_si128();
  __m128i packed_f = _mm_setzero_si128();
  // Two rows at a time, one per lane: the same operations in the same order as the one-row form
  // (square_sums2, a packed sqrt and product, quantize_pd), so the same entries.
  for (; r + 2 <= end; r += 2) {
    __m128d v2;
    __m128d f2;
    detail::square_sums2(V + r * dof, V + (r + 1) * dof, F + r * dof, F + (r + 1) * dof, dof, v2,
                         f2);
    const __m128d dt = _mm_sub_pd(_mm_loadu_pd(T + r), _mm_set_pd(T[r], tp));
    const __m128d cv_real = _mm_mul_pd(_mm_sqrt_pd(v2), dt);
    const __m128d cf_real = _mm_mul_pd(_mm_sqrt_pd(f2), dt);
    if (__m128i qv, qf; detail::quantize_pd(cv_real, a.packed_max, qv) &&
                        detail::quantize_pd(cf_real, a.packed_max, qf) && a.at + 2 <= a.cap) {
      WindowEntry* w = a.w + a.at;
      w[0].t = tp;
      w[1].t = T[r];
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[0].cv), _mm_unpacklo_epi64(qv, qf));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(&w[1].cv), _mm_unpackhi_epi64(qv, qf));
      packed_v = _mm_add_epi64(packed_v, qv);
      packed_f = _mm_add_epi64(packed_f, qf);
      if ((a.at += 2) == a.cap) a.at = 0;
    } else {
      // Beyond the packed range, or the pair straddles the ring's end: entry by entry.
      a.put_row(V + r * dof, F + r * dof, dof, T[r], tp);
      a.put_row(V + (r + 1) * dof, F + (r + 1) * dof, dof, T[r + 1], T[r]);
    }
    tp = T[r + 1];
  }
  a.sum_v += detail::lane_sum(packed_v);
  a.sum_f += detail::lane_sum(packed_f);
#endif
  for (; r < end; ++r) {
    a.put_row(V + r * dof, F + r * dof, dof, T[r], tp);
    tp = T[r];
  }
  st.sum_v = a.sum_v;
  st.sum_f = a.sum_f;
  st.capped = a.capped;
}

template <typename Dof>
void Recognizer::rebuild_window(const Rows& rows, const Pending& pend, std::size_t end,
                                Dof dof_value) noexcept {
  State& st = state_;
  const std::size_t dof = dof_value;
  const double* T = rows.t.data();
  const double* V = rows.dq.data();
  const double* F = rows.tau_ext.data();
  std::size_t r = pend.begin;
  double tp = pend.t_prev;
  bool hp = pend.have_prev;
  if (!pend.invalid && end - pend.begin >= 2 && merge_free(pend)) {
    // Every pending row was accepted, so row j's entry starts at T[j - 1]. The last row evicts
    // at t_e = T[end - 2]; an entry older than s + eps then is gone whatever came between, so
    // replay from the oldest row whose entry survives.
    const double t_e = T[end - 2];
    const double span = params_.s + kTimeEps;
    // Times increase, so the evicted rows are a prefix: binary search for the first survivor k
    // (row k + 1's entry starts at T[k]); j = k + 1 is the oldest row replayed.
    std::size_t lo = pend.begin;
    std::size_t hi = end - 2;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (t_e - T[mid] > span) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    const std::size_t j = lo + 1;
    if (j > pend.begin + 1) {
      r = j;
      tp = T[j - 1];
      hp = true;
      // Row pend.begin + 1's entry (from T[pend.begin]) is evicted at t_e, and every entry the
      // window holds started at or before pend.t_prev < T[pend.begin]: all of them go too
      // (t_e - t only grows as t falls, rounding included). Emptying the ring is that eviction
      // without walking it (the walk was a sixth of a candidate's cost).
      st.head = 0;
      st.count = 0;
      st.sum_v = 0;
      st.sum_f = 0;
      st.capped = 0;
    }
    // No push merges and every row is accepted: append the entries, then evict once at t_e.
    // Evicting earlier removes a prefix of the same sorted entries, so the result is the same.
    if (hp && st.count + (end - r) < window_cap_) {
      append_rows(rows, r, end, tp, dof_value);
      st.t_prev = t_e;
      evict();
      st.t_prev = T[end - 1];
      st.have_prev = true;
      return;
    }
  }
  // The evict/push sequence of step_impl<true>, with its acceptance tests.
  st.t_prev = tp;
  st.have_prev = hp;
  for (; r < end; ++r) {
    const double t = T[r];
    if (!std::isfinite(t) || (st.have_prev && !(t > st.t_prev))) continue;
    double v2 = 0.0;
    double f2 = 0.0;
    detail::square_sums(V + r * dof, F + r * dof, dof, v2, f2);
    if (!std::isfinite(v2) || !std::isfinite(f2)) continue;
    if (st.have_prev) {
      evict();
      const double dt = t - st.t_prev;
      double cv = 0.0;
      double cf = 0.0;
      detail::window_terms(v2, f2, dt, cv, cf);
      push_window(st.t_prev, cv, cf);
    }
    st.t_prev = t;
    st.have_prev = true;
  }
}

void Recognizer::step_block(const Rows& rows, std::vector<Event>& events) {
  const std::size_t n = rows.t.size();
  const auto dof = static_cast<std::size_t>(dof_);
  if (rows.dq.size() < n * dof || rows.tau_ext.size() < n * dof) {
    throw ConfigError("recognizer step_block: " + std::to_string(n) + " rows of " +
                      std::to_string(dof) + " joints need " + std::to_string(n * dof) +
                      " dq and tau_ext values, got " + std::to_string(rows.dq.size()) + " and " +
                      std::to_string(rows.tau_ext.size()));
  }
  with_dof([&](auto d) { step_rows(rows, events, d); });
}

template <typename Dof>
void Recognizer::step_rows(const Rows& rows, std::vector<Event>& events, Dof dof_value) {
  State& st = state_;
  const std::size_t n = rows.t.size();
  const std::size_t dof = dof_value;
  const double* T = rows.t.data();
  Pending pend;
  for (std::size_t i = scan(rows, 0, pend, dof_value); i < n;
       i = scan(rows, i + 1, pend, dof_value)) {
    const double* v = rows.dq.data() + i * dof;
    const double* f = rows.tau_ext.data() + i * dof;
    const Event* e = nullptr;
    // Rows that read the window: an idle row (it may start a candidate) and a holdoff row after a
    // recognition, unless the window is surely quiet without rebuilding it.
    bool proven = false;
    const bool reads =
        st.phase == Phase::idle || (st.phase == Phase::holdoff && st.holdoff_needs_quiet &&
                                    !(pend.active && (proven = surely_quiet(rows, pend, i))));
    if (reads) {
      // This row may read the window: bring it up to date first.
      if (pend.active) rebuild_window(rows, pend, i, dof_value);
      pend.active = false;
      e = step_impl<true>(T[i], v, f, dof_value);
    } else {
      if (!pend.active) pend = Pending{true, i, st.t_prev, st.have_prev, st.count, false, kInf};
      const double tp = st.t_prev;
      const bool hp = st.have_prev;
      const auto skipped = st.skipped;
      quiet_proven_ = proven;
      e = step_impl<false>(T[i], v, f, dof_value);
      quiet_proven_ = false;
      if (st.skipped != skipped) {
        pend.invalid = true;
      } else if (hp) {
        pend.min_dt = std::min(pend.min_dt, T[i] - tp);
      }
    }
    if (e != nullptr) events.push_back(*e);
  }
  if (pend.active) rebuild_window(rows, pend, n, dof_value);
}

}  // namespace dteach::recognizer
