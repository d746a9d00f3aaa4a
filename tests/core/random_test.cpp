// The seeded generator and the interval draws every generator uses (core/random.hpp).
#include "dteach/core/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <set>
#include <vector>

namespace {

using dteach::IntervalDistribution;
using dteach::IntervalShape;
using dteach::Range;
using dteach::Rng;

TEST(Rng, IsSplitMix64) {
  // Reference values of SplitMix64 seeded with 0: the stream is defined by integer arithmetic
  // only, so these hold on every platform.
  Rng r(0);
  EXPECT_EQ(r.next_u64(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(r.next_u64(), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(r.next_u64(), 0x06C45D188009454FULL);
}

TEST(Rng, StreamsDiffer) {
  std::set<std::uint64_t> first;
  for (std::uint64_t s = 0; s < 4; ++s) {
    for (std::uint64_t a = 0; a < 4; ++a) {
      for (std::uint64_t b = 0; b < 4; ++b) first.insert(Rng::stream(s, a, b).next_u64());
    }
  }
  EXPECT_EQ(first.size(), 64u);
}

TEST(Rng, DistributionsHaveTheirMoments) {
  Rng r = Rng::stream(7, 0, 0);
  constexpr int kDraws = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0;
  double umin = 1, umax = 0;
  std::vector<int> hist(5, 0);
  for (int i = 0; i < kDraws; ++i) {
    const double u = r.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    su2 += u * u;
    const double g = r.normal();
    sn += g;
    sn2 += g * g;
    ++hist[r.below(5)];
  }
  EXPECT_GE(umin, 0.0);
  EXPECT_LT(umax, 1.0);
  EXPECT_NEAR(su / kDraws, 0.5, 0.005);
  EXPECT_NEAR(su2 / kDraws - 0.25, 1.0 / 12.0, 0.002);
  EXPECT_NEAR(sn / kDraws, 0.0, 0.01);
  EXPECT_NEAR(sn2 / kDraws, 1.0, 0.01);
  for (int c : hist) EXPECT_NEAR(c, kDraws / 5.0, kDraws / 100.0);
  EXPECT_EQ(r.uniform(2.5, 2.5), 2.5);
}

TEST(Draw, RangeTakesOneDrawEvenWhenFixed) {
  // draw(r, range) is lo + (hi - lo) * uniform(): one uniform per call, also for lo == hi, so a
  // stream's later draws do not depend on whether a range happened to be fixed.
  Rng a = Rng::stream(3, 1, 4), b = Rng::stream(3, 1, 4);
  EXPECT_EQ(dteach::draw(a, Range{2.0, 2.0}), 2.0);
  static_cast<void>(b.uniform());  // the draw the fixed range took
  EXPECT_EQ(dteach::draw(a, Range{1.0, 3.0}), 1.0 + 2.0 * b.uniform());
}

TEST(Draw, UnlessFixedTakesNoDrawForAFixedRange) {
  Rng a = Rng::stream(3, 1, 4), b = Rng::stream(3, 1, 4);
  EXPECT_EQ(dteach::draw_unless_fixed(a, Range{2.0, 2.0}), 2.0);
  EXPECT_EQ(dteach::draw_unless_fixed(a, Range{1.0, 3.0}), 1.0 + 2.0 * b.uniform());
  EXPECT_EQ(a.next_u64(), b.next_u64());
}

TEST(Draw, TruncatedNormalStaysInsideItsRangeWithItsMean) {
  Rng r = Rng::stream(9, 0, 0);
  IntervalDistribution d;
  d.shape = IntervalShape::normal;
  d.range = {0.1, 0.3};
  d.mean = 0.2;
  d.stddev = 0.05;
  constexpr int kDraws = 100000;
  double sum = 0, lo = 1, hi = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double x = dteach::draw(r, d);
    sum += x;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  EXPECT_GE(lo, 0.1);
  EXPECT_LE(hi, 0.3);
  // Symmetric truncation at +-2 sigma keeps the mean; its stddev shrinks to 0.88 sigma.
  EXPECT_NEAR(sum / kDraws, 0.2, 0.001);
  EXPECT_LT(lo, 0.11);
  EXPECT_GT(hi, 0.29);
}

TEST(Draw, ADegenerateNormalRejectsThenFallsBackWithOrWithoutADraw) {
  // Normal on [0.2, 0.2]: every one of the 4096 candidates is rejected (a normal draw is never
  // exactly 0), then the range decides: draw_unless_fixed takes nothing more, draw one uniform.
  IntervalDistribution d;
  d.shape = IntervalShape::normal;
  d.range = {0.2, 0.2};
  d.mean = 0.2;
  d.stddev = 0.05;
  Rng a = Rng::stream(8, 0, 0), b = Rng::stream(8, 0, 0), c = Rng::stream(8, 0, 0);
  EXPECT_EQ(dteach::draw_unless_fixed(a, d), 0.2);
  EXPECT_EQ(dteach::draw(c, d), 0.2);
  for (int i = 0; i < 4096; ++i) static_cast<void>(b.normal());
  Rng b2 = b;
  EXPECT_EQ(a.next_u64(), b.next_u64());
  static_cast<void>(b2.uniform());
  EXPECT_EQ(c.next_u64(), b2.next_u64());
}

TEST(Draw, UniformIntervalIsTheRangeDraw) {
  Rng a = Rng::stream(5, 0, 0), b = Rng::stream(5, 0, 0);
  const IntervalDistribution d;  // uniform on [0.1, 0.3]
  for (int i = 0; i < 100; ++i) EXPECT_EQ(dteach::draw(a, d), dteach::draw(b, d.range));
}

}  // namespace
