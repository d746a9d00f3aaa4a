// OffsetRemover (standstill offset removal of tau_ext before the recognizer): expectations from
// closed forms of the documented filter, and the recognizer's events with and without it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "signal.hpp"

namespace dteach::recognizer {
namespace {

using test::Signal;

const std::vector<double> kC1 = {8, 8, 4, 4, 2, 2, 1};
const std::vector<double> kOffsets = {0.3, -0.9, 0.6, 0.9, -0.4, 0.5, -0.7};  // [Nm]

OffsetParams with(ZeroOffset mode) {
  OffsetParams p;
  p.mode = mode;
  return p;
}

/// Corrected tau_ext of every sample; the recognizer (if given) runs on it and gates the remover.
std::vector<std::vector<double>> run(const Signal& s, const OffsetParams& p,
                                     std::vector<Event>* events = nullptr,
                                     const Params& rp = Params{}) {
  OffsetRemover o(p, kC1);
  Recognizer rec(rp, s.dof);
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const Sample raw{s.t[i], s.dq[i], s.f[i]};
    const Sample c = o.correct(raw, rec);
    out.emplace_back(c.tau_ext.begin(), c.tau_ext.end());
    if (auto e = rec.step(c); e && events) events->push_back(*e);
  }
  return out;
}

TEST(OffsetParams, DefaultsAreValidAndBadValuesNamed) {
  EXPECT_NO_THROW(OffsetParams{}.validate());
  OffsetParams p;
  p.max_rate = -1;
  try {
    p.validate();
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "offset removal max_rate = -1: must be a finite number > 0");
  }
  p = OffsetParams{};
  p.gate = 1.5;
  EXPECT_THROW(p.validate(), ConfigError);
  EXPECT_EQ(parse_zero_offset("standstill", "--zero-offset"), ZeroOffset::standstill);
  try {
    (void)parse_zero_offset("always", "--zero-offset");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "--zero-offset 'always': expected none, start or standstill");
  }
}

TEST(OffsetRemover, NoneIsTheIdentity) {
  Signal s = Signal::uniform(2.0, 0.01);
  for (int j = 0; j < 7; ++j) s.constant_force(j, kOffsets[static_cast<std::size_t>(j)]);
  s.tap(3, 1.0, 6.0);
  const auto out = run(s, with(ZeroOffset::none));
  for (std::size_t i = 0; i < s.t.size(); ++i) EXPECT_EQ(out[i], s.f[i]);
}

TEST(OffsetRemover, StartRemovesAConstantOffsetAfterTheStillWindow) {
  Signal s = Signal::uniform(5.0, 0.01);
  for (int j = 0; j < 7; ++j) s.constant_force(j, kOffsets[static_cast<std::size_t>(j)]);
  const auto out = run(s, with(ZeroOffset::start));
  // Still once quiet for 0.5 s: from the sample at t = 0.5 s on (samples 0..50) the bias is the
  // mean of a constant, so the output is 0 to round-off; before it, the raw value.
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    for (std::size_t j = 0; j < 7; ++j) {
      if (i < 50) {
        EXPECT_EQ(out[i][j], s.f[i][j]) << i;
      } else {
        EXPECT_NEAR(out[i][j], 0.0, 1e-14) << i;
      }
    }
  }
}

TEST(OffsetRemover, StartFreezesAtTheEndOfTheFirstStillInterval) {
  // Offset b + r t; a tap at 2 s ends the first still interval (0..~1.985 s). start keeps the mean
  // over that interval, b + r (t_end / 2); later the output grows with the drift: r (t - t_end/2).
  const double r = 0.05, b = 0.6;
  Signal s = Signal::uniform(6.0, 0.01);
  for (std::size_t i = 0; i < s.t.size(); ++i) s.f[i][2] = b + r * s.t[i];
  s.tap(2, 2.0, 6.0);
  OffsetRemover o(with(ZeroOffset::start), kC1);
  std::size_t last_quiet = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    (void)o.step(s.t[i], s.dq[i], s.f[i], false);
    if (!o.state().start_done) last_quiet = i;
  }
  // The interval's samples are 0..last_quiet (the tap's first sample ends it): their mean.
  double sum = 0.0;
  for (std::size_t i = 0; i <= last_quiet; ++i) sum += s.f[i][2];
  EXPECT_NEAR(o.bias()[2], sum / static_cast<double>(last_quiet + 1), 1e-12);
  EXPECT_NEAR(o.bias()[2], b + r * s.t[last_quiet] / 2, 1e-12);
  EXPECT_GT(s.t[last_quiet], 1.9);
  EXPECT_LT(s.t[last_quiet], 2.0);
}

TEST(OffsetRemover, StandstillFollowsADriftWithTheFirstOrderLag) {
  // Offset b + r t, noise-free, arm still. Initialised at t = 0.5 s to the mean of the first 51
  // samples, then bias_{k+1} = bias_k + alpha (x_{k+1} - bias_k) with alpha = dt / T: the output
  // e = x - bias obeys e_{k+1} = (1 - alpha)(e_k + r dt), whose fixed point is
  // r dt (1 - alpha) / alpha = r (T - dt). The rate bound (0.2 Nm/s) is above r: not active.
  const double r = 0.05, b = -0.8, dt = 0.01;
  Signal s = Signal::uniform(40.0, dt);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    for (std::size_t j = 0; j < 7; ++j) s.f[i][j] = b + r * s.t[i];
  }
  const OffsetParams p = with(ZeroOffset::standstill);
  const auto out = run(s, p);
  const double expected = r * (p.time_constant - dt);
  EXPECT_NEAR(out[50][4], r * 0.25, 1e-12);  // x(0.5) - mean over 0..0.5 s
  for (std::size_t j = 0; j < 7; ++j) EXPECT_NEAR(out.back()[j], expected, 1e-6);
}

TEST(OffsetRemover, StandstillRateIsBounded) {
  // A step of the offset by 0.2 Nm after the bias settled: (well inside the band and the gate)
  // the bias moves by at most max_rate dt per sample.
  Signal s = Signal::uniform(6.0, 0.01);
  for (std::size_t i = 0; i < s.t.size(); ++i) s.f[i][6] = s.t[i] < 2.0 ? 0.1 : 0.3;
  OffsetParams p = with(ZeroOffset::standstill);
  p.max_rate = 0.05;
  OffsetRemover o(p, kC1);
  double prev = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    (void)o.step(s.t[i], s.dq[i], s.f[i], false);
    if (s.t[i] > 0.6) worst = std::max(worst, std::abs(o.bias()[6] - prev));
    prev = o.bias()[6];
  }
  EXPECT_LE(worst, p.max_rate * 0.01 + 1e-15);
  EXPECT_NEAR(worst, p.max_rate * 0.01, 1e-12);  // the bound is reached (the step is large)
}

TEST(OffsetRemover, DoesNotAbsorbATap) {
  // Offsets on every joint, then single taps of 6 Nm (joint 4) every 2 s. The tap's corrected peak
  // is its true peak within 1 %, and the bias ends within 0.5 % of c1 of the true offset:
  // with the recognizer gating the remover and without it (stillness alone).
  Signal s = Signal::uniform(12.0, 0.01);
  for (int j = 0; j < 7; ++j) s.constant_force(j, kOffsets[static_cast<std::size_t>(j)]);
  for (double tp = 2.0; tp < 11.0; tp += 2.0) s.tap(3, tp, 6.0, 0.04);
  for (bool gated : {true, false}) {
    OffsetRemover o(with(ZeroOffset::standstill), kC1);
    Recognizer rec(Params{}, 7);
    double peak = 0.0;
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      const Sample raw{s.t[i], s.dq[i], s.f[i]};
      const auto c = o.step(raw.t, raw.dq, raw.tau_ext,
                            gated && rec.state().phase != Phase::idle);
      (void)rec.step({raw.t, raw.dq, c});
      if (s.t[i] > 9.5) peak = std::max(peak, c[3]);
    }
    EXPECT_NEAR(peak, 6.0, 0.06) << "gated " << gated;
    for (std::size_t j = 0; j < 7; ++j) {
      EXPECT_NEAR(o.bias()[j], kOffsets[j], 0.005 * kC1[j]) << "joint " << j + 1;
    }
  }
}

TEST(OffsetRemover, DoubleTapsRecognizedOnlyWithOffsetRemoval) {
  // Offsets 0.3-0.9 Nm: ||offsets|| = 1.8 Nm, so the zero-force integral over s = 0.1 s is
  // 0.18 Nm s; with e_f = 0.15 (a tuned value below that) every candidate is `loaded`. Removing the
  // offsets restores the clean signal's events.
  Signal clean = Signal::uniform(14.0, 0.01);
  for (double t0 = 2.0; t0 < 13.0; t0 += 3.0) {
    clean.tap(2, t0, 6.0);
    clean.tap(2, t0 + 0.2, 6.0);
  }
  Signal offset = clean;
  for (int j = 0; j < 7; ++j) offset.constant_force(j, kOffsets[static_cast<std::size_t>(j)]);
  Params rp;
  rp.e_f = 0.15;
  rp.a = 0.8;
  std::vector<Event> e_clean, e_raw, e_fixed;
  (void)run(clean, with(ZeroOffset::none), &e_clean, rp);
  (void)run(offset, with(ZeroOffset::none), &e_raw, rp);
  (void)run(offset, with(ZeroOffset::standstill), &e_fixed, rp);
  ASSERT_EQ(e_clean.size(), 4u);
  for (const Event& e : e_clean) EXPECT_TRUE(e.recognized);
  for (const Event& e : e_raw) EXPECT_FALSE(e.recognized) << describe(e);
  ASSERT_EQ(e_fixed.size(), e_clean.size());
  for (std::size_t k = 0; k < e_clean.size(); ++k) {
    EXPECT_TRUE(e_fixed[k].recognized);
    EXPECT_EQ(e_fixed[k].t_decided, e_clean[k].t_decided);
    EXPECT_EQ(e_fixed[k].joint, e_clean[k].joint);
  }
}

TEST(OffsetRemover, BadSamplesPassThroughAndBreakStillness) {
  Signal s = Signal::uniform(2.0, 0.01);
  s.constant_force(0, 0.5);
  s.f[100][0] = std::nan("");
  OffsetRemover o(with(ZeroOffset::standstill), kC1);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const auto c = o.step(s.t[i], s.dq[i], s.f[i], false);
    if (i == 100) {
      EXPECT_TRUE(std::isnan(c[0]));
      EXPECT_FALSE(o.state().still);
    }
  }
  EXPECT_EQ(o.state().skipped, 1u);
  EXPECT_NEAR(o.bias()[0], 0.5, 1e-12);
}

}  // namespace
}  // namespace dteach::recognizer
