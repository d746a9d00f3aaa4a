#pragma once
// The s-window's push and evict, inline in step() and in the block path's rebuild.
#include <algorithm>
#include <cstdint>

#include "dteach/recognizer/recognizer.hpp"
#include "row.hpp"

namespace dteach::recognizer {

namespace detail {
/// x [rad or Nm s] in units of kWindowQuantum, at most `limit`: x >= 0 (a norm times dt > 0).
/// Rounds half away from zero, as llround, without the libm call: the truncation is exact below
/// 2^63 and so is q - trunc(q). Branch-free: the fraction is noise, a branch on it mispredicts.
inline std::int64_t quantize(double x, std::int64_t limit) noexcept {
  const double q = x / kWindowQuantum;
  if (!(q < static_cast<double>(limit))) return limit;
  const auto i = static_cast<std::int64_t>(q);
  return i + static_cast<std::int64_t>(q - static_cast<double>(i) >= 0.5);
}

/// Largest x / kWindowQuantum that quantize2's packed form takes: below 2^52 its rounding is
/// exact, and an entry rounded from below limit - 2 cannot reach the cap.
inline double packed_quanta_max(std::int64_t limit) noexcept {
  return std::min(0x1.0p52, static_cast<double>(limit) - 2.0);
}

#if defined(__SSE2__) && defined(__x86_64__)
/// The packed rounding of quantize2 on two lanes of x [rad or Nm s]: true with both quanta in
/// `out` when both are under `packed_max`; false (out unset) otherwise, NaN included.
inline bool quantize_pd(__m128d x, double packed_max, __m128i& out) noexcept {
  // x / 2^-40 and x * 2^40 are the same exact scaling.
  const __m128d q = _mm_mul_pd(x, _mm_set1_pd(1.0 / kWindowQuantum));
  if (_mm_movemask_pd(_mm_cmplt_pd(q, _mm_set1_pd(packed_max))) != 3) return false;
  const __m128d m = _mm_set1_pd(0x1.0p52);
  const __m128d r = _mm_sub_pd(_mm_add_pd(q, m), m);
  const __m128d tie = _mm_cmpeq_pd(_mm_sub_pd(q, r), _mm_set1_pd(0.5));
  const __m128d up = _mm_add_pd(r, _mm_and_pd(tie, _mm_set1_pd(1.0)));
  out = _mm_sub_epi64(_mm_castpd_si128(_mm_add_pd(up, m)), _mm_castpd_si128(m));
  return true;
}
#endif

/// quantize() of x and y at once. The SSE2 form rounds both lanes with the 2^52 trick (round to
/// nearest even, then ties moved up: half away from zero, as llround) and converts them by their
/// bits: a third of the instructions and no int/double round trips. It needs the default
/// round-to-nearest mode and quanta below `packed_max` (packed_quanta_max(limit)); otherwise,
/// NaN included, both go through quantize(). tests/recognizer/row_test.cpp compares the forms.
template <bool kSimd = kSse2>
inline void quantize2(double x, double y, std::int64_t limit, double packed_max, std::int64_t& qx,
                      std::int64_t& qy) noexcept {
#if defined(__SSE2__) && defined(__x86_64__)
  if constexpr (kSimd) {
    if (__m128i bits; quantize_pd(_mm_set_pd(y, x), packed_max, bits)) {
      qx = _mm_cvtsi128_si64(bits);
      qy = _mm_cvtsi128_si64(_mm_unpackhi_epi64(bits, bits));
      return;
    }
  }
#else
  (void)packed_max;
#endif
  qx = quantize(x, limit);
  qy = quantize(y, limit);
}
}  // namespace detail

// R2: the window holds the intervals (t_begin, t] of the samples before the current one whose
// start lies within s of the newest; integrals are rectangle sums |x_j| (t_j - t_{j-1}).
inline void Recognizer::push_window(double t_begin, double cv_real, double cf_real) noexcept {
  State& st = state_;
  // Every entry stays within entry_limit_, so no sum of a window's entries can overflow.
  const std::int64_t limit = entry_limit_;
  // Scalar here: in step() the packed form's longer dependency chain measured slower (the
  // block path's replay, with many entries in flight, uses quantize2).
  const std::int64_t cv = detail::quantize(cv_real, limit);
  const std::int64_t cf = detail::quantize(cf_real, limit);
  const std::size_t cap = window_cap_;
  std::size_t at = st.head + st.count;  // one past the newest entry, unwrapped
  if (at >= cap) at -= cap;
  if (st.count == cap) {
    // Faster than the hint: merge into the newest entry so the integral stays exact; only the
    // eviction granularity coarsens. Both terms are <= limit <= INT64_MAX / 2: no overflow.
    WindowEntry& last = st.window[at == 0 ? cap - 1 : at - 1];
    const bool was_capped = is_capped(last);
    const std::int64_t v = std::min(last.cv + cv, limit);
    const std::int64_t f = std::min(last.cf + cf, limit);
    st.sum_v += v - last.cv;
    st.sum_f += f - last.cf;
    last.cv = v;
    last.cf = f;
    if (!was_capped && is_capped(last)) ++st.capped;
    ++st.window_merges;
  } else {
    WindowEntry& e = st.window[at];
    e = WindowEntry{t_begin, cv, cf};
    ++st.count;
    st.sum_v += cv;
    st.sum_f += cf;
    if (is_capped(e)) ++st.capped;
  }
}

// Evict intervals that started more than s before the previous sample: the window then
// describes the s seconds that end at the previous sample, i.e. before the current one.
inline void Recognizer::evict() noexcept {
  State& st = state_;
  const std::size_t cap = window_cap_;
  while (st.count > 0 && st.t_prev - st.window[st.head].t > params_.s + detail::kTimeEps) {
    st.sum_v -= st.window[st.head].cv;
    st.sum_f -= st.window[st.head].cf;
    if (is_capped(st.window[st.head])) --st.capped;
    if (++st.head == cap) st.head = 0;
    --st.count;
  }
}

inline bool Recognizer::is_capped(const WindowEntry& e) const noexcept {
  return e.cv >= entry_limit_ || e.cf >= entry_limit_;
}

}  // namespace dteach::recognizer
