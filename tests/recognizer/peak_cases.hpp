#pragma once
// The cases every form of detail::peak_row must pass (row_test.cpp: the portable form;
// avx2_test.cpp: the AVX2 form), against first_peak's step as advance() writes it: raise each
// joint's running maximum to |f_i| when |f_i| is larger (with its time), take the leader as the
// first joint of the largest maximum / c1 quotient, and stop at the row where the leader's |f| is
// below its maximum (the peak is confirmed there) or where a value is beyond kFastLimit or not a
// number (step() checks such a row). The rows mix equal quotients on two joints (so the lower
// joint must lead), |f| equal to its maximum, values at kFastLimit, NaN and Inf, and every dof
// from 1 to 16; the row's values are followed by NaN, so a form that reads beyond them is caught.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace dteach::recognizer::test {

/// `peak(dq, f, c1, rm, rmt, t, dof, over) -> bool` against the definition above, from `seed`.
template <typename Peak>
void expect_peak_row_follows_advance(Peak&& peak, std::uint64_t seed) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::size_t kJoints = 16;
  const auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::size_t taken = 0;
  std::size_t confirmed = 0;  // within, but the peak is confirmed
  std::size_t ties = 0;       // the answer decided by the tie rule
  std::size_t led_late = 0;   // leader beyond joint 0
  for (int k = 0; k < 40000; ++k) {
    const std::size_t dof = 1 + rng() % kJoints;
    std::array<double, kJoints> c1;
    c1.fill(kInf);  // the padding the recognizer gives its kernels
    std::array<double, kJoints> rm{};
    std::array<double, kJoints> rmt{};
    std::vector<double> dq(dof + 4, kNaN);  // NaN beyond the row
    std::vector<double> f(dof + 4, kNaN);
    for (std::size_t j = 0; j < dof; ++j) {
      c1[j] = 0.5 + 10 * u();
      rm[j] = c1[j] * (0.5 + 2 * u());
      rmt[j] = -u();
      dq[j] = (u() - 0.5) * 2;
      // Above, at or below the running maximum.
      const int how = static_cast<int>(rng() % 3);
      f[j] = (rng() % 2 == 0 ? 1 : -1) * (how == 0 ? rm[j] * (1 + 0.3 * u())
                                                    : (how == 1 ? rm[j] : rm[j] * u()));
    }
    // Padding lanes as the recognizer leaves them: never written, 0.
    const double t = 1 + u();
    bool tie = false;
    if (dof >= 2 && rng() % 3 == 0) {
      // Two joints level on the largest quotient, one of them confirming: only the tie rule
      // (the lower joint leads) decides.
      const std::size_t p = rng() % dof;
      std::size_t q = rng() % dof;
      if (q == p) q = (p + 1) % dof;
      const double x = 40 + u();
      for (std::size_t j = 0; j < dof; ++j) rm[j] = std::min(rm[j], c1[j]);  // quotients <= 1
      c1[q] = c1[p];
      rm[p] = rm[q] = x * c1[p];
      f[p] = rm[p];
      f[q] = rm[q] * 0.5;
      tie = true;
    }
    const std::size_t j = rng() % dof;
    switch (rng() % 16) {
      case 0: {
        const double bad[] = {kNaN, kInf, -kInf, 1e200};
        (rng() % 2 == 0 ? dq : f)[j] = bad[rng() % 4];
        break;
      }
      case 1:
        // At the fast limit (within) or just past it (not), on dq or on f.
        (rng() % 2 == 0 ? dq : f)[j] =
            (rng() % 2 == 0 ? 1 : -1) * (rng() % 2 == 0 ? 1e150 : std::nextafter(1e150, kInf));
        break;
      default:
        break;
    }
    // The definition, in advance()'s order.
    bool within = true;
    bool over = false;
    std::array<double, kJoints> af{};
    std::array<double, kJoints> m{};
    std::array<double, kJoints> ratio{};
    for (std::size_t q = 0; q < dof; ++q) {
      af[q] = std::fabs(f[q]);
      within = within && std::fabs(dq[q]) <= 1e150 && af[q] <= 1e150;
      over = over || af[q] > c1[q];
      m[q] = af[q] > rm[q] ? af[q] : rm[q];
      ratio[q] = m[q] / c1[q];
    }
    std::size_t lead = 0;
    double best = ratio[0];
    for (std::size_t q = 1; q < dof; ++q) {
      if (ratio[q] > best) {
        best = ratio[q];
        lead = q;
      }
    }
    const bool expect_taken = within && !(af[lead] < m[lead]);
    std::array<double, kJoints> got_rm = rm;
    std::array<double, kJoints> got_rmt = rmt;
    bool got_over = !over;
    const bool got = peak(dq.data(), f.data(), c1.data(), got_rm.data(), got_rmt.data(), t, dof,
                          got_over);
    const std::string at = "case " + std::to_string(k) + ", dof " + std::to_string(dof);
    ASSERT_EQ(got, expect_taken) << at;
    for (std::size_t q = 0; q < kJoints; ++q) {
      const bool moves = expect_taken && q < dof && af[q] > rm[q];
      ASSERT_TRUE(same_bits(got_rm[q], moves ? af[q] : rm[q])) << at << ", joint " << q;
      ASSERT_TRUE(same_bits(got_rmt[q], moves ? t : rmt[q])) << at << ", joint " << q;
    }
    if (expect_taken) {
      ASSERT_EQ(got_over, over) << at;
    }
    taken += expect_taken ? 1 : 0;
    confirmed += within && !expect_taken ? 1 : 0;
    ties += tie && within ? 1 : 0;
    led_late += lead > 0 ? 1 : 0;
  }
  // Both answers, the tie rule and leaders beyond joint 0 occur often.
  EXPECT_GT(taken, 8000u);
  EXPECT_GT(confirmed, 8000u);
  EXPECT_GT(ties, 8000u);
  EXPECT_GT(led_late, 20000u);
}

}  // namespace dteach::recognizer::test
