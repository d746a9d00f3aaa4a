// One test per branch of Algorithm 1, each on a hand-built signal with the expected outcome
// derived by hand from the Table 2 parameters (c1 = [8,8,4,4,2,2,1] Nm, a = 0.99,
// t1/t2 = 0.1/0.3 s, s = 0.1 s, e_v = 0.5 deg, e_f = 0.5 Nm s) at 100 Hz unless stated.
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/recognize.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "dteach/core/error.hpp"
#include "dteach/core/units.hpp"
#include "signal.hpp"

namespace dteach::recognizer {
namespace {

using test::Signal;
constexpr int kJ4 = 3;  // joint 4, 0-based; c1 = 4 Nm

std::vector<Event> run(const Signal& s, const Params& p = {}) {
  auto ev = scoring::recognize(s.to_log(), p).events;
  if (std::getenv("DTEACH_TEST_VERBOSE"))
    for (auto& e : ev) std::printf("%s\n", describe(e).c_str());
  return ev;
}

TEST(Recognizer, CleanDoubleTapIsRecognizedWithItsNumbers) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  s.tap(1, 1.00, 3.0);  // joint 2 also feels it, but 3/8 < 10/4: joint 4 is the receptor
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  const Event& e = ev[0];
  EXPECT_TRUE(e.recognized);
  EXPECT_EQ(e.reason, Reason::none);
  EXPECT_EQ(e.joint, kJ4);
  EXPECT_NEAR(e.t_p1, 1.00, 1e-12);
  EXPECT_NEAR(e.p1, 10.0, 1e-12);  // the peak falls on a sample: sin(pi/2) = 1
  EXPECT_NEAR(e.ratio, 2.5, 1e-12);
  EXPECT_NEAR(e.c2, 9.9, 1e-12);
  EXPECT_NEAR(e.t_p2, 1.20, 1e-12);
  EXPECT_NEAR(e.p2, 10.0, 1e-12);
  EXPECT_NEAR(e.t_v, 0.20, 1e-12);
  EXPECT_NEAR(e.t_decided, 1.21, 1e-12);  // confirmed by the first lower sample
  // Excursion starts at the first sample above 4 Nm: 10 sin(pi (t - 0.985)/0.03) > 4 at 0.99.
  EXPECT_NEAR(e.t_start, 0.99, 1e-12);
  EXPECT_NEAR(e.int_v, 0.0, 1e-12);
  EXPECT_NEAR(e.int_f, 0.0, 1e-12);
}

TEST(Recognizer, SecondTapAt90msIsTooEarly) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.09, 10.0);
  const auto ev = run(s);
  ASSERT_GE(ev.size(), 1u);
  EXPECT_FALSE(ev[0].recognized);
  EXPECT_EQ(ev[0].reason, Reason::too_early);
  EXPECT_NEAR(ev[0].t_v, 0.09, 1e-12);
  EXPECT_NEAR(ev[0].p2, 10.0, 1e-12);
  EXPECT_EQ(ev.size(), 1u) << "the too-early tap must not start a candidate of its own";
}

TEST(Recognizer, SecondTapAt310msTimesOut) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.31, 10.0);
  const auto ev = run(s);
  // The late tap is already rising (5 Nm > c1 at 1.30 s) when t2 passes: it belongs to this
  // candidate's hold-off and does not start one of its own.
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, Reason::timeout);
  // Decided at the first sample with t - t_p1 >= t2 (1.30 s).
  EXPECT_NEAR(ev[0].t_decided, 1.30, 1e-12);
  EXPECT_TRUE(std::isnan(ev[0].p2));
}

TEST(Recognizer, TapWellAfterATimeoutStartsItsOwnCandidate) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.45, 10.0);  // 0.1 s of quiet after the timeout at 1.30 s ends the hold-off
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].reason, Reason::timeout);
  EXPECT_EQ(ev[1].reason, Reason::timeout);
  EXPECT_NEAR(ev[1].t_p1, 1.45, 1e-12);
}

TEST(Recognizer, IntervalExactlyT1OrT2IsOutsideTheOpenWindow) {
  // (t1, t2) is open (Table 1: t_v > t1, t_v < t2). 1.10 - 1.00 and 1.30 - 1.00 are not exactly
  // 0.1 and 0.3 in doubles; the outcome must not depend on that rounding.
  for (double base : {1.00, 2.37, 1234.56}) {
    Signal s = Signal::uniform(base + 2.0, 0.01);
    s.tap(kJ4, base, 10.0);
    s.tap(kJ4, base + 0.10, 10.0);
    auto ev = run(s);
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev[0].reason, Reason::too_early) << base;
    Signal l = Signal::uniform(base + 2.0, 0.01);
    l.tap(kJ4, base, 10.0);
    l.tap(kJ4, base + 0.30, 10.0);
    ev = run(l);
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev[0].reason, Reason::timeout) << base;
  }
}

TEST(Recognizer, SecondPeakJustAboveAndJustBelowC2) {
  for (double rel : {1.0 + 1e-6, 1.0 - 1e-6}) {
    Signal s = Signal::uniform(3.0, 0.01);
    s.tap(kJ4, 1.00, 10.0);
    s.tap(kJ4, 1.20, 0.99 * 10.0 * rel);
    const auto ev = run(s);
    ASSERT_EQ(ev.size(), 1u) << rel;
    if (rel > 1.0) {
      EXPECT_TRUE(ev[0].recognized);
    } else {
      EXPECT_EQ(ev[0].reason, Reason::second_peak_too_small);
      EXPECT_NEAR(ev[0].p2, 9.9 * rel, 1e-9);
      EXPECT_NEAR(ev[0].t_v, 0.20, 1e-12);
      EXPECT_NEAR(ev[0].t_decided, 1.30, 1e-12);  // waits for t2: a later tap could still come
    }
  }
}

TEST(Recognizer, ResonanceAfterOneTapIsNotASecondTap) {
  // 20 Nm tap then a 10 Hz, zeta = 0.05 ring of 15 Nm: |f| peaks every 50 ms, shrinking by
  // exp(-pi zeta / sqrt(1 - zeta^2)) = 0.855 each, so the spikes inside (0.1, 0.3) s reach about
  // 11 Nm: above c1 = 4 Nm but far below c2 = 19.8 Nm.
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 20.0, 0.02);
  s.resonance(kJ4, 1.01, 15.0, 10.0, 0.05);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, Reason::second_peak_too_small);
  EXPECT_GT(ev[0].p2, 4.0);
  EXPECT_LT(ev[0].p2, ev[0].c2);
  EXPECT_GT(ev[0].t_v, 0.1);
  EXPECT_LT(ev[0].t_v, 0.3);
}

TEST(Recognizer, DoubleTapWhileMovingIsRejectedAsMoving) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.constant_velocity(0, 0.2);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  const auto ev = run(s);
  ASSERT_GE(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, Reason::moving);
  // Window: the 10 intervals of 0.01 s before the excursion, 0.2 rad/s each -> 0.02 rad.
  EXPECT_NEAR(ev[0].int_v, units::rad_to_deg(0.02), 1e-9);
  EXPECT_NEAR(ev[0].t_decided, 1.01, 1e-12);
}

TEST(Recognizer, DoubleTapWhileLoadedIsRejectedAsLoaded) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.constant_force(0, 6.0);  // below c1_1 = 8 Nm, but 6 Nm x 0.1 s = 0.6 Nm s >= e_f
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  const auto ev = run(s);
  ASSERT_GE(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, Reason::loaded);
  EXPECT_NEAR(ev[0].int_f, 0.6, 1e-9);
  EXPECT_NEAR(ev[0].int_v, 0.0, 1e-12);
}

TEST(Recognizer, LoadJustUnderEfPasses) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.constant_force(0, 4.9);  // 0.49 Nm s < 0.5
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_TRUE(ev[0].recognized);
  EXPECT_NEAR(ev[0].int_f, 0.49, 1e-9);
}

TEST(Recognizer, TwoDoubleTapsInARow) {
  Signal s = Signal::uniform(4.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  s.tap(6, 2.50, 3.0);  // joint 7, c1 = 1 Nm
  s.tap(6, 2.65, 3.0);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_TRUE(ev[0].recognized);
  EXPECT_TRUE(ev[1].recognized);
  EXPECT_EQ(ev[1].joint, 6);
  EXPECT_NEAR(ev[1].t_v, 0.15, 1e-12);
}

TEST(Recognizer, SecondTapTailIsNotANewFirstTap) {
  // A ring after the second tap crosses c1 several times; the hold-off (R8) keeps it from
  // becoming a candidate, so exactly one event results.
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.20, 10.0);
  s.resonance(kJ4, 1.215, 7.0, 10.0, 0.05);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_TRUE(ev[0].recognized);
}

TEST(Recognizer, PushPlateauIsNeverADoubleTap) {
  // Trapezoid 0.2 s up, 1 s at 8 Nm with +-0.5 Nm noise, 0.2 s down on joint 4: many local maxima,
  // no dip below c1 between them.
  Signal s = Signal::uniform(4.0, 0.01);
  std::mt19937_64 rng(7);
  for (size_t i = 0; i < s.t.size(); ++i) {
    const double t = s.t[i];
    double v = 0.0;
    if (t > 1.0 && t < 1.2) v = 8.0 * (t - 1.0) / 0.2;
    if (t >= 1.2 && t <= 2.2) v = 8.0 + (static_cast<double>(rng() % 1001) / 1000.0 - 0.5);
    if (t > 2.2 && t < 2.4) v = 8.0 * (2.4 - t) / 0.2;
    s.f[i][kJ4] = v;
  }
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, Reason::timeout);
}

TEST(Recognizer, NonUniformTimestampsUseTheLogsOwnClock) {
  // dt between 7 and 13 ms; the window integral must be the rectangle sum over the intervals that
  // start within s of the last sample before the excursion, computed here independently.
  std::mt19937_64 rng(42);
  Signal s;
  double t = 0.0;
  while (t < 3.0) {
    s.t.push_back(t);
    t += 0.007 + 0.006 * static_cast<double>(rng() % 1000) / 1000.0;
  }
  s.dq.assign(s.t.size(), std::vector<double>(7, 0.0));
  s.f.assign(s.t.size(), std::vector<double>(7, 0.0));
  s.constant_velocity(2, 0.05);  // 0.05 rad/s x 0.1 s = 0.29 deg < e_v
  // Put the peaks exactly on samples so the expected peak times are known.
  const size_t i1 = 140, i2 = i1 + 25;
  const double tp1 = s.t[i1], tp2 = s.t[i2];
  s.tap(kJ4, tp1, 10.0, 0.02);
  s.tap(kJ4, tp2, 10.0, 0.02);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_TRUE(ev[0].recognized);
  EXPECT_DOUBLE_EQ(ev[0].t_p1, tp1);
  EXPECT_DOUBLE_EQ(ev[0].t_p2, tp2);
  EXPECT_DOUBLE_EQ(ev[0].t_v, tp2 - tp1);
  size_t start = 0;
  while (!(s.f[start][kJ4] > 4.0)) ++start;
  const double t_end = s.t[start - 1];
  double expect = 0.0;
  for (size_t j = start - 1; j >= 1 && t_end - s.t[j - 1] <= 0.1 + 1e-9; --j) {
    expect += 0.05 * (s.t[j] - s.t[j - 1]);
  }
  // Window sums are fixed point in units of 2^-40 (~1e-12): half a quantum per interval at most.
  EXPECT_NEAR(ev[0].int_v, units::rad_to_deg(expect), units::rad_to_deg(20 * kWindowQuantum));
  EXPECT_GT(expect, 0.05 * 0.09);  // the window really spans ~0.1 s of the jittered clock
}

TEST(Recognizer, SixDofAndSevenDof) {
  for (int dof : {6, 7}) {
    Signal s = Signal::uniform(3.0, 0.01, dof);
    s.tap(dof - 1, 1.00, 5.0);
    s.tap(dof - 1, 1.25, 5.0);
    Params p;
    p.c1.assign(static_cast<size_t>(dof), 2.0);
    const auto ev = run(s, p);
    ASSERT_EQ(ev.size(), 1u) << dof;
    EXPECT_TRUE(ev[0].recognized);
    EXPECT_EQ(ev[0].joint, dof - 1);
  }
  Signal s6 = Signal::uniform(1.0, 0.01, 6);
  EXPECT_THROW((void)run(s6, Params{}), ConfigError);  // Table 2 has 7 thresholds
}

TEST(Recognizer, ReceptorIsLargestRatioNotLargestTorque) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(0, 1.00, 12.0);  // joint 1: 12 / 8 = 1.5
  s.tap(6, 1.00, 2.0);   // joint 7: 2 / 1 = 2.0 -> receptor
  s.tap(0, 1.20, 12.0);
  s.tap(6, 1.20, 2.0);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].joint, 6);
  EXPECT_NEAR(ev[0].ratio, 2.0, 1e-12);
}

TEST(Recognizer, LogWithOnlyTauJIsRefusedWithAHint) {
  Signal s = Signal::uniform(1.0, 0.01);
  log::JointLog l = s.to_log();
  l.layout.set_channel(log::Channel::tau_J, true);
  l.samples[log::Channel::tau_J] = l.samples[log::Channel::tau_ext];
  l.layout.set_channel(log::Channel::tau_ext, false);
  l.samples[log::Channel::tau_ext].resize(0, 0);
  try {
    (void)scoring::recognize(l, Params{});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tau_ext"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tau_J"), std::string::npos) << e.what();
  }
}

TEST(Recognizer, DescribeNamesTheReasonAndNumbers) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.constant_force(0, 6.0);
  s.tap(kJ4, 1.00, 10.0);
  const auto ev = run(s);
  ASSERT_EQ(ev.size(), 1u);
  const std::string d = describe(ev[0]);
  EXPECT_NE(d.find("loaded"), std::string::npos) << d;
  EXPECT_NE(d.find("0.600"), std::string::npos) << d;
  EXPECT_NE(d.find("joint 4"), std::string::npos) << d;
}

TEST(Recognizer, SkipsNonIncreasingAndNonFiniteSamples) {
  Recognizer r(Params{}, 7);
  std::array<double, 7> z{};
  std::array<double, 7> nan{};
  nan[2] = std::nan("");
  EXPECT_FALSE(r.step({1.0, z, z}));
  EXPECT_FALSE(r.step({1.0, z, z}));  // same time
  EXPECT_FALSE(r.step({0.5, z, z}));  // backwards
  EXPECT_FALSE(r.step({1.1, z, nan}));
  EXPECT_EQ(r.state().skipped, 3u);
  EXPECT_EQ(r.state().samples, 1u);
}

// Found by fuzzing: a few large but finite intervals overflowed the int64 window sums (signed
// overflow is undefined; in practice the sum wrapped negative and the window looked quiet). Each
// interval here is ~1e150 Nm x 1 s; the s = 10 s window holds ~12 of them, each capped, so the sum
// must stay positive and far above e_f whatever the entry cap is.
TEST(Recognizer, HugeFiniteInputsCannotOverflowTheWindowSums) {
  Params p;
  p.s = 10.0;
  for (const double dt : {1.0, 1e-3}) {  // one entry per sample, and (1 kHz hint) merged ones
    Recognizer r(p, 7, 1.0);
    std::array<double, 7> big{};
    big.fill(1e150);  // squares stay finite: the sample is not skipped
    for (int i = 0; i < 40; ++i) static_cast<void>(r.step({i * dt, big, big}));
    EXPECT_GT(r.state().sum_f, 0) << "dt " << dt;
    EXPECT_GT(r.state().sum_v, 0) << "dt " << dt;
    EXPECT_GT(static_cast<double>(r.state().sum_f) * kWindowQuantum, 1e3 * p.e_f) << "dt " << dt;
  }
}

// The s-window holds ceil(s / min_dt_hint) + 2 entries: s = 0.1 s at 1e-9 s needs 100000002,
// past kMaxWindowEntries = 2^22 = 4194304.
TEST(Recognizer, ConstructorRefusesAWindowItCannotHold) {
  auto message = [](double min_dt_hint) {
    try {
      Recognizer r(Params{}, 7, min_dt_hint);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<constructed>");
  };
  EXPECT_EQ(message(0.0), "recognizer min_dt_hint = 0: must be a finite number > 0");
  EXPECT_EQ(message(1e-9),
            "recognizer parameter s = 0.1: over samples as close as min_dt_hint = 1e-09 s needs a "
            "window of 100000002 entries, more than 4194304; shorten s or raise min_dt_hint");
  EXPECT_EQ(message(1e-4), "<constructed>");
}

// The window is sized from the log's nominal_rate_hz: an absurd rate is the log's fault, and the
// message must say so (it used to be "recognizer window s / min_dt_hint needs 200000000002 entries").
TEST(Recognizer, ImplausibleNominalRateIsRefusedNamingTheField) {
  Signal s = Signal::uniform(1.0, 0.01);
  log::JointLog lg = s.to_log();
  lg.meta.nominal_rate_hz = 1e12;
  try {
    static_cast<void>(scoring::recognize(lg, Params{}));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("nominal_rate_hz = 1e+12 Hz"), std::string::npos) << m;
    EXPECT_NE(m.find("s = 0.1 s"), std::string::npos) << m;
  }
  lg.meta.nominal_rate_hz = 1000.0;  // a real rate still works
  EXPECT_NO_THROW(static_cast<void>(scoring::recognize(lg, Params{})));
}

}  // namespace
}  // namespace dteach::recognizer
