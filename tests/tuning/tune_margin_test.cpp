// The safe-margin stage (docs/tuning.md, "Safe margin"): on a hand-built log whose feasible
// interval of `a` is known, it moves `a` from the edge to the point computed by hand; on
// generated logs it never worsens the exact training result; its output does not depend on the
// thread count.
#include "tune_margin.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dteach/core/error.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_search.hpp"
#include "tune_run.hpp"

namespace dteach::tuning {
namespace {

/// A 6 Nm triangle (3, 6, 3 Nm) on joint 1 peaking at sample `at`.
void tap(log::JointLog& l, int at, double peak) {
  auto& f = l.samples[log::Channel::tau_ext];
  f(at - 1, 0) = peak / 2;
  f(at, 0) = peak;
  f(at + 1, 0) = peak / 2;
}

/// 2 joints, 100 Hz, 6 s, locked throughout, dq = 0.01 rad/s on joint 1 (0.057 deg over s).
/// A double tap at 1.00 s (p1 = 6 Nm) whose second tap is 4.8 Nm at 1.20 s, and a single tap at
/// 3.00 s (6 Nm) whose ringing peak is 1.8 Nm at 3.20 s, both after a dip to 0 and inside
/// (t1, t2) = (0.1, 0.3) s. With c1 = 1 Nm (dip * c1 = 1 Nm under both), c2 = 6 a: the double
/// tap is recognized when 6 a <= 4.8 and the ringing fires when 6 a <= 1.8, so the exact
/// training result is perfect exactly for a in (0.3, 0.8].
log::JointLog hand_log() {
  log::JointLog l;
  l.meta.name = "margin";
  l.meta.dof = 2;
  l.meta.nominal_rate_hz = 100;
  l.layout.dof = 2;
  l.layout.set_channel(log::Channel::tau_ext, true);
  l.layout.has_state = true;
  l.samples.resize(l.layout, 601);
  for (log::Index k = 0; k < 601; ++k) {
    l.samples.t[k] = 0.01 * static_cast<double>(k);
    l.samples[log::Channel::q].row(k).setZero();
    l.samples[log::Channel::dq](k, 0) = 0.01;
    l.samples[log::Channel::dq](k, 1) = 0.0;
    l.samples[log::Channel::tau_ext].row(k).setZero();
    l.samples.state[k] = static_cast<int>(log::BehaviorState::locked);
  }
  tap(l, 100, 6.0);
  tap(l, 120, 4.8);
  tap(l, 300, 6.0);
  tap(l, 320, 1.8);
  l.labels.push_back({log::LabelKind::double_tap, 0.95, 1.3, 1});
  l.labels.push_back({log::LabelKind::single_tap, 2.95, 3.3, 1});
  return l;
}

/// Everything but `a` held; the box of `a` is the default [0.1, 1.5].
TuneOptions only_a() {
  TuneOptions o;
  o.prior.c1 = {1, 1};
  o.prior.e_v = 0.5;
  o.prior.e_f = 0.07;
  o.fixed = parse_fixed("c1,t1,t2,e_v,e_f");
  return o;
}

TEST(TuneMargin, MovesAFromTheEdgeToTheHandComputedInteriorPoint) {
  const TuneData data = make_data({hand_log()});
  const TuneOptions o = only_a();
  const Space space = make_space(o, 2);
  const std::vector<std::size_t> all = {0};
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, all, p, o);
  };
  recognizer::Params edge = detail::fixed_prior(o);
  edge.a = 0.3005;  // just above the ringing: 6 a = 1.803 Nm > 1.8 Nm
  const Metrics m0 = exact(edge);
  ASSERT_EQ(m0.total.tp, 1);  // premise: the edge is a perfect training result
  ASSERT_EQ(m0.total.fp, 0);
  ASSERT_EQ(m0.total.fn, 0);
  recognizer::Params low = edge;
  low.a = 0.2995;
  ASSERT_EQ(exact(low).fa_locked, 1);  // ... right at the ringing
  recognizer::Params high = edge;
  high.a = 0.8005;
  ASSERT_EQ(exact(high).total.fn, 1);  // ... and the second tap bounds it above

  detail::MarginOptions mo;
  mo.fraction = 0.75;
  const detail::MarginResult r = detail::centre_thresholds(space, edge, m0, exact, mo);
  // 75 % of the log width from the permissive edge 0.3 towards 0.8:
  // exp(0.25 log 0.3 + 0.75 log 0.8) = 0.3^0.25 * 0.8^0.75 = 0.740083 * 0.845897 = 0.626032.
  EXPECT_NEAR(r.params.a, 0.626032, 0.626032 * 2e-3);
  EXPECT_TRUE(detail::same_counts(r.metrics, m0));
  ASSERT_EQ(r.margins.size(), 1U);
  const ThresholdMargin& a = r.margins[0];
  EXPECT_EQ(a.name, "a");
  EXPECT_DOUBLE_EQ(a.before, 0.3005);
  EXPECT_EQ(a.value, r.params.a);
  EXPECT_FALSE(a.permissive_above);
  // The failing values found by bisection lie within the 0.1 % tolerance outside the edges.
  EXPECT_NEAR(a.fails_below, 0.3, 0.3 * 1.5e-3);
  EXPECT_LE(a.fails_below, 0.3);
  EXPECT_NEAR(a.fails_above, 0.8, 0.8 * 1.5e-3);
  EXPECT_GT(a.fails_above, 0.8);
  EXPECT_NEAR(a.margin_below(), 0.626032 - 0.3, 2e-3);
  EXPECT_NEAR(a.margin_above(), 0.8 - 0.626032, 2e-3);
  // The other fraction puts it elsewhere: the middle (0.5) is the geometric mean sqrt(0.24).
  mo.fraction = 0.5;
  EXPECT_NEAR(detail::centre_thresholds(space, edge, m0, exact, mo).params.a, std::sqrt(0.24),
              std::sqrt(0.24) * 2e-3);
}

/// A coordinate whose interval the data does not bound on both sides stays: the box edge is not
/// data. Without the single tap, nothing fails below a (down to the box's 0.1).
TEST(TuneMargin, AnIntervalOpenOnOneSideLeavesTheThresholdWhereItIs) {
  log::JointLog l = hand_log();
  l.samples[log::Channel::tau_ext].setZero();
  tap(l, 100, 6.0);
  tap(l, 120, 4.8);
  l.labels.pop_back();
  const TuneData data = make_data({l});
  const TuneOptions o = only_a();
  const std::vector<std::size_t> all = {0};
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, all, p, o);
  };
  recognizer::Params start = detail::fixed_prior(o);
  start.a = 0.3005;
  const detail::MarginResult r =
      detail::centre_thresholds(make_space(o, 2), start, exact(start), exact, {});
  EXPECT_EQ(r.params.a, 0.3005);
  ASSERT_EQ(r.margins.size(), 1U);
  EXPECT_TRUE(std::isnan(r.margins[0].fails_below));
  EXPECT_NEAR(r.margins[0].fails_above, 0.8, 0.8 * 1.5e-3);
}

/// When a round moves nothing, the final margins are that round's measurements: the stage
/// evaluates each free coordinate's line once, not again for the report. Counted on the open
/// interval above (a from 0.3005, log coordinate, box [0.1, 1.5], first step 0.01 doubling,
/// bisection to 1e-3): downwards log(0.3005) - 0.01 ... - 0.64 and then the box edge, 8 results
/// that hold; upwards + 0.01 ... + 0.64 hold and + 1.28 (a = 1.08 > 0.8) fails, 8; bisecting that
/// 0.64 step to 1e-3 takes 10 (0.64 / 2^10 = 6.25e-4). Nothing bounded on both sides moves, so
/// the stage ends after its first round: 26 evaluations (52 with a repeated sweep).
TEST(TuneMargin, AFinalSweepAfterARoundWithoutMovesRepeatsNoEvaluation) {
  log::JointLog l = hand_log();
  l.samples[log::Channel::tau_ext].setZero();
  tap(l, 100, 6.0);
  tap(l, 120, 4.8);
  l.labels.pop_back();
  const TuneData data = make_data({l});
  const TuneOptions o = only_a();
  const std::vector<std::size_t> all = {0};
  long long calls = 0;
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    ++calls;
    return evaluate(data, all, p, o);
  };
  recognizer::Params start = detail::fixed_prior(o);
  start.a = 0.3005;
  const Metrics m0 = exact(start);
  calls = 0;
  detail::MarginOptions mo;
  mo.rounds = 3;
  const detail::MarginResult r = detail::centre_thresholds(make_space(o, 2), start, m0, exact, mo);
  EXPECT_EQ(r.params.a, 0.3005);  // premise: nothing moved
  EXPECT_EQ(calls, 26);
  EXPECT_EQ(r.evaluations, calls);
  ASSERT_EQ(r.margins.size(), 1U);  // the reused measurement is still reported
  EXPECT_TRUE(std::isnan(r.margins[0].fails_below));
  EXPECT_NEAR(r.margins[0].fails_above, 0.8, 0.8 * 1.5e-3);
}

/// Generated logs of one seed (two 40 s logs).
TuneData generated(std::uint64_t seed) {
  sim::SignalOptions so;
  so.seed = seed;
  so.logs = 2;
  so.duration_s = 40.0;
  sim::SignalSummary s = sim::GenerateSignals(so);
  EXPECT_TRUE(s.ok()) << s.message;
  return make_data(std::move(s.logs));
}

TuneOptions small_options() {
  TuneOptions o;
  o.fixed = parse_fixed("t1,t2");
  o.val_fraction = 0.5;
  o.seed = 3;
  o.starts = 1;
  o.temperatures = {0.3, 0.05};
  return o;
}

/// Property over a few random sets: the margin stage starts from the surrogate stages' result
/// (the same as with the stage off) and never ends with a worse exact training result; what it
/// reports is what the real recognizer gives for the tuned parameters.
TEST(TuneMargin, NeverWorsensTheExactTrainingResult) {
  int moved = 0;
  for (std::uint64_t seed : {21U, 22U, 23U}) {
    const TuneData data = generated(seed);
    TuneOptions o = small_options();
    o.margin = false;
    const TuneSummary off = Tune(o, data);
    o.margin = true;
    const TuneSummary on = Tune(o, data);
    if (off.status != Status::ok) {
      EXPECT_FALSE(on.margin_applied) << seed;
      continue;
    }
    ASSERT_TRUE(on.margin_applied) << seed;
    EXPECT_TRUE(detail::same_counts(on.margin_before, off.tuned_train)) << seed;
    EXPECT_TRUE(detail::not_worse(on.tuned_train, off.tuned_train)) << seed;
    EXPECT_LE(on.tuned_train.cost, off.tuned_train.cost) << seed;
    const Split split = make_split(data.logs.size(), o.val_fraction, o.seed);
    EXPECT_TRUE(detail::same_counts(evaluate(data, split.train, on.tuned, o), on.tuned_train))
        << seed;
    for (const ThresholdMargin& m : on.margins) {
      // Every reported failing value lies outside the reported value, on its own side.
      if (!std::isnan(m.fails_below)) {
        EXPECT_GT(m.margin_below(), 0.0) << seed << " " << m.name;
      }
      if (!std::isnan(m.fails_above)) {
        EXPECT_GT(m.margin_above(), 0.0) << seed << " " << m.name;
      }
      moved += m.value != m.before ? 1 : 0;
    }
    EXPECT_GT(on.margin_evaluations, 0) << seed;
    EXPECT_EQ(on.exact_evaluations, off.exact_evaluations) << seed;
  }
  EXPECT_GT(moved, 0);  // premise: the stage did move something in these sets
}

TEST(TuneMargin, OneAndTwoThreadsGiveTheSameBits) {
  const TuneData data = generated(21);
  TuneOptions o = small_options();
  o.threads = 1;
  const TuneSummary one = Tune(o, data);
  ASSERT_TRUE(one.margin_applied);
  o.threads = 2;
  const TuneSummary two = Tune(o, data);
  const Provenance prov{"dteach tune test", ""};
  EXPECT_EQ(calibration_yaml(two, data, prov), calibration_yaml(one, data, prov));
  EXPECT_EQ(report_json(two, nullptr), report_json(one, nullptr));
  EXPECT_EQ(two.tuned, one.tuned);
  EXPECT_EQ(two.margin_evaluations, one.margin_evaluations);
}

TEST(TuneMargin, OptionsAreValidated) {
  TuneOptions o;
  o.margin_fraction = 1.0;
  EXPECT_THROW(o.validate(), ConfigError);
  o.margin_fraction = 0.75;
  o.margin_rounds = 0;
  EXPECT_THROW(o.validate(), ConfigError);
}

}  // namespace
}  // namespace dteach::tuning
