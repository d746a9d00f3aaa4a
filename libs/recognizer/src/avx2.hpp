#pragma once
// Four-row AVX2 forms of the block path's per-row arithmetic (row.hpp, window.hpp), run only
// where the CPU has AVX2 (simd.hpp decides). Each lane does the operations the one-row forms do,
// in the same order, so the results are the same bit for bit: the target enables AVX2 alone, not
// FMA, and the recognizer compiles with -ffp-contract=off, so no a * b + c is contracted into one
// rounding (tests/recognizer/avx2_test.cpp compares the forms, block_test runs the block path
// both ways).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define DTEACH_HAVE_AVX2_KERNELS 1

#include "dteach/recognizer/recognizer.hpp"
#include "row.hpp"

namespace dteach::recognizer::detail {

/// Joints j and j + 1 of four rows `stride` values apart, from x: lane r of `lo` is row r's
/// joint j, of `hi` its joint j + 1. Two 16-byte loads per pair of rows and one unpack per
/// output, where loading the values one by one takes a load per value.
[[gnu::target("avx2"), gnu::always_inline]] inline void columns2(const double* x,
                                                                 std::size_t stride, __m256d& lo,
                                                                 __m256d& hi) noexcept {
  // Rows 0 and 2 in one register, rows 1 and 3 in the other: the unpacks then pair them up.
  const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(x)),
                                         _mm_loadu_pd(x + 2 * stride), 1);
  const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(x + stride)),
                                         _mm_loadu_pd(x + 3 * stride), 1);
  lo = _mm256_unpacklo_pd(a, b);
  hi = _mm256_unpackhi_pd(a, b);
}

/// square_sums() of four consecutive rows (dof values each, row r in lane r): each lane adds its
/// squares in joint order, as square_sums() does. Its sum starts at 0.0, this one at the first
/// square: 0.0 + x is x for every x but -0.0, which no square is.
template <typename Dof>
[[gnu::target("avx2"), gnu::always_inline]] inline void square_sums4(const double* dq,
                                                                     const double* f, Dof dof_value,
                                                                     __m256d& v2,
                                                                     __m256d& f2) noexcept {
  const std::size_t dof = dof_value;
  if (dof == 1) {
    const __m256d v = _mm256_set_pd(dq[3], dq[2], dq[1], dq[0]);
    const __m256d g = _mm256_set_pd(f[3], f[2], f[1], f[0]);
    v2 = _mm256_mul_pd(v, v);
    f2 = _mm256_mul_pd(g, g);
    return;
  }
  __m256d v0;
  __m256d v1;
  __m256d g0;
  __m256d g1;
  columns2(dq, dof, v0, v1);
  columns2(f, dof, g0, g1);
  v2 = _mm256_add_pd(_mm256_mul_pd(v0, v0), _mm256_mul_pd(v1, v1));
  f2 = _mm256_add_pd(_mm256_mul_pd(g0, g0), _mm256_mul_pd(g1, g1));
  std::size_t j = 2;
#pragma GCC unroll 8
  for (; j + 2 <= dof; j += 2) {
    columns2(dq + j, dof, v0, v1);
    columns2(f + j, dof, g0, g1);
    v2 = _mm256_add_pd(_mm256_add_pd(v2, _mm256_mul_pd(v0, v0)), _mm256_mul_pd(v1, v1));
    f2 = _mm256_add_pd(_mm256_add_pd(f2, _mm256_mul_pd(g0, g0)), _mm256_mul_pd(g1, g1));
  }
  if (j < dof) {
    // The last joint of an odd dof: the pair (dof - 2, dof - 1), whose upper half it is, stays
    // inside the row.
    columns2(dq + dof - 2, dof, v0, v1);
    columns2(f + dof - 2, dof, g0, g1);
    v2 = _mm256_add_pd(v2, _mm256_mul_pd(v1, v1));
    f2 = _mm256_add_pd(f2, _mm256_mul_pd(g1, g1));
  }
}

/// quantize_pd() on four lanes, without its early return: the quanta in `out` and a 4-bit mask
/// of the lanes under `packed_max` (NaN is not), whose quanta alone are valid. Branch-free, so
/// that both of a row's terms are rounded before the one test of both masks.
[[gnu::target("avx2"), gnu::always_inline]] inline int quantize4(__m256d x, double packed_max,
                                                                 __m256i& out) noexcept {
  const __m256d q = _mm256_mul_pd(x, _mm256_set1_pd(1.0 / kWindowQuantum));
  const int valid = _mm256_movemask_pd(_mm256_cmp_pd(q, _mm256_set1_pd(packed_max), _CMP_LT_OQ));
  const __m256d m = _mm256_set1_pd(0x1.0p52);
  const __m256d r = _mm256_sub_pd(_mm256_add_pd(q, m), m);
  const __m256d tie = _mm256_cmp_pd(_mm256_sub_pd(q, r), _mm256_set1_pd(0.5), _CMP_EQ_OQ);
  const __m256d up = _mm256_add_pd(r, _mm256_and_pd(tie, _mm256_set1_pd(1.0)));
  out = _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(up, m)), _mm256_castpd_si256(m));
  return valid;
}

/// The s-window terms (window_terms) of four consecutive rows t[0..3], row 0's interval from
/// t_before: sqrt(v2) * dt and sqrt(f2) * dt per lane, one rounding each as in the one-row form.
[[gnu::target("avx2"), gnu::always_inline]] inline void window_terms4(__m256d v2, __m256d f2,
                                                                      const double* t,
                                                                      double t_before, __m256d& cv,
                                                                      __m256d& cf) noexcept {
  const __m256d t4 = _mm256_loadu_pd(t);
  // (t_before, t0, t1, t2): t4 moved up one lane, t_before into lane 0.
  const __m256d prev = _mm256_blend_pd(_mm256_permute4x64_pd(t4, _MM_SHUFFLE(2, 1, 0, 0)),
                                       _mm256_set1_pd(t_before), 1);
  const __m256d dt = _mm256_sub_pd(t4, prev);
  cv = _mm256_mul_pd(_mm256_sqrt_pd(v2), dt);
  cf = _mm256_mul_pd(_mm256_sqrt_pd(f2), dt);
}

/// The sum of |x[q]| over n values in an order of its own, as abs_sum() (a bound: within
/// n * 2^-53 of the exact sum, relative).
[[gnu::target("avx2")]] inline double abs_sum4(const double* x, std::size_t n) noexcept {
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffff));
  __m256d a[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(),
                  _mm256_setzero_pd()};
  std::size_t q = 0;
  for (; q + 16 <= n; q += 16) {
#pragma GCC unroll 4
    for (std::size_t k = 0; k < 4; ++k)
      a[k] = _mm256_add_pd(a[k], _mm256_and_pd(_mm256_loadu_pd(x + q + 4 * k), abs_mask));
  }
  const __m256d t = _mm256_add_pd(_mm256_add_pd(a[0], a[1]), _mm256_add_pd(a[2], a[3]));
  const __m128d h = _mm_add_pd(_mm256_castpd256_pd128(t), _mm256_extractf128_pd(t, 1));
  double s = _mm_cvtsd_f64(h) + _mm_cvtsd_f64(_mm_unpackhi_pd(h, h));
  for (; q < n; ++q) s += std::fabs(x[q]);
  return s;
}

/// peak_row() four joints per register: the same answer, maxima, times and `over` (the same
/// comparisons, maxpd picks as advance()'s `>` does, divpd gives the same IEEE quotients, and
/// the leader is the lowest joint whose quotient equals the largest). `c1` holds kMaxJoints
/// values, +inf beyond dof (their lanes then compare as no joint over and divide to 0, below or
/// level with every real quotient, and a tie goes to the lower joint); rm and rmt hold
/// kMaxJoints values, and lanes beyond dof are written back unchanged. dq and f are read only
/// within the row's dof values (masked loads).
template <typename Dof>
[[gnu::target("avx2"), gnu::always_inline]] inline bool peak_row4(const double* dq, const double* f,
                                                                  const double* c1, double* rm,
                                                                  double* rmt, double t,
                                                                  Dof dof_value,
                                                                  bool& over) noexcept {
  const std::size_t dof = dof_value;
  constexpr std::size_t kGroups = kMaxJoints / 4;
  const std::size_t groups = (dof + 3) / 4;
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffff));
  const __m256d lim = _mm256_set1_pd(kFastLimit);
  const __m256d tv = _mm256_set1_pd(t);
  __m256d ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  __m256d ov = _mm256_setzero_pd();
  __m256d a[kGroups] = {};
  __m256d m[kGroups] = {};
  __m256d mt[kGroups] = {};
  __m256d q[kGroups] = {};
  __m256d best = _mm256_setzero_pd();
#pragma GCC unroll 4
  for (std::size_t g = 0; g < groups; ++g) {
    const std::size_t j = 4 * g;
    __m256d v;
    __m256d x;
    if (j + 4 <= dof) {
      v = _mm256_loadu_pd(dq + j);
      x = _mm256_loadu_pd(f + j);
    } else {
      // Lanes below dof - j: a lane's mask is its sign bit.
      const __m256i lane = _mm256_set_epi64x(3, 2, 1, 0);
      const __m256i mask =
          _mm256_cmpgt_epi64(_mm256_set1_epi64x(static_cast<long long>(dof - j)), lane);
      v = _mm256_maskload_pd(dq + j, mask);
      x = _mm256_maskload_pd(f + j, mask);
    }
    const __m256d c = _mm256_loadu_pd(c1 + j);
    a[g] = _mm256_and_pd(x, abs_mask);
    ok = _mm256_and_pd(ok, _mm256_and_pd(_mm256_cmp_pd(_mm256_and_pd(v, abs_mask), lim, _CMP_LE_OQ),
                                         _mm256_cmp_pd(a[g], lim, _CMP_LE_OQ)));
    ov = _mm256_or_pd(ov, _mm256_cmp_pd(a[g], c, _CMP_GT_OQ));
    const __m256d r = _mm256_loadu_pd(rm + j);
    const __m256d rises = _mm256_cmp_pd(a[g], r, _CMP_GT_OQ);
    m[g] = _mm256_blendv_pd(r, a[g], rises);
    mt[g] = _mm256_blendv_pd(_mm256_loadu_pd(rmt + j), tv, rises);
    q[g] = _mm256_div_pd(m[g], c);
    best = _mm256_max_pd(best, q[g]);
  }
  if (_mm256_movemask_pd(ok) != 0xf) return false;
  // Every value within kFastLimit: quotients are >= 0 and not NaN, so max is exact in any order.
  best = _mm256_max_pd(best, _mm256_permute2f128_pd(best, best, 1));
  best = _mm256_max_pd(best, _mm256_permute_pd(best, 0b0101));
  unsigned leaders = 0;
  unsigned below = 0;
#pragma GCC unroll 4
  for (std::size_t g = 0; g < groups; ++g) {
    leaders |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(q[g], best, _CMP_EQ_OQ)))
               << (4 * g);
    below |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(a[g], m[g], _CMP_LT_OQ)))
             << (4 * g);
  }
  const unsigned lead = static_cast<unsigned>(__builtin_ctz(leaders));
  if ((below >> lead) & 1u) return false;
#pragma GCC unroll 4
  for (std::size_t g = 0; g < groups; ++g) {
    _mm256_storeu_pd(rm + 4 * g, m[g]);
    _mm256_storeu_pd(rmt + 4 * g, mt[g]);
  }
  over = _mm256_movemask_pd(ov) != 0;
  return true;
}

/// peak_rows() with peak_row4(): the same rows taken, the same state after them.
template <typename Dof>
[[gnu::target("avx2")]] inline std::size_t peak_rows4(const double* T, const double* V,
                                                      const double* F, const double* c1, double* rm,
                                                      double* rmt, std::size_t i, std::size_t n,
                                                      double& tp, double& min_dt, double& t_over,
                                                      Dof dof_value) noexcept {
  const std::size_t dof = dof_value;
  for (; i < n; ++i) {
    const double t = T[i];
    bool over = false;
    if (!((std::fabs(t) <= 1.7976931348623157e308) & (t > tp)) ||
        !peak_row4(V + i * dof, F + i * dof, c1, rm, rmt, t, dof_value, over))
      break;
    if (over) t_over = t;
    min_dt = std::min(min_dt, t - tp);
    tp = t;
  }
  return i;
}

}  // namespace dteach::recognizer::detail
#endif
