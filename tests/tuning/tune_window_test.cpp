// dip and s tuned by the exact grid stage (docs/tuning.md, "dip and s"): on hand-built logs whose
// feasible interval of s (and of dip) follows from the recognizer's rules by hand, the tuned value
// lands inside it, at the place computed by hand; the new options and fixes are validated.
#include "tune_window.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/tuning/tune.hpp"
#include "tune_run.hpp"

namespace dteach::tuning {
namespace {

/// A triangle (peak / 2, peak, peak / 2) on joint 1 peaking at sample `at`.
void tap(log::JointLog& l, int at, double peak) {
  auto& f = l.samples[log::Channel::tau_ext];
  f(at - 1, 0) = peak / 2;
  f(at, 0) = peak;
  f(at + 1, 0) = peak / 2;
}

/// 2 joints, 100 Hz, 5 s, locked throughout, everything 0 but what the caller adds.
log::JointLog quiet_log(const std::string& name) {
  log::JointLog l;
  l.meta.name = name;
  l.meta.dof = 2;
  l.meta.nominal_rate_hz = 100;
  l.layout.dof = 2;
  l.layout.set_channel(log::Channel::tau_ext, true);
  l.layout.has_state = true;
  l.samples.resize(l.layout, 501);
  for (log::Index k = 0; k < 501; ++k) {
    l.samples.t[k] = 0.01 * static_cast<double>(k);
    l.samples[log::Channel::q].row(k).setZero();
    l.samples[log::Channel::dq].row(k).setZero();
    l.samples[log::Channel::tau_ext].row(k).setZero();
    l.samples.state[k] = static_cast<int>(log::BehaviorState::locked);
  }
  return l;
}

/// The window's feasible s is [0.06, 0.09] s, by R2 (the window holds the intervals (t_{j-1},
/// t_j] with t_{j-1} >= t_last - s, t_last the sample before the excursion; sample j adds
/// |dq_j| * 0.01 s). Joint 1 moves at 0.5 rad/s: one sample adds 0.005 rad = 0.2865 deg, two
/// 0.573 deg, over e_v = 0.5 deg.
/// - A double tap at 1.00 s (excursion from sample 99, t_last = 0.98 s) after motion that ends
///   at sample 90: s >= 0.10 takes samples 89 and 90 (moving: a miss), s <= 0.09 at most one.
/// - A double tap at 3.10 s (t_last = 3.08 s) during motion that ends at sample 304, labelled
///   teaching: s >= 0.06 takes samples 303 and 304 (moving: rejected), s = 0.05 only 304 (a
///   false activation while locked).
log::JointLog s_log(const std::string& name) {
  log::JointLog l = quiet_log(name);
  auto& dq = l.samples[log::Channel::dq];
  for (int k = 70; k <= 90; ++k) dq(k, 0) = 0.5;
  for (int k = 280; k <= 304; ++k) dq(k, 0) = 0.5;
  tap(l, 100, 6.0);
  tap(l, 120, 4.8);
  tap(l, 310, 6.0);
  tap(l, 330, 4.8);
  l.labels.push_back({log::LabelKind::double_tap, 0.95, 1.3, 1});
  l.labels.push_back({log::LabelKind::teaching, 2.7, 3.5, 1});
  return l;
}

/// The feasible dip is [0.55, 0.8] on the 0.05 grid (R5: between the peaks |f_1| must fall
/// strictly below dip * c1_1 = dip Nm):
/// - a double tap at 1.00 s whose valley is 0.5 Nm (samples 102-118): dip <= 0.5 never dips
///   (a miss);
/// - a push at 3.00 s, two maxima with a 0.8 Nm valley between: dip > 0.8 takes it for two taps
///   (a false activation while locked).
log::JointLog dip_log(const std::string& name) {
  log::JointLog l = quiet_log(name);
  auto& f = l.samples[log::Channel::tau_ext];
  tap(l, 100, 6.0);
  for (int k = 102; k <= 118; ++k) f(k, 0) = 0.5;
  tap(l, 120, 4.8);
  tap(l, 300, 6.0);
  for (int k = 302; k <= 318; ++k) f(k, 0) = 0.8;
  tap(l, 320, 4.8);
  l.labels.push_back({log::LabelKind::double_tap, 0.95, 1.3, 1});
  l.labels.push_back({log::LabelKind::push, 2.95, 3.3, 1});
  return l;
}

/// Everything but dip and s held; c1 = 1 Nm, a = 0.5 (c2 = 3 Nm < 4.8 Nm), t1, t2 = 0.1, 0.3 s.
TuneOptions window_only(const char* held) {
  TuneOptions o;
  o.prior.c1 = {1, 1};
  o.prior.a = 0.5;
  o.prior.e_v = 0.5;
  o.prior.e_f = 0.07;
  o.tune_window = true;
  o.fixed = parse_fixed(std::string("c1,a,t1,t2,e_v,e_f,") + held);
  return o;
}

TEST(TuneWindow, SampleRateGrid) {
  const std::vector<log::JointLog> logs = {s_log("x")};
  EXPECT_DOUBLE_EQ(detail::sample_period(logs), 0.01);
  TuneOptions o = window_only("dip");
  const detail::WindowGrid g = detail::make_window_grid(o, detail::fixed_prior(o), 0.01);
  ASSERT_EQ(g.s.size(), 16U);  // 0.05, 0.06, ..., 0.2
  EXPECT_EQ(g.s.front(), 0.05);
  EXPECT_EQ(g.s[2], 0.07);  // printed as the decimal it stands for
  EXPECT_EQ(g.s.back(), 0.2);
  ASSERT_EQ(g.dip.size(), 1U);  // held
  o = window_only("s");
  const detail::WindowGrid d = detail::make_window_grid(o, detail::fixed_prior(o), 0.01);
  ASSERT_EQ(d.dip.size(), 15U);  // 0.3, 0.35, ..., 1
  EXPECT_EQ(d.dip.front(), 0.3);
  EXPECT_EQ(d.dip[8], 0.7);
  // A 1 kHz log: 151 samples in the range, so the step is a multiple of the period, 10 ms.
  const detail::WindowGrid k = detail::make_window_grid(window_only("dip"), o.prior, 0.001);
  EXPECT_EQ(k.s.size(), 16U);
}

TEST(TuneWindow, ShorterSRecoversTheTapThePriorWindowRejects) {
  const TuneData data = make_data({s_log("a"), s_log("b")});
  TuneOptions o = window_only("dip");
  const std::vector<std::size_t> all = {0};
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, all, p, o);
  };
  // Premises, by hand (see s_log): the prior s = 0.1 misses the tap, 0.06..0.09 are perfect,
  // 0.05 fires in the teaching.
  const recognizer::Params prior = detail::fixed_prior(o);
  ASSERT_EQ(prior.s, 0.1);
  auto at = [&](double s) { return exact(detail::with_window(o, prior, s, prior.dip)); };
  ASSERT_EQ(at(0.1).total.fn, 1);
  ASSERT_EQ(at(0.1).total.fp, 0);
  for (double s : {0.06, 0.07, 0.08, 0.09}) {
    EXPECT_EQ(at(s).total.tp, 1) << s;
    EXPECT_EQ(at(s).total.fp, 0) << s;
  }
  ASSERT_EQ(at(0.05).fa_locked, 1);

  const detail::WindowGrid g = detail::make_window_grid(o, prior, 0.01);
  // Without centring: the perfect value nearest the prior's 0.1.
  const detail::WindowResult r0 = detail::search_window(o, g, prior, at(0.1), exact, false, false);
  EXPECT_EQ(r0.params.s, 0.09);
  EXPECT_EQ(r0.evaluations, 15);  // 16 grid values, the prior's known
  // Centred: 0.75 of the run [0.06, 0.09] (grid indices 1..4) from its permissive (short)
  // end: index 1 + 0.75 * 3 = 3.25 -> 3, s = 0.08.
  const detail::WindowResult r = detail::search_window(o, g, prior, at(0.1), exact, true, false);
  EXPECT_EQ(r.params.s, 0.08);
  EXPECT_EQ(r.metrics.total.fn, 0);

  // Nothing better than a start at the run's edge (0.09): it stays, unless the margin may centre
  // it there (the tuner beat the prior), which moves it to the same 0.08.
  const recognizer::Params edge = detail::with_window(o, prior, 0.09, prior.dip);
  EXPECT_EQ(detail::search_window(o, g, edge, at(0.09), exact, true, false).params.s, 0.09);
  EXPECT_EQ(detail::search_window(o, g, edge, at(0.09), exact, true, true).params.s, 0.08);
  EXPECT_EQ(detail::search_window(o, g, edge, at(0.09), exact, false, true).params.s, 0.09);

  // End to end (one log each side of the split): the report shows s and its margin.
  const TuneSummary sum = Tune(o, data);
  EXPECT_EQ(sum.status, Status::ok);
  EXPECT_GE(sum.tuned.s, 0.06);
  EXPECT_LE(sum.tuned.s, 0.09);
  EXPECT_EQ(sum.tuned.s, 0.08);
  EXPECT_EQ(sum.tuned.e_v, 0.5);  // held: not scaled with s
  EXPECT_EQ(sum.tuned_val.total.fn, 0);
  EXPECT_TRUE(sum.window_applied);
  EXPECT_EQ(sum.window_before.total.fn, 1);
  EXPECT_TRUE(sum.stages.empty());  // nothing for the surrogate
  ASSERT_EQ(sum.margins.size(), 1U);
  EXPECT_EQ(sum.margins[0].name, "s");
  EXPECT_EQ(sum.margins[0].before, 0.1);
  EXPECT_EQ(sum.margins[0].fails_below, 0.05);
  EXPECT_EQ(sum.margins[0].fails_above, 0.1);
  const std::string report = sum.full_report();
  EXPECT_NE(report.find(", s 0.08 s, dip 1\n"), std::string::npos) << report;
  EXPECT_NE(report.find("s 0.08 s: 0.03 s below, 0.02 s above (below lets more through)"),
            std::string::npos)
      << report;
}

TEST(TuneWindow, TheResultLiesInTheRangeSearched) {
  // A prior s outside --s-range stayed the result when no grid value beat it, and a range with
  // no multiple of the sample period searched nothing: either way s was outside the range asked.
  const TuneData data = make_data({s_log("a"), s_log("b")});
  TuneOptions o = window_only("dip");
  o.s_range = {0.12, 0.2};
  const std::vector<std::size_t> all = {0};
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, all, p, o);
  };
  const recognizer::Params prior = detail::fixed_prior(o);
  ASSERT_EQ(prior.s, 0.1);
  const detail::WindowGrid g = detail::make_window_grid(o, prior, 0.01);
  ASSERT_EQ(g.s.front(), 0.12);
  const Metrics start = exact(prior);
  for (bool centre : {false, true}) {
    const detail::WindowResult r = detail::search_window(o, g, prior, start, exact, centre, false);
    EXPECT_GE(r.params.s, 0.12) << centre;
    EXPECT_LE(r.params.s, 0.2) << centre;
  }
  o.s_range = {0.001, 0.002};
  try {
    (void)detail::make_window_grid(o, prior, 0.01);
    ADD_FAILURE() << "a range without a multiple of the sample period was searched";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "tune option s_range = [0.001, 0.002] s: holds no multiple of the logs' sample "
              "period (0.01 s), so no window s can be searched");
  }
}

TEST(TuneWindow, DipSeparatesTheTapsFromThePush) {
  const TuneData data = make_data({dip_log("a"), dip_log("b")});
  const TuneOptions o = window_only("s");
  const std::vector<std::size_t> all = {0};
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, all, p, o);
  };
  const recognizer::Params prior = detail::fixed_prior(o);
  auto at = [&](double dip) { return exact(detail::with_window(o, prior, prior.s, dip)); };
  ASSERT_EQ(at(1.0).fa_locked, 1);  // the prior dip = 1 takes the push for two taps
  ASSERT_EQ(at(0.5).total.fn, 1);   // ... and 0.5 never dips between the double tap's peaks
  for (double d : {0.55, 0.6, 0.7, 0.8}) {
    EXPECT_EQ(at(d).total.tp, 1) << d;
    EXPECT_EQ(at(d).total.fp, 0) << d;
  }
  const detail::WindowGrid g = detail::make_window_grid(o, prior, 0.01);
  EXPECT_EQ(detail::search_window(o, g, prior, at(1.0), exact, false, false).params.dip, 0.8);
  // Centred: the run [0.55, 0.8] is grid indices 5..10; raising dip lets more through, so 0.75
  // of the way from 10 down: 10 - 3.75 = 6.25 -> 6, dip 0.6.
  const TuneSummary sum = Tune(o, data);
  EXPECT_EQ(sum.tuned.dip, 0.6);
  EXPECT_EQ(sum.tuned_val.total.tp, 1);
  EXPECT_EQ(sum.tuned_val.total.fp, 0);
  ASSERT_EQ(sum.margins.size(), 1U);
  EXPECT_EQ(sum.margins[0].fails_below, 0.5);
  EXPECT_EQ(sum.margins[0].fails_above, 0.85);
  EXPECT_TRUE(sum.margins[0].permissive_above);
}

TEST(TuneWindow, FixedWindowAndOffStageChangeNothing) {
  const TuneData data = make_data({s_log("a"), s_log("b")});
  TuneOptions o = window_only("dip,s");
  EXPECT_THROW(
      {
        try {
          (void)Tune(o, data);
        } catch (const ConfigError& e) {
          EXPECT_STREQ(e.what(),
                       "tune option fixed: every parameter (c1, a, t1, t2, e_v, e_f, dip, s) is "
                       "fixed: nothing to tune");
          throw;
        }
      },
      ConfigError);
  // s held at a value: the grid is that value alone.
  o.fixed = parse_fixed("c1,a,t1,t2,e_v,s=0.08");
  const detail::WindowGrid g = detail::make_window_grid(o, detail::fixed_prior(o), 0.01);
  ASSERT_EQ(g.s.size(), 1U);
  EXPECT_EQ(g.s[0], 0.08);
}

std::string validate_message(const TuneOptions& o) {
  try {
    o.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TuneWindow, BadBoundsAndFixesAreRefused) {
  TuneOptions o;
  o.tune_window = true;
  o.dip_range = {0.3, 1.5};
  EXPECT_EQ(validate_message(o), "tune option dip_range.hi = 1.5: must be <= 1 (dip is in (0, 1])");
  o.dip_range = {0.0, 1.0};
  EXPECT_EQ(validate_message(o),
            "tune option dip_range = [0, 1]: must be finite with 0 < lo < hi");
  o.dip_range = {0.3, 1.0};
  o.s_range = {0.2, 0.05};
  EXPECT_EQ(validate_message(o),
            "tune option s_range = [0.2, 0.05]: must be finite with 0 < lo < hi");
  o.s_range = {0.05, 0.2};
  o.fixed = parse_fixed("s=0.5");
  EXPECT_EQ(validate_message(o), "tune option s (fixed) = 0.5: must be in s_range = [0.05, 0.2]");
  o.fixed = parse_fixed("dip=0.2");
  EXPECT_EQ(validate_message(o),
            "tune option dip (fixed) = 0.2: must be in dip_range = [0.3, 1]");
  o.fixed = parse_fixed("dip,s,a_min");
  EXPECT_EQ(validate_message(o), "");
}

/// --fix a_min in c2_mode decay holds the floor itself: a moves, a_min stays, a >= a_min.
TEST(TuneWindow, HeldFloorStaysInDecayMode) {
  TuneOptions o = window_only("dip");
  o.tune_window = false;
  o.prior.c2_mode = recognizer::C2Mode::decay;
  o.prior.a_min = 0.3;
  o.fixed = parse_fixed("c1,t1,t2,e_v,e_f,a_min");
  const Space space = make_space(o, 2);
  const auto d = static_cast<std::size_t>(space.dof);
  EXPECT_TRUE(space.fixed[d + 5]);
  EXPECT_FALSE(space.fixed[d]);
  EXPECT_DOUBLE_EQ(space.lower[d], std::log(0.3));  // a's box starts at the floor
  std::vector<double> x = space.origin;
  x[d] = std::log(0.9);
  const recognizer::Params p = space.to_params(x, detail::fixed_prior(o));
  EXPECT_EQ(p.a_min, 0.3);
  EXPECT_DOUBLE_EQ(p.a, 0.9);
  x[d] = space.lower[d];
  EXPECT_GE(space.to_params(x, detail::fixed_prior(o)).a, 0.3);
  // The floor above a's box leaves no a >= a_min.
  o.prior.a = 1.5;
  o.prior.a_min = 1.5;
  o.a_range = {0.1, 1.2};
  EXPECT_EQ(validate_message(o),
            "tune option a_min (fixed) = 1.5: must be <= a_range.hi = 1.2 so that an a >= a_min "
            "remains");
}

}  // namespace
}  // namespace dteach::tuning
