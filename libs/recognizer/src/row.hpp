#pragma once
// Per-row arithmetic shared by step() and the block path, so both round identically.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "dteach/core/types.hpp"
#include "dteach/recognizer/recognizer.hpp"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dteach::recognizer::detail {

/// recognizer.hpp's kTimeSlack [s], by its short name here.
inline constexpr double kTimeEps = kTimeSlack;

/// A row with any |value| above this [rad/s or Nm] goes through step(): squares of up to
/// kMaxJoints such values sum far below DBL_MAX, so such a row's sums are surely finite.
inline constexpr double kFastLimit = 1e150;

/// ||dq||^2 and ||tau_ext||^2 accumulated in joint order, as step() does.
inline void square_sums(const double* dq, const double* f, std::size_t dof, double& v2,
                        double& f2) noexcept {
  v2 = 0.0;
  f2 = 0.0;
  for (std::size_t i = 0; i < dof; ++i) {
    v2 += dq[i] * dq[i];
    f2 += f[i] * f[i];
  }
}

#if defined(__SSE2__)
/// square_sums() of two rows at once, row a in lane 0 and row b in lane 1: each lane adds its
/// squares in joint order from 0, as square_sums() does, so the sums are the same bit for bit.
inline void square_sums2(const double* dq_a, const double* dq_b, const double* f_a,
                         const double* f_b, std::size_t dof, __m128d& v2, __m128d& f2) noexcept {
  v2 = _mm_setzero_pd();
  f2 = _mm_setzero_pd();
#pragma GCC unroll 16
  for (std::size_t i = 0; i < dof; ++i) {
    const __m128d v = _mm_loadh_pd(_mm_load_sd(dq_a + i), dq_b + i);
    const __m128d f = _mm_loadh_pd(_mm_load_sd(f_a + i), f_b + i);
    v2 = _mm_add_pd(v2, _mm_mul_pd(v, v));
    f2 = _mm_add_pd(f2, _mm_mul_pd(f, f));
  }
}
#endif

#if defined(__SSE2__)
/// Both lanes' sign bits clear, the rest set: x & abs_mask_pd() is |x|, NaN and Inf kept.
[[gnu::always_inline]] inline __m128d abs_mask_pd() noexcept {
  return _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffff));
}
#endif

#if defined(__SSE2__) && defined(__x86_64__)
/// The sum of both int64 lanes.
[[gnu::always_inline]] inline std::int64_t lane_sum(__m128i x) noexcept {
  return _mm_cvtsi128_si64(x) + _mm_cvtsi128_si64(_mm_unpackhi_epi64(x, x));
}
#endif

#if defined(__SSE2__)
inline constexpr bool kSse2 = true;
#else
inline constexpr bool kSse2 = false;
#endif

/// The s-window terms of one interval: sqrt(v2) * dt and sqrt(f2) * dt, v2 and f2 finite and
/// >= 0. Both roots in one packed instruction (half the square-root throughput of two scalar
/// ones, no errno check); IEEE rounds sqrt and * the same in either form, so kSimd only changes
/// the speed (tests/recognizer/row_test.cpp compares them).
template <bool kSimd = kSse2>
inline void window_terms(double v2, double f2, double dt, double& cv, double& cf) noexcept {
#if defined(__SSE2__)
  if constexpr (kSimd) {
    const __m128d r = _mm_mul_pd(_mm_sqrt_pd(_mm_set_pd(f2, v2)), _mm_set1_pd(dt));
    cv = _mm_cvtsd_f64(r);
    cf = _mm_cvtsd_f64(_mm_unpackhi_pd(r, r));
    return;
  }
#endif
  cv = std::sqrt(v2) * dt;
  cf = std::sqrt(f2) * dt;
}

/// The block scan's time test of 8 rows: every t[r] finite (|t| <= DBL_MAX) and increasing from
/// `t_before` on. True with the smallest interval (t[0] - t_before included) in `min_dt` [s];
/// false otherwise (min_dt then unspecified). Both forms give the same answer and, when true,
/// the same min_dt (the minimum of the same differences; row_test.cpp).
template <bool kSimd = kSse2>
[[gnu::always_inline]] inline bool times_increase8(const double* t, double t_before,
                                                   double& min_dt) noexcept {
  constexpr double kMax = 1.7976931348623157e308;
#if defined(__SSE2__)
  if constexpr (kSimd) {
    const __m128d abs_mask = abs_mask_pd();
    const __m128d t0 = _mm_loadu_pd(t);
    const __m128d t2 = _mm_loadu_pd(t + 2);
    const __m128d t4 = _mm_loadu_pd(t + 4);
    const __m128d t6 = _mm_loadu_pd(t + 6);
    // (t0 - t_before, t1 - t0), (t2 - t1, t3 - t2), ...
    const __m128d d0 = _mm_sub_pd(t0, _mm_set_pd(t[0], t_before));
    const __m128d d1 = _mm_sub_pd(t2, _mm_loadu_pd(t + 1));
    const __m128d d2 = _mm_sub_pd(t4, _mm_loadu_pd(t + 3));
    const __m128d d3 = _mm_sub_pd(t6, _mm_loadu_pd(t + 5));
    const __m128d lim = _mm_set1_pd(kMax);
    const __m128d finite =
        _mm_and_pd(_mm_and_pd(_mm_cmple_pd(_mm_and_pd(t0, abs_mask), lim),
                              _mm_cmple_pd(_mm_and_pd(t2, abs_mask), lim)),
                   _mm_and_pd(_mm_cmple_pd(_mm_and_pd(t4, abs_mask), lim),
                              _mm_cmple_pd(_mm_and_pd(t6, abs_mask), lim)));
    // With every time finite no difference is NaN, so minpd is the exact minimum.
    const __m128d m = _mm_min_pd(_mm_min_pd(d0, d1), _mm_min_pd(d2, d3));
    const __m128d m1 = _mm_min_sd(m, _mm_unpackhi_pd(m, m));
    min_dt = _mm_cvtsd_f64(m1);
    return (_mm_movemask_pd(finite) == 3) & (min_dt > 0.0);
  }
#endif
  double dt = t[0] - t_before;
  bool ok = std::fabs(t[0]) <= kMax;
  for (std::size_t r = 1; r < 8; ++r) {
    dt = std::min(dt, t[r] - t[r - 1]);
    ok &= std::fabs(t[r]) <= kMax;
  }
  min_dt = dt;
  return ok && dt > 0.0;
}

/// One row's tests for the block scan's row-by-row loops.
struct RowFlags {
  bool within = false;  ///< every |dq_i| and |f_i| <= kFastLimit (false on NaN)
  bool over = false;    ///< some |f_i| > c1_i
};

/// RowFlags of one row of dof values each of dq and f against c1 (dof values); with `af`, also
/// af[i] = |f_i| (dof values). Two joints per instruction in the SSE2 form, both forms give the
/// same flags (row_test.cpp).
template <bool kSimd = kSse2>
[[gnu::always_inline]] inline RowFlags row_flags(const double* dq, const double* f,
                                                 const double* c1, std::size_t dof,
                                                 double* af = nullptr) noexcept {
#if defined(__SSE2__)
  if constexpr (kSimd) {
    const __m128d abs_mask = abs_mask_pd();
    const __m128d lim = _mm_set1_pd(kFastLimit);
    __m128d ok = _mm_castsi128_pd(_mm_set1_epi64x(-1));
    __m128d over = _mm_setzero_pd();
    const auto test = [&](__m128d v, __m128d a, __m128d c) {
      v = _mm_and_pd(v, abs_mask);
      a = _mm_and_pd(a, abs_mask);
      ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmple_pd(v, lim), _mm_cmple_pd(a, lim)));
      over = _mm_or_pd(over, _mm_cmpgt_pd(a, c));
      return a;
    };
    std::size_t j = 0;
    for (; j + 2 <= dof; j += 2) {
      const __m128d a = test(_mm_loadu_pd(dq + j), _mm_loadu_pd(f + j), _mm_loadu_pd(c1 + j));
      if (af != nullptr) _mm_storeu_pd(af + j, a);
    }
    // The last joint of an odd dof in the low lane; the high lane holds zeros, which pass.
    if (j < dof) {
      const __m128d a = test(_mm_load_sd(dq + j), _mm_load_sd(f + j), _mm_load_sd(c1 + j));
      if (af != nullptr) _mm_store_sd(af + j, a);
    }
    return {_mm_movemask_pd(ok) == 3, _mm_movemask_pd(over) != 0};
  }
#endif
  RowFlags r{true, false};
  for (std::size_t j = 0; j < dof; ++j) {
    const double a = std::fabs(f[j]);
    if (af != nullptr) af[j] = a;
    r.within &= (std::fabs(dq[j]) <= kFastLimit) & (a <= kFastLimit);
    r.over |= a > c1[j];
  }
  return r;
}

/// The sum of |x[q]| over n values, in an order of its own (a bound, not a value step() forms):
/// within n * 2^-53 of the exact sum, relative (row_test.cpp). Eight sums at once in the SSE2
/// form, where GCC leaves the loop scalar.
template <bool kSimd = kSse2>
inline double abs_sum(const double* x, std::size_t n) noexcept {
  std::size_t q = 0;
  double s = 0.0;
#if defined(__SSE2__)
  if constexpr (kSimd) {
    const __m128d abs_mask = abs_mask_pd();
    __m128d a[4] = {_mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd()};
    for (; q + 8 <= n; q += 8) {
      for (std::size_t k = 0; k < 4; ++k)
        a[k] = _mm_add_pd(a[k], _mm_and_pd(_mm_loadu_pd(x + q + 2 * k), abs_mask));
    }
    const __m128d t = _mm_add_pd(_mm_add_pd(a[0], a[1]), _mm_add_pd(a[2], a[3]));
    s = _mm_cvtsd_f64(t) + _mm_cvtsd_f64(_mm_unpackhi_pd(t, t));
  }
#endif
  for (; q < n; ++q) s += std::fabs(x[q]);
  return s;
}

/// Largest sum of squared dq over a chunk that all_within() accepts: every square in it, and so
/// every row's ||dq||^2 (at most kMaxJoints squares), is then finite [(rad/s)^2].
inline constexpr double kFastSquares = 1e300;

/// The idle scan's test of kScanRows rows at once, m values each of dq and f (m a multiple of 8):
/// every |f[q]| <= limit[q] and the squares of dq sum below kFastSquares; false on NaN or Inf.
/// Branch-free; `limit` 16-byte aligned. The SSE2 form uses 7 instructions per two columns where
/// the auto-vectorizer leaves this NaN-aware all-of reduction scalar, and four sums so that the
/// adds' latency stays under the time the values take to arrive from memory; both forms give the
/// same answer except when a chunk's squares sum within rounding of kFastSquares (a bound with
/// margin either way: a row then simply goes through step()). Always inlined: as a call, the
/// scan spent a third of its time on it. (A four-wide AVX2 build of the scan, with GCC's
/// target_clones, halved the instructions per idle row but read memory slower: bench_recognizer's
/// idle scan at 50-90 % of the bound against 90-100 % for this form.)
template <bool kSimd = kSse2>
[[gnu::always_inline]] inline bool all_within(const double* dq, const double* f, const double* limit,
                                              std::size_t m) noexcept {
#if defined(__SSE2__)
  if constexpr (kSimd) {
    const __m128d abs_mask = abs_mask_pd();
    __m128d ok0 = _mm_castsi128_pd(_mm_set1_epi64x(-1));
    __m128d ok1 = ok0;
    __m128d s[4] = {_mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd()};
    for (std::size_t q = 0; q + 8 <= m; q += 8) {
      for (std::size_t k = 0; k < 4; ++k) {
        const __m128d a = _mm_loadu_pd(dq + q + 2 * k);
        s[k] = _mm_add_pd(s[k], _mm_mul_pd(a, a));
      }
      const __m128d b0 = _mm_and_pd(_mm_loadu_pd(f + q), abs_mask);
      const __m128d b1 = _mm_and_pd(_mm_loadu_pd(f + q + 2), abs_mask);
      const __m128d b2 = _mm_and_pd(_mm_loadu_pd(f + q + 4), abs_mask);
      const __m128d b3 = _mm_and_pd(_mm_loadu_pd(f + q + 6), abs_mask);
      ok0 = _mm_and_pd(ok0, _mm_and_pd(_mm_cmple_pd(b0, _mm_load_pd(limit + q)),
                                       _mm_cmple_pd(b1, _mm_load_pd(limit + q + 2))));
      ok1 = _mm_and_pd(ok1, _mm_and_pd(_mm_cmple_pd(b2, _mm_load_pd(limit + q + 4)),
                                       _mm_cmple_pd(b3, _mm_load_pd(limit + q + 6))));
    }
    const __m128d sum = _mm_add_pd(_mm_add_pd(s[0], s[1]), _mm_add_pd(s[2], s[3]));
    const __m128d ok =
        _mm_and_pd(_mm_and_pd(ok0, ok1), _mm_cmplt_pd(sum, _mm_set1_pd(kFastSquares)));
    return _mm_movemask_pd(ok) == 3;
  }
#endif
  bool ok = true;
  double s = 0.0;
  for (std::size_t q = 0; q < m; ++q) {
    s += dq[q] * dq[q];
    ok &= std::fabs(f[q]) <= limit[q];
  }
  return ok & (s < kFastSquares);
}

/// first_peak's work on one row (advance() with row_flags() before it), tentatively: with the
/// row's |f_i| the running maxima rm (times rmt) would rise to max(rm_i, |f_i|), and the
/// leader is the joint of the largest max_i / c1_i (ties: the lowest). When every value is
/// within kFastLimit and the leader's |f| is not below its maximum (no peak confirmed), rm and
/// rmt take this row, `over` says whether some |f_i| > c1_i, and the answer is true; otherwise
/// nothing is written and the row is left to step() (false). The same comparisons and IEEE
/// quotients as advance(), so the same maxima, times and leader.
template <typename Dof>
[[gnu::always_inline]] inline bool peak_row(const double* dq, const double* f, const double* c1,
                                            double* rm, double* rmt, double t, Dof dof_value,
                                            bool& over) noexcept {
  const std::size_t dof = dof_value;
  double af[kMaxJoints];
  const RowFlags fl = row_flags(dq, f, c1, dof, af);
  if (!fl.within) return false;
  std::size_t lead = 0;
  double best = 0.0;
  for (std::size_t u = 0; u < dof; ++u) {
    const double r = (af[u] > rm[u] ? af[u] : rm[u]) / c1[u];
    if (u == 0 || r > best) {
      best = r;
      lead = u;
    }
  }
  if (af[lead] < (af[lead] > rm[lead] ? af[lead] : rm[lead])) return false;
  for (std::size_t u = 0; u < dof; ++u) {
    if (af[u] > rm[u]) {
      rm[u] = af[u];
      rmt[u] = t;
    }
  }
  over = fl.over;
  return true;
}

/// first_peak's rows [i, n) through peak_row() while it takes them and their times are finite and
/// increasing from tp (rows the block scan's `accepted` test passes): returns the first row not
/// taken, with tp, min_dt (smallest interval) and t_over (last row over c1) following the rows
/// taken, as the scan's `take` does.
template <typename Dof>
inline std::size_t peak_rows(const double* T, const double* V, const double* F, const double* c1,
                             double* rm, double* rmt, std::size_t i, std::size_t n, double& tp,
                             double& min_dt, double& t_over, Dof dof_value) noexcept {
  const std::size_t dof = dof_value;
  for (; i < n; ++i) {
    const double t = T[i];
    bool over = false;
    if (!((std::fabs(t) <= 1.7976931348623157e308) & (t > tp)) ||
        !peak_row(V + i * dof, F + i * dof, c1, rm, rmt, t, dof_value, over))
      break;
    if (over) t_over = t;
    min_dt = std::min(min_dt, t - tp);
    tp = t;
  }
  return i;
}

}  // namespace dteach::recognizer::detail
