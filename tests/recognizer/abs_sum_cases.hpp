#pragma once
// The cases every form of detail::abs_sum must pass (row_test.cpp: the SSE2 and portable forms;
// avx2_test.cpp: the AVX2 form). Integers below 2^40 sum exactly in any order (every partial sum
// stays below 2^53): the exact sum; random values within n * 2^-53 of a long double sum (the
// bound surely_quiet's margin of 1e-6 covers many times over); NaN and Inf come through, as
// surely_quiet relies on them failing its tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace dteach::recognizer::test {

/// `sum(const double* x, std::size_t n)` against the cases above, from `seed`.
template <typename Sum>
void expect_abs_sum_bounds(Sum&& sum, std::uint64_t seed) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (int k = 0; k < 2000; ++k) {
    const std::size_t n = rng() % 300;
    std::vector<double> x(n);
    std::int64_t exact = 0;
    for (double& v : x) {
      const auto m = static_cast<std::int64_t>(rng() >> 24);  // < 2^40
      exact += m;
      v = rng() % 2 == 0 ? static_cast<double>(m) : -static_cast<double>(m);
    }
    ASSERT_EQ(sum(x.data(), n), static_cast<double>(exact)) << "case " << k;
    long double ref = 0.0L;
    for (double& v : x) {
      v = (u() - 0.5) * std::ldexp(1.0, static_cast<int>(rng() % 40) - 20);
      ref += std::fabs(static_cast<long double>(v));
    }
    const double tol = static_cast<double>(ref) * static_cast<double>(n) * 0x1.0p-53;
    EXPECT_NEAR(sum(x.data(), n), static_cast<double>(ref), tol) << "case " << k;
  }
  const std::vector<double> ones(37, 1.0);
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (const std::size_t at :
         {std::size_t{0}, std::size_t{9}, std::size_t{17}, std::size_t{36}}) {
      std::vector<double> z = ones;
      z[at] = bad;
      EXPECT_FALSE(sum(z.data(), z.size()) < 1e300) << "bad value at " << at;
    }
  }
}

}  // namespace dteach::recognizer::test
