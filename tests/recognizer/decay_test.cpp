// The decay-aware second threshold (c2_mode decay, beyond the paper; docs/recognizer.md):
// its parameters in files and overrides, the ringing time constant from the transmission, and
// hand-computed signals where it must differ from, or agree with, the paper's constant rule.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/recognizer/report.hpp"
#include "dteach/scoring/recognize.hpp"
#include "signal.hpp"

namespace dteach::recognizer {
namespace {

using test::Signal;
constexpr int kJ4 = 3;  // joint 4, 0-based; c1 = 4 Nm
constexpr int kJ5 = 4;  // joint 5, 0-based; c1 = 2 Nm

std::vector<Event> run(const Signal& s, const Params& p) {
  return scoring::recognize(s.to_log(), p).events;
}

template <class Fn>
std::string error_of(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "<ok>";
}

Params decay(double a, double a_min, double tau_r) {
  Params p;
  p.c2_mode = C2Mode::decay;
  p.a = a;
  p.a_min = a_min;
  p.tau_r = tau_r;
  return p;
}

TEST(Decay, DefaultIsThePapersConstantRuleAndItsFileKeepsThePapersKeys) {
  const Params p;
  EXPECT_EQ(p.c2_mode, C2Mode::constant);
  const std::string yaml = to_yaml(p);
  EXPECT_EQ(yaml.find("c2_mode"), std::string::npos);
  EXPECT_EQ(yaml.find("a_min"), std::string::npos);
  EXPECT_EQ(yaml.find("tau_r"), std::string::npos);
}

TEST(Decay, FileRoundTripAndOverrides) {
  const Params p = decay(0.85, 0.31, 0.0779);
  const std::string yaml = to_yaml(p);
  EXPECT_NE(yaml.find("  c2_mode: decay"), std::string::npos);
  EXPECT_EQ(parse_params(yaml, "mem"), p);
  Params q;
  set_param(q, "c2_mode= decay ");
  set_param(q, "a=0.85");
  set_param(q, "a_min=0.31");
  set_param(q, "tau_r=0.0779");
  EXPECT_EQ(q, p);
  set_param(q, "c2_mode=constant");
  EXPECT_EQ(q.c2_mode, C2Mode::constant);
  EXPECT_EQ(parse_params("recognizer:\n  c2_mode: constant\n", "mem"), Params{});
}

TEST(Decay, EventListingNamesTheRuleOnlyWhenItIsDecay) {
  EXPECT_EQ(events_json({}, Params{}).find("c2_mode"), std::string::npos);
  const std::string j = events_json({}, decay(0.85, 0.31, 0.0779));
  EXPECT_NE(j.find("\"c2_mode\": \"decay\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"tau_r\": 0.0779"), std::string::npos) << j;
}

TEST(Decay, BadValuesAreLocatedOneLineErrors) {
  auto file = [](const std::string& text) {
    return error_of([&] { (void)parse_params(text, "file 'x.yaml'"); });
  };
  EXPECT_EQ(file("recognizer:\n  c2_mode: decaying\n"),
            "file 'x.yaml', line 2, column 12: recognizer.c2_mode: 'decaying' is not a mode "
            "(expected constant or decay)");
  EXPECT_EQ(file("recognizer:\n  c2_mode: [decay]\n"),
            "file 'x.yaml', line 2, column 12: recognizer.c2_mode: expected constant or decay, "
            "found a list");
  EXPECT_EQ(file("recognizer:\n  c2_mode: decay\n  a: 0.5\n  a_min: 0.6\n"),
            "file 'x.yaml', line 4, column 10: recognizer parameter a_min = 0.6: must be <= a = 0.5 "
            "in c2_mode decay "
            "(the floor of a)");
  EXPECT_EQ(file("recognizer:\n  c2_mode: decay\n  tau_r: 0\n"),
            "file 'x.yaml', line 3, column 10: recognizer parameter tau_r = 0: must be a finite "
            "number > 0");
  EXPECT_EQ(file("recognizer:\n  a_min: -1\n"),
            "file 'x.yaml', line 2, column 10: recognizer parameter a_min = -1: must be a finite "
            "number > 0");
  Params p;
  EXPECT_EQ(error_of([&] { set_param(p, "c2_mode=2"); }),
            "recognizer parameter c2_mode: '2' is not a mode (expected constant or decay)");
  EXPECT_EQ(p, Params{});
}

TEST(Decay, AdvisoryIsAboutTheFloorInDecayMode) {
  // a = 1.5 decays below p1 after tau_r ln 1.5 = 0.032 s at tau_r = 0.078 s: no warning; the
  // same a in constant mode, or a floor of 1, keeps c2 at p1 or above: warned.
  EXPECT_TRUE(advisories(decay(1.5, 0.3, 0.078)).empty());
  Params constant;
  constant.a = 1.5;
  EXPECT_EQ(advisories(constant).size(), 1u);
  const auto w = advisories(decay(1.5, 1.0, 0.078));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("a_min = 1 >= 1"), std::string::npos) << w[0];
}

TEST(Decay, TimeConstantFromTheTransmission) {
  // The Panda's joints 1-4 (calibration/panda.yaml): B = 0.3 kg m^2, K = 1e4 Nm/rad,
  // D = 7.7 Nm s/rad; the envelope exp(-zeta w_n t) has zeta w_n = D / (2 B) = 12.83 /s.
  EXPECT_NEAR(decay_time_constant(1e4, 7.7, 0.3), 0.6 / 7.7, 1e-15);  // 0.0779 s
  // Joints 5-7: B = 0.04, D = 1.5: 0.08 / 1.5 = 0.0533 s.
  EXPECT_NEAR(decay_time_constant(3e3, 1.5, 0.04), 0.08 / 1.5, 1e-15);
  // The same mode by its attenuation per period: zeta = 0.07 keeps
  // r = exp(-2 pi zeta / sqrt(1 - zeta^2)) per damped period T_d = 2 pi / (w_n sqrt(1 - zeta^2)),
  // and -T_d / ln r = 1 / (zeta w_n) again.
  const double wn = std::sqrt(1e4 / 0.3);
  const double zeta = 7.7 / (2 * std::sqrt(1e4 * 0.3));
  const double td = 2 * std::numbers::pi / (wn * std::sqrt(1 - zeta * zeta));
  const double r = std::exp(-2 * std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
  EXPECT_NEAR(decay_time_constant_from_attenuation(r, td), 0.6 / 7.7, 1e-12);
  EXPECT_EQ(error_of([] { (void)decay_time_constant(1e4, 0.0, 0.3); }),
            "transmission D = 0: must be a finite number > 0");
  EXPECT_NE(error_of([] { (void)decay_time_constant(1e4, 200.0, 0.3); }).find("zeta"),
            std::string::npos);  // 200 / (2 sqrt(3e3)) = 1.8: overdamped
  EXPECT_EQ(error_of([] { (void)decay_time_constant_from_attenuation(1.2, 0.03); }),
            "ringing attenuation = 1.2: must be in (0, 1)");
}

// A double tap whose second tap is 0.6 of the first, 0.3 s later (t2 widened to 0.4 s so that
// 0.3 s is inside the window). p1 = 10 Nm on joint 4 at t = 1.00 s, p2 = 6 Nm at 1.30 s (both
// on samples: sin(pi/2) = 1).
TEST(Decay, WeakLateSecondTapRejectedByTheConstantRuleAcceptedByDecay) {
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ4, 1.00, 10.0);
  s.tap(kJ4, 1.30, 6.0);
  Params constant;
  constant.a = 0.9;
  constant.t2 = 0.4;
  // Constant: c2 = 0.9 * 10 = 9 Nm > 6 Nm.
  const auto ec = run(s, constant);
  ASSERT_EQ(ec.size(), 1u);
  EXPECT_EQ(ec[0].reason, Reason::second_peak_too_small);
  EXPECT_NEAR(ec[0].c2, 9.0, 1e-12);
  EXPECT_NEAR(ec[0].p2, 6.0, 1e-12);
  // Decay, a = 0.9, tau_r = 0.5 s, a_min = 0.3: c2(0.3 s) = 10 max(0.3, 0.9 exp(-0.6))
  // = 10 max(0.3, 0.9 * 0.548812) = 4.9393 Nm < 6 Nm: recognized.
  Params d = decay(0.9, 0.3, 0.5);
  d.t2 = 0.4;
  const auto ed = run(s, d);
  ASSERT_EQ(ed.size(), 1u);
  EXPECT_TRUE(ed[0].recognized);
  EXPECT_NEAR(ed[0].c2, 4.93930, 1e-5);
  EXPECT_NEAR(ed[0].p2, 6.0, 1e-12);
  EXPECT_NEAR(ed[0].t_v, 0.3, 1e-12);
  // tau_r = 0.1 s: 0.9 exp(-3) = 0.0448 is under the floor, so c2 = a_min p1 = 3 Nm.
  Params floor = decay(0.9, 0.3, 0.1);
  floor.t2 = 0.4;
  const auto ef = run(s, floor);
  ASSERT_EQ(ef.size(), 1u);
  EXPECT_TRUE(ef[0].recognized);
  EXPECT_NEAR(ef[0].c2, 3.0, 1e-12);
  // a_min = 0.65 (c2 = 6.5 Nm > 6 Nm): the floor alone rejects it again.
  Params high = decay(0.9, 0.65, 0.1);
  high.t2 = 0.4;
  const auto eh = run(s, high);
  ASSERT_EQ(eh.size(), 1u);
  EXPECT_EQ(eh[0].reason, Reason::second_peak_too_small);
  EXPECT_NEAR(eh[0].c2, 6.5, 1e-12);
}

// One tap ringing at the worst attenuation `dteach identify` measures on the simulated Panda
// (docs/identification.md: 0.36-0.77 per period on joints 1-4 and 6): r = 0.77 at 29 Hz, i.e.
// zeta = -ln r / sqrt(4 pi^2 + ln^2 r) = 0.0416, and tau_r from the same two numbers:
// -(1 / 29 s) / ln 0.77 = 0.1319 s. On joint 5 (c1 = 2 Nm) the ringing's spikes, 8 Nm
// e^{-(t - 1.01) / 0.132 s}, stay over c1 well into (t1, t2) = (0.1, 0.3) s. Decay with
// a = 0.9 > 8.6 / 10 (the ringing's envelope at t_p1 relative to p1) keeps
// c2(t) = 10 max(0.3, 0.9 e^{-t_v / 0.132}) above the envelope 8.6 e^{-t_v / 0.132} everywhere,
// and the constant rule's c2 = 9 Nm above everything.
TEST(Decay, SingleTapRingingAtTheMeasuredAttenuationIsRejectedByBoth) {
  const double f = 29.0;
  const double r = 0.77;
  const double lr = std::log(r);
  const double zeta = -lr / std::sqrt(4 * std::numbers::pi * std::numbers::pi + lr * lr);
  Signal s = Signal::uniform(3.0, 0.01);
  s.tap(kJ5, 1.00, 10.0, 0.02);
  s.resonance(kJ5, 1.01, 8.0, f, zeta);
  Params constant;
  constant.a = 0.9;
  const double tau_r = decay_time_constant_from_attenuation(r, 1.0 / f);
  EXPECT_NEAR(tau_r, 0.1319, 1e-4);
  const Params d = decay(0.9, 0.3, tau_r);
  for (const Params& p : {constant, d}) {
    SCOPED_TRACE(std::string(to_string(p.c2_mode)));
    const auto ev = run(s, p);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_FALSE(ev[0].recognized);
    // Spikes over c1 inside (t1, t2) were tested, and the nearest to its threshold was below.
    EXPECT_EQ(ev[0].reason, Reason::second_peak_too_small);
    EXPECT_GT(ev[0].p2, 2.0);
    EXPECT_LT(ev[0].p2, ev[0].c2);
    // The reported c2 is the rule's value at that spike's t_v.
    const double want = p.c2_mode == C2Mode::constant
                            ? 9.0
                            : 10.0 * std::max(0.3, 0.9 * std::exp(-ev[0].t_v / tau_r));
    EXPECT_NEAR(ev[0].c2, want, 1e-9);
  }
}

// Two taps 0.06 s apart merged by the first one's ringing (joint 1 of log signals_006 of
// `dteach synth signals --config datasets/signals-generalization.yaml --seed 30000`, 75.28-75.47 s,
// rounded): |f| never falls below c1 = 3 Nm between the ringing spike at +0.02 s and the second
// tap at +0.06 s, so the second tap is never a second peak; the next spike, +8.2 Nm at +0.12 s,
// is. Decay, a = 0.712, a_min = 0.214, tau_r = 0.212 s (the 8-log decay fit of docs/tuning.md):
// the +0.02 s spike, 10.38 Nm, is under c2(0.02 s) = 20 * 0.712 * e^{-0.02 / 0.212} = 12.96 Nm
// (ringing); the second tap rises from 4.68 Nm to 17.75 Nm > c2(0.06 s) = 10.73 Nm before t1:
// too early. Before this rule the candidate went on to the +0.12 s spike, 8.20 Nm > c2(0.12 s)
// = 8.08 Nm, and fired: the false activation of the fresh logs. The constant rule keeps the
// paper's dip requirement: with a = 0.6 (c2 = 12 Nm) the merged second tap is never a peak, the
// spikes after the dip at +0.11 s are all under 12 Nm, and the largest inside (t1, t2), 8.20 Nm
// at +0.12 s, is what the rejection reports.
TEST(Decay, TapsMergedByRingingAreTooEarlyInDecayModeOnly) {
  Signal s = Signal::uniform(2.0, 0.01);
  const double trace[] = {-17.0, -20.0, -0.84, 10.38, -4.68, -6.98, -9.63, -17.75, -12.90, 11.25,
                          4.96,  -11.42, 1.91, 8.20, -5.67, -3.55, 6.31, -0.36, -4.83, 2.72};
  const std::size_t i0 = 100;  // t = 1.00 s
  for (std::size_t i = 0; i < std::size(trace); ++i) s.f[i0 + i][0] = trace[i];
  Params d = decay(0.712, 0.214, 0.212);
  d.c1[0] = 3.0;
  const auto ed = run(s, d);
  ASSERT_EQ(ed.size(), 1u);
  EXPECT_EQ(ed[0].reason, Reason::too_early);
  EXPECT_NEAR(ed[0].p1, 20.0, 1e-12);
  EXPECT_NEAR(ed[0].t_p1, 1.01, 1e-9);
  EXPECT_NEAR(ed[0].p2, 17.75, 1e-12);
  EXPECT_NEAR(ed[0].t_v, 0.06, 1e-9);
  EXPECT_NEAR(ed[0].c2, 20.0 * 0.712 * std::exp(-0.06 / 0.212), 1e-9);
  Params c;
  c.a = 0.6;
  c.c1[0] = 3.0;
  const auto ec = run(s, c);
  ASSERT_EQ(ec.size(), 1u);
  EXPECT_EQ(ec[0].reason, Reason::second_peak_too_small);
  EXPECT_NEAR(ec[0].p2, 8.20, 1e-12);
  EXPECT_NEAR(ec[0].t_v, 0.12, 1e-9);
}

}  // namespace
}  // namespace dteach::recognizer
