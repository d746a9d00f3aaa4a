// The min/max envelope: checked against a brute-force grouping of the samples written from the
// rule in decimate.hpp, and against the spikes planted in the signal.
#include "dteach/report/decimate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "dteach/core/error.hpp"

namespace dteach::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool in_windows(double t, const std::vector<Window>& w) {
  for (const auto& x : w) {
    if (x.t0 <= t && t <= x.t1) return true;
  }
  return false;
}

/// The rule, non-streaming: runs of consecutive samples outside every window in the same bucket;
/// a run of <= 2 samples as it is, a longer one as (first t, earlier extreme), (last t, later).
Series brute_force(const Series& in, int columns, const std::vector<Window>& w) {
  Series out;
  out.y.resize(in.y.size());
  const double t0 = in.t.front(), width = (in.t.back() - t0) / columns;
  auto bucket = [&](double t) {
    long long b = static_cast<long long>(std::floor((t - t0) / width));
    return std::min<long long>(std::max<long long>(b, 0), columns - 1);
  };
  std::size_t i = 0;
  const std::size_t n = in.t.size();
  while (i < n) {
    if (in_windows(in.t[i], w)) {
      out.t.push_back(in.t[i]);
      for (std::size_t k = 0; k < in.y.size(); ++k) out.y[k].push_back(in.y[k][i]);
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && !in_windows(in.t[j], w) && bucket(in.t[j]) == bucket(in.t[i])) ++j;
    if (j - i <= 2) {
      for (std::size_t r = i; r < j; ++r) {
        out.t.push_back(in.t[r]);
        for (std::size_t k = 0; k < in.y.size(); ++k) out.y[k].push_back(in.y[k][r]);
      }
    } else {
      out.t.push_back(in.t[i]);
      out.t.push_back(in.t[j - 1]);
      for (std::size_t k = 0; k < in.y.size(); ++k) {
        std::size_t lo = n, hi = n;
        for (std::size_t r = i; r < j; ++r) {
          const double v = in.y[k][r];
          if (!std::isfinite(v)) continue;
          if (lo == n || v < in.y[k][lo]) lo = r;
          if (hi == n || v > in.y[k][hi]) hi = r;
        }
        if (lo == n) {
          out.y[k].push_back(kNaN);
          out.y[k].push_back(kNaN);
        } else {
          out.y[k].push_back(in.y[k][std::min(lo, hi)]);
          out.y[k].push_back(in.y[k][std::max(lo, hi)]);
        }
      }
    }
    i = j;
  }
  return out;
}

void expect_same(const Series& a, const Series& b) {
  ASSERT_EQ(a.t.size(), b.t.size());
  ASSERT_EQ(a.y.size(), b.y.size());
  for (std::size_t i = 0; i < a.t.size(); ++i) ASSERT_EQ(a.t[i], b.t[i]) << "row " << i;
  for (std::size_t k = 0; k < a.y.size(); ++k) {
    for (std::size_t i = 0; i < a.t.size(); ++i) {
      if (std::isnan(b.y[k][i])) {
        ASSERT_TRUE(std::isnan(a.y[k][i])) << "series " << k << " row " << i;
      } else {
        ASSERT_EQ(a.y[k][i], b.y[k][i]) << "series " << k << " row " << i;
      }
    }
  }
}

/// 60 s at 1 kHz of noise on three series, with single-sample spikes at random places.
Series noisy(std::mt19937& rng, std::set<std::size_t>& spikes) {
  Series s;
  const std::size_t n = 60000;
  s.y.resize(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    s.t.push_back(static_cast<double>(i) * 1e-3);
    for (auto& y : s.y) y.push_back(noise(rng));
  }
  std::uniform_int_distribution<std::size_t> at(0, n - 1);
  for (int k = 0; k < 40; ++k) spikes.insert(at(rng));
  double h = 50.0;
  for (std::size_t i : spikes) {
    s.y[i % 3][i] = (i % 2 ? h : -h);  // distinct heights, both signs
    h += 1.0;
  }
  return s;
}

TEST(Decimate, MatchesTheBruteForceRuleAndKeepsEverySpike) {
  std::mt19937 rng(7);
  std::set<std::size_t> spikes;
  const Series in = noisy(rng, spikes);
  const std::vector<Window> keep = {{10.0, 12.0}, {11.5, 13.25}, {40.0004, 40.0016}, {59.5, 70.0}};
  const Series out = decimate(in, 700, keep);
  expect_same(out, brute_force(in, 700, keep));
  // No spike is lost: each planted value is in its series' output.
  for (std::size_t i : spikes) {
    const auto& y = out.y[i % 3];
    EXPECT_NE(std::find(y.begin(), y.end(), in.y[i % 3][i]), y.end()) << "spike at sample " << i;
  }
  // Size: two rows per bucket at most, plus the samples inside the windows and the bucket
  // pieces they cut off (two rows each side of a window), far below the input.
  std::size_t inside = 0;
  for (double t : in.t) inside += in_windows(t, keep) ? 1 : 0;
  EXPECT_LE(out.t.size(), 2 * 700 + inside + 4 * keep.size());
  EXPECT_LT(out.t.size(), in.t.size() / 10);
  // Full resolution inside the windows: every sample of [10, 13.25] s is a row.
  std::size_t rows_in_window = 0, samples_in_window = 0;
  for (double t : out.t) rows_in_window += (t >= 10.0 && t <= 13.25) ? 1 : 0;
  for (double t : in.t) samples_in_window += (t >= 10.0 && t <= 13.25) ? 1 : 0;
  EXPECT_GE(samples_in_window, 3250U);  // 3.25 s at 1 kHz
  EXPECT_EQ(rows_in_window, samples_in_window);
}

TEST(Decimate, StreamingEqualsWholeAndFewSamplesStayAsTheyAre) {
  std::mt19937 rng(3);
  std::set<std::size_t> spikes;
  const Series in = noisy(rng, spikes);
  // More columns than samples: nothing to merge, the output is the input.
  Series small;
  small.y.resize(1);
  for (int i = 0; i < 50; ++i) {
    small.t.push_back(i * 0.1);
    small.y[0].push_back(i * i);
  }
  expect_same(decimate(small, 1000, {}), small);
  // A series with no finite value in a bucket gives NaN there; the others are untouched.
  Series gap = small;
  gap.y.push_back(std::vector<double>(50, kNaN));
  const Series g = decimate(gap, 5, {});
  expect_same(g, brute_force(gap, 5, {}));
  for (double v : g.y[1]) EXPECT_TRUE(std::isnan(v));
  // Streaming in any block structure is the same as decimate().
  const std::vector<Window> keep = {{5.0, 6.0}};
  Decimator d(in.t.front(), in.t.back(), 300, keep, in.y.size());
  std::vector<double> row(3);
  for (std::size_t i = 0; i < in.t.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) row[k] = in.y[k][i];
    d.add(in.t[i], row);
  }
  expect_same(d.finish(), decimate(in, 300, keep));
}

TEST(Decimate, RefusesBadArguments) {
  Series s;
  s.t = {0, 1, 2};
  s.y = {{1, 2}};
  EXPECT_THROW(static_cast<void>(decimate(s, 10, {})), ConfigError);
  s.y = {{1, 2, 3}};
  EXPECT_THROW(static_cast<void>(decimate(s, 0, {})), ConfigError);
}

}  // namespace
}  // namespace dteach::report
