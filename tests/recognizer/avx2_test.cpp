// The four-row AVX2 kernels of libs/recognizer/src/avx2.hpp against the one-row forms of row.hpp
// and window.hpp (themselves checked in row_test.cpp), lane by lane and bit for bit, and the
// DTEACH_SIMD setting that chooses between them. On a CPU without AVX2 the kernels cannot run:
// there the test checks that the baseline is chosen and that asking for AVX2 is refused.
#include "avx2.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "abs_sum_cases.hpp"
#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "peak_cases.hpp"
#include "row.hpp"
#include "simd.hpp"
#include "window.hpp"

namespace dteach::recognizer {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_or_both_nan(double a, double b) {
  return same_bits(a, b) || (std::isnan(a) && std::isnan(b));
}

using detail::cpu_has_avx2;

/// Sets DTEACH_SIMD for one scope, restoring what was there.
class SimdEnv {
 public:
  explicit SimdEnv(const char* value) {
    if (const char* old = std::getenv("DTEACH_SIMD")) {
      old_ = old;
      had_ = true;
    }
    if (value == nullptr) {
      unsetenv("DTEACH_SIMD");
    } else {
      setenv("DTEACH_SIMD", value, 1);
    }
  }
  ~SimdEnv() {
    if (had_) {
      setenv("DTEACH_SIMD", old_.c_str(), 1);
    } else {
      unsetenv("DTEACH_SIMD");
    }
  }
  SimdEnv(const SimdEnv&) = delete;
  SimdEnv& operator=(const SimdEnv&) = delete;

 private:
  std::string old_;
  bool had_ = false;
};

std::string refusal(const char* value) {
  const SimdEnv env(value);
  try {
    detail::check_simd_setting();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Simd, SettingIsCheckedWhereARecognizerIsMade) {
  EXPECT_EQ(refusal(nullptr), "");
  EXPECT_EQ(refusal(""), "");
  EXPECT_EQ(refusal("sse2"), "");
  EXPECT_EQ(refusal("avx"),
            "environment variable DTEACH_SIMD: 'avx' is not one of sse2, avx2 "
            "(unset or empty: the best this CPU has)");
  EXPECT_EQ(refusal("avx2"), cpu_has_avx2() ? ""
                                            : "environment variable DTEACH_SIMD: avx2 asked for, "
                                              "but this CPU has no AVX2");
  const SimdEnv env("AVX2");  // the names are lower case
  try {
    const Recognizer r(Params{}, 7);
    ADD_FAILURE() << "DTEACH_SIMD=AVX2 was taken";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "environment variable DTEACH_SIMD: 'AVX2' is not one of sse2, avx2 (unset or "
              "empty: the best this CPU has)");
  }
}

TEST(Simd, TheChoiceFollowsTheCpuAndTheSetting) {
  // ctest runs this test with DTEACH_SIMD unset (recognizer.avx2) and with sse2
  // (recognizer.avx2_sse2); use_avx2() reads the setting once, at its first call.
  const char* v = std::getenv("DTEACH_SIMD");
  const bool baseline = v != nullptr && std::string(v) == "sse2";
  EXPECT_EQ(detail::use_avx2(), cpu_has_avx2() && !baseline);
}

#if defined(DTEACH_HAVE_AVX2_KERNELS)

struct Squares {
  double v2[4];
  double f2[4];
};

[[gnu::target("avx2")]] Squares squares4(const double* dq, const double* f, std::size_t dof) {
  __m256d v2;
  __m256d f2;
  detail::square_sums4(dq, f, dof, v2, f2);
  Squares s{};
  _mm256_storeu_pd(s.v2, v2);
  _mm256_storeu_pd(s.f2, f2);
  return s;
}

// Four rows' squared norms against square_sums() on each row: values from subnormal to 1e150,
// signs, zeros, the odd NaN or Inf, 1 to 16 joints (odd counts take the pair-overlap path).
TEST(Avx2, SquareSums4EqualsSquareSumsPerRow) {
  if (!cpu_has_avx2()) {
    EXPECT_FALSE(detail::use_avx2());
    return;
  }
  std::mt19937_64 rng(61);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const double odd[] = {0.0, -0.0, 4.9e-324, kNaN, kInf, -kInf, 1e150};
  for (int k = 0; k < 20000; ++k) {
    const std::size_t dof = 1 + rng() % 16;
    std::vector<double> dq(4 * dof);
    std::vector<double> f(4 * dof);
    for (std::vector<double>* x : {&dq, &f}) {
      for (double& v : *x) {
        v = rng() % 40 == 0 ? odd[rng() % 7]
                            : (u() - 0.5) * std::ldexp(1.0, static_cast<int>(rng() % 80) - 40);
      }
    }
    const Squares s = squares4(dq.data(), f.data(), dof);
    for (std::size_t r = 0; r < 4; ++r) {
      double v2 = -1.0;
      double f2 = -1.0;
      detail::square_sums(dq.data() + r * dof, f.data() + r * dof, dof, v2, f2);
      ASSERT_TRUE(same_or_both_nan(s.v2[r], v2)) << "case " << k << " row " << r << " dof " << dof;
      ASSERT_TRUE(same_or_both_nan(s.f2[r], f2)) << "case " << k << " row " << r << " dof " << dof;
    }
  }
}

[[gnu::target("avx2")]] void terms4(const double* v2, const double* f2, const double* t,
                                    double t_before, double* cv, double* cf) {
  __m256d a;
  __m256d b;
  detail::window_terms4(_mm256_loadu_pd(v2), _mm256_loadu_pd(f2), t, t_before, a, b);
  _mm256_storeu_pd(cv, a);
  _mm256_storeu_pd(cf, b);
}

// Each lane's interval runs from the row before (t_before for the first): the same terms as
// window_terms(v2, f2, t[r] - t[r - 1]).
TEST(Avx2, WindowTerms4EqualsWindowTermsPerRow) {
  if (!cpu_has_avx2()) return;  // SquareSums4EqualsSquareSumsPerRow checks the baseline choice
  std::mt19937_64 rng(67);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (int k = 0; k < 20000; ++k) {
    double v2[4];
    double f2[4];
    double t[4];
    double prev = std::ldexp(u(), static_cast<int>(rng() % 40)) - 1.0;
    const double t_before = prev;
    for (int r = 0; r < 4; ++r) {
      v2[r] = std::ldexp(u(), static_cast<int>(rng() % 2000) - 1000);
      f2[r] = std::ldexp(u(), static_cast<int>(rng() % 200) - 100);
      prev += std::ldexp(1.0 + u(), -static_cast<int>(rng() % 30));
      t[r] = prev;
    }
    double cv[4];
    double cf[4];
    terms4(v2, f2, t, t_before, cv, cf);
    for (int r = 0; r < 4; ++r) {
      double ev = -1.0;
      double ef = -1.0;
      detail::window_terms(v2[r], f2[r], t[r] - (r == 0 ? t_before : t[r - 1]), ev, ef);
      ASSERT_TRUE(same_bits(cv[r], ev)) << "case " << k << " lane " << r;
      ASSERT_TRUE(same_bits(cf[r], ef)) << "case " << k << " lane " << r;
    }
  }
}

[[gnu::target("avx2")]] int quanta4(const double* x, double packed_max, std::int64_t* q) {
  __m256i out;
  const int valid = detail::quantize4(_mm256_loadu_pd(x), packed_max, out);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(q), out);
  return valid;
}

// A lane is valid exactly when its quanta are under packed_max (NaN never), and a valid lane's
// quanta are quantize()'s (itself checked against llround in row_test.cpp): ties, the 2^52 edge,
// the cap, NaN and Inf, small caps.
TEST(Avx2, Quantize4EqualsQuantizeOnValidLanes) {
  if (!cpu_has_avx2()) return;
  std::mt19937_64 rng(71);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const std::int64_t limits[] = {2, 1000, std::int64_t{1} << 41,
                                 static_cast<std::int64_t>(1e6 / kWindowQuantum)};
  std::size_t valid_lanes = 0;
  std::size_t lanes_seen = 0;
  for (const std::int64_t limit : limits) {
    const double packed_max = detail::packed_quanta_max(limit);
    for (int k = 0; k < 20000; ++k) {
      double x[4];
      for (double& v : x) {
        switch (rng() % 6) {
          case 0:
            v = (static_cast<double>(rng() % 100000) + 0.5) * kWindowQuantum;
            break;
          case 1:
            v = std::ldexp(1.0 + u(), 52 - static_cast<int>(rng() % 3)) * kWindowQuantum;
            break;
          case 2:
            v = static_cast<double>(limit) * (0.999 + 0.002 * u()) * kWindowQuantum;
            break;
          case 3: {
            const double odd[] = {kNaN, kInf, 0.0, 4.9e-324};
            v = odd[rng() % 4];
            break;
          }
          default:
            v = std::ldexp(u(), static_cast<int>(rng() % 70) - 50);
            break;
        }
      }
      std::int64_t q[4];
      const int valid = quanta4(x, packed_max, q);
      for (int r = 0; r < 4; ++r) {
        const bool expect_valid = x[r] / kWindowQuantum < packed_max;
        ASSERT_EQ(((valid >> r) & 1) != 0, expect_valid) << x[r] << " limit " << limit;
        if (expect_valid) {
          ASSERT_EQ(q[r], detail::quantize(x[r], limit)) << x[r] << " limit " << limit;
          ++valid_lanes;
        }
        ++lanes_seen;
      }
    }
  }
  EXPECT_GT(valid_lanes, lanes_seen / 4);  // both outcomes were exercised
  EXPECT_LT(valid_lanes, lanes_seen);
}

// abs_sum_cases.hpp's cases (row_test.cpp runs them on the other forms).
TEST(Avx2, AbsSum4BoundsTheExactSum) {
  if (!cpu_has_avx2()) return;
  test::expect_abs_sum_bounds([](const double* x, std::size_t n) { return detail::abs_sum4(x, n); },
                              73);
}

[[gnu::target("avx2")]] bool peak4(const double* dq, const double* f, const double* c1, double* rm,
                                   double* rmt, double t, std::size_t dof, bool& over) {
  if (dof == 7) {
    return detail::peak_row4(dq, f, c1, rm, rmt, t, std::integral_constant<std::size_t, 7>{}, over);
  }
  return detail::peak_row4(dq, f, c1, rm, rmt, t, dof, over);
}

// first_peak's four-joint kernel against advance()'s step (peak_cases.hpp): the same answer,
// maxima and times, padding lanes written back as they were, nothing read beyond the row.
TEST(Avx2, PeakRow4FollowsAdvance) {
  if (!cpu_has_avx2()) {
    EXPECT_FALSE(detail::use_avx2());
    return;
  }
  test::expect_peak_row_follows_advance(peak4, 73);
}

#endif  // DTEACH_HAVE_AVX2_KERNELS

}  // namespace
}  // namespace dteach::recognizer
