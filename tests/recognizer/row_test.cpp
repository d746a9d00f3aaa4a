// The per-row kernels of libs/recognizer/src/row.hpp and window.hpp: the SSE2 forms against
// their portable fallbacks (both are compiled here whatever the target), and the branch-free
// rounding against llround.
#include "row.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "abs_sum_cases.hpp"
#include "peak_cases.hpp"
#include "window.hpp"

namespace dteach::recognizer {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }


TEST(Row, WindowTermsPackedEqualsScalar) {
  std::mt19937_64 rng(5);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  // Squared norms from 0 through subnormals to near DBL_MAX, dt from 1 us to hours.
  const double specials[] = {0.0, 4.9e-324, 1e-310, 1.0, 2.0, 1e300, 1.7e308};
  for (int k = 0; k < 20000; ++k) {
    const double v2 = k < 7 ? specials[k] : std::ldexp(u(), static_cast<int>(rng() % 2000) - 1000);
    const double f2 = std::ldexp(u(), static_cast<int>(rng() % 200) - 100);
    const double dt = std::ldexp(1.0 + u(), -static_cast<int>(rng() % 30));
    double cv_simd = -1.0;
    double cf_simd = -1.0;
    double cv_scalar = -2.0;
    double cf_scalar = -2.0;
    detail::window_terms<true>(v2, f2, dt, cv_simd, cf_simd);
    detail::window_terms<false>(v2, f2, dt, cv_scalar, cf_scalar);
    // Independently: IEEE sqrt and product, one rounding each.
    ASSERT_TRUE(same_bits(cv_scalar, std::sqrt(v2) * dt)) << v2;
    ASSERT_TRUE(same_bits(cv_simd, cv_scalar)) << v2 << " " << dt;
    ASSERT_TRUE(same_bits(cf_simd, cf_scalar)) << f2 << " " << dt;
  }
}

// Chunks of 8 rows x dof columns whose answer is unambiguous: dq either <= 1e140 everywhere
// (squares summing far under kFastSquares) or with one value whose square is Inf or NaN; f either
// within its limit (exactly at it included) or one value just above, NaN or Inf.
TEST(Row, AllWithinBothFormsAgreeWithTheDefinition) {
  std::mt19937_64 rng(11);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::size_t accepted = 0;
  for (int k = 0; k < 20000; ++k) {
    const std::size_t dof = 1 + rng() % 16;
    const std::size_t m = dof * 8;
    alignas(16) double limit[16 * 8];
    std::vector<double> dq(m);
    std::vector<double> f(m);
    for (std::size_t q = 0; q < m; ++q) {
      limit[q] = q < dof ? 0.5 + 10 * u() : limit[q % dof];
      dq[q] = (u() - 0.5) * (rng() % 8 == 0 ? 1e140 : 1.0);
      const double x = limit[q] * u();
      f[q] = rng() % 2 == 0 ? x : -x;
      if (rng() % 50 == 0) f[q] = rng() % 2 == 0 ? limit[q] : -limit[q];  // at the limit: within
    }
    bool expected = true;
    switch (rng() % 6) {
      case 0: {
        const std::size_t q = rng() % m;
        const double above = std::nextafter(limit[q], kInf);
        f[q] = rng() % 2 == 0 ? above : -above;
        expected = false;
        break;
      }
      case 1:
        f[rng() % m] = rng() % 2 == 0 ? kNaN : -kInf;
        expected = false;
        break;
      case 2: {
        const double bad[] = {kNaN, kInf, -kInf, 1e160, -1e200};
        dq[rng() % m] = bad[rng() % 5];
        expected = false;
        break;
      }
      default:
        break;
    }
    const bool simd = detail::all_within<true>(dq.data(), f.data(), limit, m);
    const bool scalar = detail::all_within<false>(dq.data(), f.data(), limit, m);
    ASSERT_EQ(simd, expected) << "chunk " << k << ", dof " << dof;
    ASSERT_EQ(scalar, expected) << "chunk " << k << ", dof " << dof;
    accepted += expected ? 1 : 0;
  }
  EXPECT_GT(accepted, 8000u);
  EXPECT_LT(accepted, 12000u);
}

TEST(Row, QuantizeRoundsAsLlround) {
  std::mt19937_64 rng(17);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const std::int64_t limit = std::int64_t{1} << 60;
  for (int k = 0; k < 100000; ++k) {
    double x = 0.0;
    switch (k % 4) {
      case 0:  // exactly halfway between two quanta: away from zero
        x = (static_cast<double>(rng() % 1000000) + 0.5) * kWindowQuantum;
        break;
      case 1:  // a quantum or two
        x = 3 * u() * kWindowQuantum;
        break;
      default:
        x = std::ldexp(u(), static_cast<int>(rng() % 60) - 40);
        break;
    }
    const double q = x / kWindowQuantum;
    const std::int64_t expected = q < static_cast<double>(limit) ? std::llround(q) : limit;
    ASSERT_EQ(detail::quantize(x, limit), expected) << x;
  }
  // At and beyond the cap, NaN included (the cap stands for "larger than any threshold").
  EXPECT_EQ(detail::quantize(static_cast<double>(limit) * kWindowQuantum, limit), limit);
  EXPECT_EQ(detail::quantize(kInf, limit), limit);
  EXPECT_EQ(detail::quantize(kNaN, limit), limit);
  EXPECT_EQ(detail::quantize(0.0, limit), 0);
}

// The packed rounding against the scalar one (itself checked against llround above), over the
// whole range: ties, the 2^52 edge of the packed form, the cap, NaN and Inf, small caps.
TEST(Row, Quantize2PackedEqualsScalar) {
  std::mt19937_64 rng(29);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const std::int64_t limits[] = {2, 1000, std::int64_t{1} << 41,
                                 static_cast<std::int64_t>(1e6 / kWindowQuantum)};
  std::size_t packed = 0;
  for (const std::int64_t limit : limits) {
    const double packed_max = detail::packed_quanta_max(limit);
    const auto draw = [&]() -> double {
      switch (rng() % 6) {
        case 0:
          return (static_cast<double>(rng() % 100000) + 0.5) * kWindowQuantum;
        case 1:
          return std::ldexp(1.0 + u(), 52 - static_cast<int>(rng() % 3)) * kWindowQuantum;
        case 2:
          return static_cast<double>(limit) * (0.999 + 0.002 * u()) * kWindowQuantum;
        case 3: {
          const double odd[] = {kNaN, kInf, 0.0, 4.9e-324};
          return odd[rng() % 4];
        }
        default:
          return std::ldexp(u(), static_cast<int>(rng() % 70) - 50);
      }
    };
    for (int k = 0; k < 50000; ++k) {
      const double x = draw();
      const double y = draw();
      std::int64_t px = -1;
      std::int64_t py = -1;
      std::int64_t sx = -2;
      std::int64_t sy = -2;
      detail::quantize2<true>(x, y, limit, packed_max, px, py);
      detail::quantize2<false>(x, y, limit, packed_max, sx, sy);
      ASSERT_EQ(sx, detail::quantize(x, limit));
      ASSERT_EQ(px, sx) << x << " limit " << limit;
      ASSERT_EQ(py, sy) << y << " limit " << limit;
      packed += (x / kWindowQuantum < packed_max && y / kWindowQuantum < packed_max) ? 1 : 0;
    }
  }
  EXPECT_GT(packed, 20000u);  // the packed form did run (about a fifth of the pairs)
}


// Two rows' squared norms at once against square_sums() on each row, bit for bit: values from
// subnormal to 1e150, signs, zeros and the odd NaN or Inf, 1 to 16 joints.
#if defined(__SSE2__)
TEST(Row, SquareSums2EqualsSquareSumsPerRow) {
  std::mt19937_64 rng(41);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const double odd[] = {0.0, -0.0, 4.9e-324, kNaN, kInf, -kInf, 1e150};
  for (int k = 0; k < 20000; ++k) {
    const std::size_t dof = 1 + rng() % 16;
    std::vector<double> x(4 * dof);
    for (double& v : x) {
      v = rng() % 40 == 0 ? odd[rng() % 7] : (u() - 0.5) * std::ldexp(1.0, static_cast<int>(rng() % 80) - 40);
    }
    const double* a = x.data();
    const double* b = x.data() + dof;
    const double* fa = x.data() + 2 * dof;
    const double* fb = x.data() + 3 * dof;
    __m128d v2;
    __m128d f2;
    detail::square_sums2(a, b, fa, fb, dof, v2, f2);
    double lanes_v[2];
    double lanes_f[2];
    _mm_storeu_pd(lanes_v, v2);
    _mm_storeu_pd(lanes_f, f2);
    double va = -1.0;
    double fa2 = -1.0;
    double vb = -1.0;
    double fb2 = -1.0;
    detail::square_sums(a, fa, dof, va, fa2);
    detail::square_sums(b, fb, dof, vb, fb2);
    ASSERT_TRUE(same_bits(lanes_v[0], va) || (std::isnan(lanes_v[0]) && std::isnan(va))) << k;
    ASSERT_TRUE(same_bits(lanes_v[1], vb) || (std::isnan(lanes_v[1]) && std::isnan(vb))) << k;
    ASSERT_TRUE(same_bits(lanes_f[0], fa2) || (std::isnan(lanes_f[0]) && std::isnan(fa2))) << k;
    ASSERT_TRUE(same_bits(lanes_f[1], fb2) || (std::isnan(lanes_f[1]) && std::isnan(fb2))) << k;
  }
}
#endif  // square_sums2 exists only in SSE2 builds

// One row's flags, both forms, against the definition evaluated here: within = every |value| <=
// 1e150 (NaN fails), over = some |f_i| > c1_i; values at the limits and just past them.
TEST(Row, RowFlagsBothFormsAgreeWithTheDefinition) {
  std::mt19937_64 rng(43);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::size_t over_rows = 0;
  std::size_t outside_rows = 0;
  for (int k = 0; k < 50000; ++k) {
    const std::size_t dof = 1 + rng() % 16;
    std::vector<double> c1(dof);
    std::vector<double> dq(dof);
    std::vector<double> f(dof);
    for (std::size_t j = 0; j < dof; ++j) {
      c1[j] = 0.5 + 10 * u();
      dq[j] = (u() - 0.5) * 2;
      f[j] = (u() - 0.5) * 2.1 * c1[j];  // one joint in 21 over c1
    }
    const std::size_t j = rng() % dof;
    switch (rng() % 8) {
      case 0:
        f[j] = rng() % 2 == 0 ? c1[j] : -std::nextafter(c1[j], kInf);  // at c1: not over
        break;
      case 1:
        dq[j] = rng() % 2 == 0 ? 1e150 : -std::nextafter(1e150, kInf);
        break;
      case 2: {
        const double bad[] = {kNaN, kInf, -kInf, 1e200};
        (rng() % 2 == 0 ? dq : f)[j] = bad[rng() % 4];
        break;
      }
      default:
        break;
    }
    bool within = true;
    bool over = false;
    for (std::size_t q = 0; q < dof; ++q) {
      within = within && std::fabs(dq[q]) <= 1e150 && std::fabs(f[q]) <= 1e150;
      over = over || std::fabs(f[q]) > c1[q];
    }
    std::vector<double> af_simd(dof, -1.0);
    std::vector<double> af_scalar(dof, -2.0);
    const detail::RowFlags simd =
        detail::row_flags<true>(dq.data(), f.data(), c1.data(), dof, af_simd.data());
    const detail::RowFlags scalar =
        detail::row_flags<false>(dq.data(), f.data(), c1.data(), dof, af_scalar.data());
    for (std::size_t q = 0; q < dof; ++q) {
      const double a = std::fabs(f[q]);
      ASSERT_TRUE(same_bits(af_simd[q], a) || (std::isnan(a) && std::isnan(af_simd[q]))) << k;
      ASSERT_TRUE(same_bits(af_scalar[q], a) || (std::isnan(a) && std::isnan(af_scalar[q]))) << k;
    }
    // Without af the same flags.
    const detail::RowFlags bare = detail::row_flags<true>(dq.data(), f.data(), c1.data(), dof);
    ASSERT_EQ(bare.within, simd.within);
    ASSERT_EQ(bare.over, simd.over);
    ASSERT_EQ(simd.within, within) << "row " << k << ", dof " << dof;
    ASSERT_EQ(simd.over, over) << "row " << k << ", dof " << dof;
    ASSERT_EQ(scalar.within, within) << "row " << k << ", dof " << dof;
    ASSERT_EQ(scalar.over, over) << "row " << k << ", dof " << dof;
    over_rows += over ? 1 : 0;
    outside_rows += within ? 0 : 1;
  }
  EXPECT_GT(over_rows, 10000u);  // both answers of each flag occur often
  EXPECT_LT(over_rows, 40000u);
  EXPECT_GT(outside_rows, 4000u);
  EXPECT_LT(outside_rows, 20000u);
}


// The chunk time test, both forms, against the definition: increasing finite times (equal or
// decreasing neighbours, NaN, Inf, DBL_MAX and a time before t_before mixed in), and when true
// the same smallest interval as computed here.
TEST(Row, TimesIncrease8BothFormsAgreeWithTheDefinition) {
  std::mt19937_64 rng(47);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::size_t increasing = 0;
  for (int k = 0; k < 50000; ++k) {
    double t[8];
    const double t_before = (u() - 0.5) * 1e3;
    double x = t_before;
    for (double& v : t) {
      x += rng() % 4 == 0 ? std::ldexp(u(), -30) : 1e-3 * (0.5 + u());
      v = x;
    }
    const std::size_t r = rng() % 8;
    switch (rng() % 8) {
      case 0:
        t[r] = r == 0 ? t_before : t[r - 1];  // a repeated time
        break;
      case 1: {
        const double bad[] = {kNaN, kInf, -kInf, -1e308, 1.7976931348623157e308};
        t[r] = bad[rng() % 5];
        break;
      }
      case 2:
        t[r] -= 1.0;  // backwards
        break;
      default:
        break;
    }
    bool expected = true;
    double expected_dt = kInf;
    for (std::size_t q = 0; q < 8; ++q) {
      const double prev = q == 0 ? t_before : t[q - 1];
      expected = expected && std::fabs(t[q]) <= 1.7976931348623157e308 && t[q] > prev;
      expected_dt = std::min(expected_dt, t[q] - prev);
    }
    double dt_simd = -1.0;
    double dt_scalar = -2.0;
    ASSERT_EQ(detail::times_increase8<true>(t, t_before, dt_simd), expected) << "chunk " << k;
    ASSERT_EQ(detail::times_increase8<false>(t, t_before, dt_scalar), expected) << "chunk " << k;
    if (expected) {
      ASSERT_TRUE(same_bits(dt_simd, expected_dt)) << "chunk " << k;
      ASSERT_TRUE(same_bits(dt_scalar, expected_dt)) << "chunk " << k;
      ++increasing;
    }
  }
  EXPECT_GT(increasing, 25000u);
  EXPECT_LT(increasing, 45000u);
}

// abs_sum_cases.hpp's cases for both forms.
TEST(Row, AbsSumBothFormsBoundTheExactSum) {
  test::expect_abs_sum_bounds(
      [](const double* x, std::size_t n) { return detail::abs_sum<true>(x, n); }, 53);
  test::expect_abs_sum_bounds(
      [](const double* x, std::size_t n) { return detail::abs_sum<false>(x, n); }, 54);
}

// first_peak's row kernel against advance()'s step (peak_cases.hpp), for a compile-time and a
// run-time joint count.
TEST(Row, PeakRowFollowsAdvance) {
  test::expect_peak_row_follows_advance(
      [](const double* dq, const double* f, const double* c1, double* rm, double* rmt, double t,
         std::size_t dof,
         bool& over) { return detail::peak_row(dq, f, c1, rm, rmt, t, dof, over); },
      71);
  // A fixed count takes the unrolled instance the recognizer uses for 7 joints.
  std::size_t sevens = 0;
  test::expect_peak_row_follows_advance(
      [&](const double* dq, const double* f, const double* c1, double* rm, double* rmt, double t,
          std::size_t dof, bool& over) {
        if (dof != 7) return detail::peak_row(dq, f, c1, rm, rmt, t, dof, over);
        ++sevens;
        return detail::peak_row(dq, f, c1, rm, rmt, t, std::integral_constant<std::size_t, 7>{},
                                over);
      },
      72);
  EXPECT_GT(sevens, 1000u);
}

}  // namespace
}  // namespace dteach::recognizer
