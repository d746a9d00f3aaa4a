// Recognizer::step_block against step() row by row over thousands of random logs: the events
// (every field, bitwise) and the whole state after every block (the s-window compared entry by
// entry in ring order) must be identical. The logs are built to hit every path of the block
// scan: NaN/Inf and huge values, gaps, repeated and backwards time, dense taps and ringing,
// samples faster than the window hint (merged window entries), 1 to 16 joints, random params
// (both second-threshold rules, c2_mode constant and decay) and random block sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <random>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct RandomLog {
  int dof = 1;
  std::vector<double> t, dq, f;  // rows x dof, row-major
  Params params;
  double hint = 1e-4;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

RandomLog make_log(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  auto chance = [&](double p) { return u() < p; };
  RandomLog g;
  g.dof = 1 + static_cast<int>(rng() % 16);
  const auto dof = static_cast<std::size_t>(g.dof);
  Params& p = g.params;
  p.c1.resize(dof);
  for (double& c : p.c1) c = chance(0.02) ? 1e200 : 0.5 + 9.5 * u();
  p.a = 0.5 + 0.6 * u();
  p.t1 = chance(0.1) ? 0.0 : 0.2 * u();
  p.t2 = p.t1 + 0.02 + 0.4 * u();
  p.s = 0.005 + 0.3 * u();
  p.e_v = chance(0.5) ? 0.01 + 2 * u() : 100.0;
  p.e_f = chance(0.5) ? 0.01 + 2 * u() : 100.0;
  p.dip = chance(0.3) ? 1.0 : 0.1 + 0.9 * u();
  {
    // The second-threshold rule from a stream of its own, so the logs are those of the constant
    // rule's draws: half the logs in decay mode, a_min anywhere in (0, a], tau_r 10-210 ms.
    std::mt19937_64 mode_rng(seed ^ 0xdecaf5eedULL);
    auto v = [&] { return static_cast<double>(mode_rng() >> 11) * 0x1.0p-53; };
    if (v() < 0.5) {
      p.c2_mode = C2Mode::decay;
      p.a_min = p.a * (0.05 + 0.95 * v());
      p.tau_r = 0.01 + 0.2 * v();
    }
  }
  const double dt = chance(0.2) ? 1e-4 + 1e-3 * u() : 0.001 + 0.02 * u();
  // Sometimes a hint far above the sample spacing: a small window that merges entries.
  g.hint = chance(0.3) ? dt * (1.0 + 20 * u()) : std::min(1e-4, dt / 2);
  const std::size_t n = 50 + rng() % 2500;
  g.t.resize(n);
  g.dq.assign(n * dof, 0.0);
  g.f.assign(n * dof, 0.0);
  double t = chance(0.2) ? -50 * u() : (chance(0.05) ? 1e9 * u() : 0.0);
  const double jitter = chance(0.5) ? 0.0 : 0.9;
  for (std::size_t i = 0; i < n; ++i) {
    g.t[i] = t;
    t += dt * (1.0 + jitter * (u() - 0.5));
    if (chance(0.003)) t += 0.05 + 2 * u();  // gap
    if (chance(0.003)) t -= 0.5 * u();       // backwards
  }
  // Taps, double taps and ringing: dense enough that the phases change every few dozen rows.
  const double duration = std::max(g.t.back() - g.t.front(), 1e-3);
  const int taps = static_cast<int>(rng() % 40);
  const double noise = chance(0.5) ? 0.05 : 0.5;
  const double drift = chance(0.3) ? 0.5 * u() : 0.0;
  for (int k = 0; k < taps; ++k) {
    const auto j = static_cast<std::size_t>(rng() % dof);
    const double tp = g.t.front() + duration * u();
    const double amp = 2.0 * p.c1[j] * u() + (p.c1[j] > 1e100 ? 10.0 : 0.0);
    const double width = 0.005 + 0.05 * u();
    const double hz = 5 + 30 * u();
    const int kind = static_cast<int>(rng() % 3);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = g.t[i] - tp;
      double v = 0.0;
      if (kind == 0 && std::fabs(x) < width / 2) v = amp * std::cos(M_PI * x / width);
      if (kind == 1 && std::fabs(x) < width / 2) v = amp * std::cos(M_PI * x / width);
      if (kind == 1 && std::fabs(x - 0.15) < width / 2)
        v = amp * std::cos(M_PI * (x - 0.15) / width);
      if (kind == 2 && x > 0 && x < 0.5) v = amp * std::exp(-8 * x) * std::sin(2 * M_PI * hz * x);
      g.f[i * dof + j] += v;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < dof; ++j) {
      g.f[i * dof + j] += noise * (u() - 0.5);
      g.dq[i * dof + j] = drift * std::sin(g.t[i] + static_cast<double>(j)) + 0.01 * (u() - 0.5);
    }
    if (chance(0.004)) g.t[i] = chance(0.5) ? kNaN : (chance(0.5) ? kInf : -kInf);
    if (chance(0.004)) g.f[i * dof + rng() % dof] = chance(0.5) ? kNaN : -kInf;
    if (chance(0.004)) g.dq[i * dof + rng() % dof] = chance(0.5) ? kInf : kNaN;
    if (chance(0.003)) g.dq[i * dof + rng() % dof] = (chance(0.5) ? 1 : -1) * 1e200;
    if (chance(0.003)) g.f[i * dof + rng() % dof] = 1e160;
  }
  return g;
}

void expect_same_event(const Event& a, const Event& b, std::uint64_t seed, size_t i);

void expect_same_state(const Recognizer& a, const Recognizer& b, std::uint64_t seed, size_t row) {
  const State& x = a.state();
  const State& y = b.state();
  SCOPED_TRACE("seed " + std::to_string(seed) + " after row " + std::to_string(row));
  EXPECT_EQ(x.phase, y.phase);
  EXPECT_EQ(x.have_prev, y.have_prev);
  EXPECT_TRUE(same_bits(x.t_prev, y.t_prev));
  EXPECT_EQ(x.samples, y.samples);
  EXPECT_EQ(x.skipped, y.skipped);
  EXPECT_TRUE(same_bits(x.t_last_over, y.t_last_over));
  EXPECT_EQ(x.holdoff_needs_quiet, y.holdoff_needs_quiet);
  EXPECT_TRUE(same_bits(x.best_small_p2, y.best_small_p2));
  EXPECT_TRUE(same_bits(x.best_small_t, y.best_small_t));
  EXPECT_TRUE(same_bits(x.best_small_c2, y.best_small_c2));
  // What the first- and second-peak scans write: the running maxima, the excursion, the candidate.
  for (int u = 0; u < a.dof(); ++u) {
    const auto k = static_cast<std::size_t>(u);
    EXPECT_TRUE(same_bits(x.run_max[k], y.run_max[k])) << "run_max joint " << u;
    EXPECT_TRUE(same_bits(x.run_max_t[k], y.run_max_t[k])) << "run_max_t joint " << u;
  }
  EXPECT_TRUE(same_bits(x.exc_max, y.exc_max));
  EXPECT_TRUE(same_bits(x.exc_max_t, y.exc_max_t));
  EXPECT_TRUE(same_bits(x.dip_low, y.dip_low));
  expect_same_event(x.cand, y.cand, seed, row);
  ASSERT_EQ(x.count, y.count);
  EXPECT_EQ(x.sum_v, y.sum_v);
  EXPECT_EQ(x.sum_f, y.sum_f);
  EXPECT_EQ(x.capped, y.capped);
  EXPECT_EQ(x.window_merges, y.window_merges);
  const std::size_t cap = x.window.size();
  for (std::size_t k = 0; k < x.count; ++k) {
    const WindowEntry& ex = x.window[(x.head + k) % cap];
    const WindowEntry& ey = y.window[(y.head + k) % cap];
    ASSERT_TRUE(same_bits(ex.t, ey.t) && ex.cv == ey.cv && ex.cf == ey.cf) << "entry " << k;
  }
}

void expect_same_event(const Event& a, const Event& b, std::uint64_t seed, size_t i) {
  SCOPED_TRACE("seed " + std::to_string(seed) + " event " + std::to_string(i));
  EXPECT_EQ(a.recognized, b.recognized);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.joint, b.joint);
  const double Event::*fields[] = {&Event::t_start,   &Event::t_p1,  &Event::p1,   &Event::ratio,
                                   &Event::c2,        &Event::t_p2,  &Event::p2,   &Event::t_v,
                                   &Event::t_decided, &Event::int_v, &Event::int_f};
  for (auto m : fields) EXPECT_TRUE(same_bits(a.*m, b.*m)) << a.*m << " vs " << b.*m;
  EXPECT_EQ(describe(a), describe(b));
}

TEST(Block, IdenticalToStepOverRandomLogs) {
  std::size_t events = 0;
  std::size_t merged_logs = 0;
  std::size_t reasons[kReasonCount] = {};
  std::size_t decay_reasons[kReasonCount] = {};  // the same in c2_mode decay logs
  for (std::uint64_t seed = 1; seed <= 3000; ++seed) {
    const RandomLog g = make_log(seed);
    const auto dof = static_cast<std::size_t>(g.dof);
    Recognizer by_row(g.params, g.dof, g.hint);
    Recognizer by_block(g.params, g.dof, g.hint);
    std::vector<Event> expected, got;
    std::mt19937_64 rng(seed * 7919);
    const std::size_t n = g.t.size();
    for (std::size_t b = 0; b < n;) {
      const std::size_t choice = rng() % 4;
      const std::size_t rows =
          std::min(n - b, choice == 0 ? 1 + rng() % 8 : (choice == 1 ? 1 + rng() % 300 : n));
      for (std::size_t i = b; i < b + rows; ++i) {
        const Sample s{g.t[i], std::span<const double>(&g.dq[i * dof], dof),
                       std::span<const double>(&g.f[i * dof], dof)};
        if (auto e = by_row.step(s)) expected.push_back(*e);
      }
      by_block.step_block({std::span<const double>(&g.t[b], rows),
                           std::span<const double>(&g.dq[b * dof], rows * dof),
                           std::span<const double>(&g.f[b * dof], rows * dof)},
                          got);
      b += rows;
      expect_same_state(by_row, by_block, seed, b);
      if (HasFatalFailure()) return;
    }
    ASSERT_EQ(expected.size(), got.size()) << "seed " << seed;
    for (std::size_t i = 0; i < got.size(); ++i) expect_same_event(expected[i], got[i], seed, i);
    if (HasFailure()) return;
    events += got.size();
    for (const Event& e : got) {
      ++reasons[static_cast<int>(e.reason)];
      if (g.params.c2_mode == C2Mode::decay) ++decay_reasons[static_cast<int>(e.reason)];
    }
    if (by_row.state().window_merges > 0) ++merged_logs;
  }
  // The logs must exercise the recognizer, not just idle through it: every outcome occurs and
  // some logs run faster than their window hint.
  EXPECT_GT(events, 8000u);
  for (int r = 0; r < kReasonCount; ++r) EXPECT_GT(reasons[r], 50u) << to_string(Reason(r));
  for (int r = 0; r < kReasonCount; ++r) {
    EXPECT_GT(decay_reasons[r], 20u) << "decay mode: " << to_string(Reason(r));
  }
  EXPECT_GT(merged_logs, 100u);
}

/// |tau_ext| of 10 Nm half-sine taps 30 ms wide centred on each of `centres` [s], at time t [Nm].
double taps(double t, std::initializer_list<double> centres) {
  double tap = 0.0;
  for (const double c : centres) {
    const double x = (t - c + 0.015) / 0.03;
    if (x > 0 && x < 1) tap += 10.0 * std::sin(M_PI * x);
  }
  return tap;
}

// step() row by row and step_block() over blocks of `block` rows: identical events and state
// after every block.
void expect_block_equals_step(const RandomLog& g, std::size_t block, std::uint64_t tag) {
  const auto dof = static_cast<std::size_t>(g.dof);
  Recognizer by_row(g.params, g.dof, g.hint);
  Recognizer by_block(g.params, g.dof, g.hint);
  std::vector<Event> expected, got;
  const std::size_t n = g.t.size();
  for (std::size_t b = 0; b < n; b += block) {
    const std::size_t rows = std::min(block, n - b);
    for (std::size_t i = b; i < b + rows; ++i) {
      const Sample s{g.t[i], std::span<const double>(&g.dq[i * dof], dof),
                     std::span<const double>(&g.f[i * dof], dof)};
      if (auto e = by_row.step(s)) expected.push_back(*e);
    }
    by_block.step_block({std::span<const double>(&g.t[b], rows),
                         std::span<const double>(&g.dq[b * dof], rows * dof),
                         std::span<const double>(&g.f[b * dof], rows * dof)},
                        got);
    expect_same_state(by_row, by_block, tag, b + rows);
    if (::testing::Test::HasFatalFailure()) return;
  }
  ASSERT_EQ(expected.size(), got.size()) << "tag " << tag << " block " << block;
  for (std::size_t i = 0; i < got.size(); ++i) expect_same_event(expected[i], got[i], tag, i);
}

// A 1 kHz log, 7 joints, noise on tau_ext, with a double tap (recognized), a single tap (a
// timeout) and ringing, cut into every block size from 1 to 40 rows: the block edges fall at
// every position relative to the scan's 8-row chunks, in each phase; both second-threshold
// rules and a dip below 1.
TEST(Block, EveryBlockSizeAroundTheChunkWidth) {
  RandomLog g;
  g.dof = 7;
  const std::size_t n = 2000;
  std::mt19937_64 rng(23);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.001 * static_cast<double>(i);
    g.t.push_back(t);
    double tap = taps(t, {0.2, 0.4, 0.9});
    if (t > 1.2) tap += 6.0 * std::exp(-8 * (t - 1.2)) * std::sin(2 * M_PI * 15 * (t - 1.2));
    for (std::size_t j = 0; j < 7; ++j) {
      g.dq.push_back(0.001 * (u() - 0.5));
      g.f.push_back(0.1 * (u() - 0.5) + (j == 3 ? tap : 0.2 * tap));
    }
  }
  std::size_t recognized = 0;
  for (int mode = 0; mode < 3; ++mode) {
    g.params = Params{};
    if (mode == 1) {
      g.params.c2_mode = C2Mode::decay;
      g.params.a_min = 0.4;
    }
    if (mode == 2) g.params.dip = 0.5;
    for (std::size_t block = 1; block <= 40; ++block) {
      expect_block_equals_step(g, block, static_cast<std::uint64_t>(mode * 100 + block));
      if (HasFatalFailure()) return;
    }
    Recognizer r(g.params, 7);
    std::vector<Event> ev;
    r.step_block({g.t, g.dq, g.f}, ev);
    for (const Event& e : ev) recognized += e.recognized ? 1 : 0;
    EXPECT_GE(ev.size(), 3u) << "mode " << mode;
  }
  EXPECT_GE(recognized, 3u);
}

// The peak scans (first_peak, second_peak) on what random values never give: |f| level with its
// running maximum (tau_ext quantized to 0.25 Nm, so each tap's top is a plateau of equal
// values: the peak's time is the plateau's first row; a scan that moved it on a level row fails
// here), and rows far denser than the window hint inside the taps (every 50 us against a hint of
// 250 us, so step()'s window merges while candidates run). The scans also pass their rows'
// intervals to the replay's no-merge proof (merge_free); a peak row is over some c1, and every
// read of the window comes s after the last such row, so no log has been found where a wrong
// interval there would show.
TEST(Block, PeakPlateausAndDenseRowsInThePeakPhases) {
  RandomLog g;
  g.dof = 7;
  g.hint = 2.5e-4;
  std::mt19937_64 rng(29);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const std::initializer_list<double> centres = {0.3, 0.5, 1.1, 1.9, 2.12};
  double t = 0.0;
  while (t < 2.6) {
    g.t.push_back(t);
    const double tap = taps(t, centres);
    for (std::size_t j = 0; j < 7; ++j) {
      g.dq.push_back(0.001 * (u() - 0.5));
      const double f = 0.05 * (u() - 0.5) + (j == 3 ? tap : 0.3 * tap);
      g.f.push_back(0.25 * std::round(4.0 * f));
    }
    t += tap > 0.0 ? 5e-5 : 1e-3;
  }
  std::size_t recognized = 0;
  std::size_t events = 0;
  for (int mode = 0; mode < 2; ++mode) {
    g.params = Params{};
    if (mode == 1) {
      g.params.c2_mode = C2Mode::decay;
      g.params.a_min = 0.4;
    }
    for (const std::size_t block :
         {std::size_t{1}, std::size_t{7}, std::size_t{64}, std::size_t{4096}, g.t.size()}) {
      expect_block_equals_step(g, block, static_cast<std::uint64_t>(mode * 10000 + block));
      if (HasFatalFailure()) return;
    }
    Recognizer r(g.params, 7, g.hint);
    std::vector<Event> ev;
    r.step_block({g.t, g.dq, g.f}, ev);
    events += ev.size();
    for (const Event& e : ev) recognized += e.recognized ? 1 : 0;
    // The log does what the test is for: step()'s window merged rows.
    EXPECT_GT(r.state().window_merges, 0u) << "mode " << mode;
  }
  EXPECT_GE(events, 6u);
  EXPECT_GE(recognized, 2u);
}

// After a recognition the holdoff waits for quiet(); step_block first tries a bound that needs
// no square roots (||x||_1 >= ||x||_2). Here the noise after the taps puts the zero-force
// integral near e_f: with the bound under e_f (decided without the window), between the exact
// value and the bound (undecided: the window is rebuilt, quiet), and above the exact value (not
// quiet: the holdoff goes on). Each must match step() and the three must differ in outcome.
TEST(Block, HoldoffQuietBoundAtTheThreshold) {
  const std::size_t n = 1200;
  // Exact integral of ||f|| over s = 0.1 s of 1 kHz rows with |f_j| = level on every joint:
  // 100 intervals of sqrt(7) level 1 ms = 0.1 sqrt(7) level [Nm s]; the L1 bound is 0.7 level
  // plus the entries from before the pending rows (~0.12 level here).
  std::vector<std::size_t> second_candidates;
  for (const double e_f_over_level :
       {1.0, 0.1 * std::sqrt(7.0) * 1.3, 0.1 * std::sqrt(7.0) * 0.9}) {
    RandomLog g;
    g.dof = 7;
    const double level = 0.5;
    g.params.e_f = e_f_over_level * level;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = 0.001 * static_cast<double>(i);
      g.t.push_back(t);
      const double tap = taps(t, {0.2, 0.4, 0.8});
      for (std::size_t j = 0; j < 7; ++j) {
        g.dq.push_back(0.0);
        // Quiet before the first tap (so it is not "loaded"), the level afterwards.
        g.f.push_back((t < 0.15 ? 0.0 : ((i + j) % 2 == 0 ? level : -level)) +
                      (j == 3 ? tap : 0.0));
      }
    }
    for (std::size_t block : {std::size_t{64}, n}) {
      expect_block_equals_step(g, block, static_cast<std::uint64_t>(e_f_over_level * 1000));
      if (HasFailure()) return;
    }
    Recognizer r(g.params, 7);
    std::vector<Event> ev;
    r.step_block({g.t, g.dq, g.f}, ev);
    ASSERT_GE(ev.size(), 1u);
    EXPECT_TRUE(ev[0].recognized);
    second_candidates.push_back(ev.size());
  }
  // Quiet by the bound and by the exact sums: the tap at 0.8 s is a candidate; not quiet: none.
  EXPECT_EQ(second_candidates[0], 2u);
  EXPECT_EQ(second_candidates[1], 2u);
  EXPECT_EQ(second_candidates[2], 1u);
}

// Idle rows whose window entries leave the packed rounding's range (||dq|| dt beyond 2^12 rad)
// or reach the entry cap, among ordinary ones, before taps: the replay then rounds such rows
// entry by entry and counts the capped ones, and must still give step()'s window and events.
TEST(Block, ReplayOfEntriesBeyondThePackedRange) {
  RandomLog g;
  g.dof = 7;
  const std::size_t n = 3000;
  std::mt19937_64 rng(29);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.001 * static_cast<double>(i);
    g.t.push_back(t);
    const double tap = taps(t, {0.3, 0.5, 1.3, 1.5, 2.3, 2.5});
    // Before the first pair of taps a burst of huge speeds (1e5 to 1e12 rad/s: entries of
    // 2^16 to 2^40 quanta beyond the packed range, the largest at the cap); before the
    // second a few; the third pair's window is quiet again.
    const bool burst = (t > 0.2 && t < 0.28 && i % 3 == 0) || (t > 1.21 && t < 1.23);
    for (std::size_t j = 0; j < 7; ++j) {
      g.dq.push_back(burst && j == i % 7 ? std::pow(10.0, 5.0 + 7.0 * u()) : 0.001 * (u() - 0.5));
      g.f.push_back(0.1 * (u() - 0.5) + (j == 3 ? tap : 0.2 * tap));
    }
  }
  for (std::size_t block : {std::size_t{1}, std::size_t{7}, std::size_t{64}, n}) {
    expect_block_equals_step(g, block, block);
    if (HasFatalFailure()) return;
  }
  Recognizer r(g.params, 7);
  std::vector<Event> ev;
  r.step_block({g.t, g.dq, g.f}, ev);
  std::size_t moving = 0;
  std::size_t recognized = 0;
  for (const Event& e : ev) {
    moving += e.reason == Reason::moving ? 1 : 0;
    recognized += e.recognized ? 1 : 0;
  }
  // The bursts veto the first two pairs' first taps (moving); the third pair is recognized.
  EXPECT_GE(moving, 2u);
  EXPECT_GE(recognized, 1u);
}

TEST(Block, EmptyAndShortBlocks) {
  Recognizer r(Params{}, 7);
  std::vector<Event> ev;
  r.step_block({}, ev);
  EXPECT_EQ(r.state().samples, 0u);
  const std::vector<double> t = {0.0, 0.001};
  const std::vector<double> v(13, 0.0);
  EXPECT_THROW(r.step_block({t, v, v}, ev), ConfigError);
}

}  // namespace
}  // namespace dteach::recognizer
