// Tune()'s run: the same bits for any thread count, and the rule that drops duplicate starts
// (docs/tuning.md, "Duplicate starts", "Threads").
#include "tune_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_search.hpp"

namespace dteach::tuning {
namespace {

/// Four 60 s logs of the signal-level generator (seed 11).
const TuneData& sim_data() {
  static const TuneData data = [] {
    sim::SignalOptions o;
    o.seed = 11;
    o.logs = 4;
    o.duration_s = 60.0;
    sim::SignalSummary s = sim::GenerateSignals(o);
    EXPECT_TRUE(s.ok()) << s.message;
    return make_data(std::move(s.logs));
  }();
  return data;
}

TuneOptions small_options() {
  TuneOptions o;
  o.fixed = parse_fixed("t1,t2");
  o.val_fraction = 0.25;
  o.seed = 5;
  o.starts = 3;
  o.temperatures = {0.3, 0.1};
  return o;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(TuneRun, OneTwoAndThreeThreadsGiveTheSameBits) {
  TuneOptions o = small_options();
  o.threads = 1;
  const TuneSummary one = Tune(o, sim_data());
  const Provenance prov{"dteach tune test", ""};
  const std::string yaml = calibration_yaml(one, sim_data(), prov);
  const std::string json = report_json(one, nullptr);
  for (int threads : {2, 3}) {
    o.threads = threads;
    const TuneSummary many = Tune(o, sim_data());
    EXPECT_EQ(calibration_yaml(many, sim_data(), prov), yaml) << threads << " threads";
    EXPECT_EQ(report_json(many, nullptr), json) << threads << " threads";
    // The surrogate costs are in neither file: compare every stage's bits as well.
    ASSERT_EQ(many.stages.size(), one.stages.size());
    for (std::size_t i = 0; i < one.stages.size(); ++i) {
      EXPECT_TRUE(same_bits(many.stages[i].surrogate_final, one.stages[i].surrogate_final)) << i;
      EXPECT_TRUE(same_bits(many.stages[i].surrogate_initial, one.stages[i].surrogate_initial))
          << i;
      EXPECT_EQ(many.stages[i].params, one.stages[i].params) << i;
    }
  }
}

/// Dropping duplicates only skips work: the calibration is the one every start running every
/// temperature finds (here the random starts converge onto the prior's start, so they go).
TEST(TuneRun, DroppingDuplicatesKeepsTheResultOfTheFullRun) {
  TuneOptions o = small_options();
  o.dedup_tolerance = 0.0;
  const TuneSummary full = Tune(o, sim_data());
  o.dedup_tolerance = 0.1;
  const TuneSummary dedup = Tune(o, sim_data());
  EXPECT_TRUE(full.dropped.empty());
  ASSERT_FALSE(dedup.dropped.empty());  // premise: some start converged onto another
  EXPECT_LT(dedup.exact_evaluations, full.exact_evaluations);
  EXPECT_EQ(dedup.tuned, full.tuned);
  EXPECT_EQ(dedup.tuned_train.cost, full.tuned_train.cost);
  EXPECT_EQ(dedup.tuned_val.total.f1(), full.tuned_val.total.f1());
  // The stages of the starts that go on are the full run's, bit for bit (a start's path is its
  // own); a dropped start's last stage may stop early where the start it matches converged,
  // with that start's exact counts.
  for (const Stage& st : dedup.stages) {
    const auto drop = std::find_if(dedup.dropped.begin(), dedup.dropped.end(),
                                   [&](const DroppedStart& d) { return d.start == st.start; });
    const bool last_of_dropped = drop != dedup.dropped.end() && drop->temperature == st.temperature;
    const auto it = std::find_if(full.stages.begin(), full.stages.end(), [&](const Stage& f) {
      return f.start == st.start && f.temperature == st.temperature;
    });
    ASSERT_NE(it, full.stages.end());
    if (!last_of_dropped) {
      EXPECT_EQ(it->params, st.params) << "start " << st.start << " T " << st.temperature;
      continue;
    }
    EXPECT_LE(st.iterations, it->iterations);
    const auto kept = std::find_if(dedup.stages.begin(), dedup.stages.end(), [&](const Stage& f) {
      return f.start == drop->kept && f.temperature == st.temperature;
    });
    ASSERT_NE(kept, dedup.stages.end());
    EXPECT_TRUE(detail::same_counts(st.train, kept->train));
  }
}

// ------------------------------------------------------------- the rule, on constructed states

Space two_joint_space() {
  TuneOptions o;
  o.prior.c1 = {2.0, 1.0};
  o.fixed = parse_fixed("e_f");
  return make_space(o, 2);  // coordinates: log c1 (2), log a, t1, t2, log e_v, log e_f (fixed)
}

Metrics result(long long tp, long long fp, long long fn) {
  Metrics m;
  m.total.tp = tp;
  m.total.fp = fp;
  m.total.fn = fn;
  m.cost = static_cast<double>(fp + fn);
  return m;
}

detail::StartState state(int start, std::vector<double> x, Metrics last, Metrics incumbent) {
  return {start, std::move(x), last, incumbent};
}

TEST(TuneDedup, SamePointNeedsTheSameExactResultAndCoordinatesWithinTheStepWidth) {
  const Space space = two_joint_space();
  const std::vector<double> x = {0.5, 0.0, -0.7, 0.1, 0.3, -0.6, -0.7};
  const Metrics m = result(10, 1, 2);
  const detail::StartState a = state(0, x, m, m);
  // T = 0.3, tolerance 0.1: 0.03 in log coordinates, 0.0015 s in t1/t2.
  std::vector<double> y = x;
  y[0] += 0.029;
  y[3] += 0.0014;
  EXPECT_TRUE(detail::same_point(a, state(1, y, m, m), space, 0.3, 0.1));
  y[0] = x[0] + 0.031;  // a log coordinate just outside
  EXPECT_FALSE(detail::same_point(a, state(1, y, m, m), space, 0.3, 0.1));
  y = x;
  y[4] -= 0.0016;  // t2 just outside 0.0015 s (a log coordinate would be far inside)
  EXPECT_FALSE(detail::same_point(a, state(1, y, m, m), space, 0.3, 0.1));
  // A fixed coordinate does not count (it never differs in a real run).
  y = x;
  y[6] += 5.0;
  EXPECT_TRUE(detail::same_point(a, state(1, y, m, m), space, 0.3, 0.1));
  // The same coordinates with another exact result: not the same point.
  EXPECT_FALSE(detail::same_point(a, state(1, x, result(10, 2, 2), m), space, 0.3, 0.1));
  // Tolerance 0: never (not even identical coordinates).
  EXPECT_FALSE(detail::same_point(a, state(1, x, m, m), space, 0.3, 0.0));
  // A colder temperature is stricter: 0.029 is outside 0.1 x 0.1.
  y = x;
  y[0] += 0.029;
  EXPECT_FALSE(detail::same_point(a, state(1, y, m, m), space, 0.1, 0.1));
}

/// The constructed case: starts 0 and 1 converged onto the same point at this temperature, but
/// start 1 reached a better exact result on the way (cost 0 against 3). Start 1 goes on and
/// start 0 is dropped into it; start 2, elsewhere, goes on; start 3 matches start 1 with an
/// equal incumbent and is dropped (a tie keeps the earlier start).
TEST(TuneDedup, KeepsTheStartWithTheBestIncumbent) {
  const Space space = two_joint_space();
  const std::vector<double> p = {0.5, 0.0, -0.7, 0.1, 0.3, -0.6, -0.7};
  std::vector<double> q = p;
  q[1] += 0.001;
  std::vector<double> far = p;
  far[2] += 1.0;
  const Metrics last = result(10, 1, 2);
  const std::vector<detail::StartState> states = {
      state(0, p, last, result(9, 1, 2)),     // incumbent cost 3
      state(1, q, last, result(12, 0, 0)),    // incumbent cost 0: the best
      state(2, far, last, result(12, 0, 0)),  // another point
      state(3, p, last, result(12, 0, 0)),    // same point, incumbent as good as start 1's
  };
  const std::vector<std::size_t> into = detail::merge_duplicates(states, space, 0.1, 0.1);
  EXPECT_EQ(into, (std::vector<std::size_t>{1, 1, 2, 1}));
  // Without a match nothing is merged; with tolerance 0 (dedup off) neither.
  EXPECT_EQ(detail::merge_duplicates(states, space, 0.1, 0.0),
            (std::vector<std::size_t>{0, 1, 2, 3}));
  // Equal incumbents: the earlier start goes on.
  const std::vector<detail::StartState> tie = {state(0, p, last, last), state(1, q, last, last)};
  EXPECT_EQ(detail::merge_duplicates(tie, space, 0.1, 0.1), (std::vector<std::size_t>{0, 0}));
}

TEST(TuneDedup, OptionsAreValidated) {
  auto message = [](const TuneOptions& o) {
    try {
      o.validate();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<valid>");
  };
  TuneOptions o;
  o.dedup_tolerance = 1.5;
  EXPECT_EQ(message(o), "tune option dedup_tolerance = 1.5: must be in [0, 1]");
  o.dedup_tolerance = 0.0;
  o.threads = -1;
  EXPECT_EQ(message(o), "tune option threads = -1: must be >= 0 (0: all hardware threads)");
  o.threads = 0;
  EXPECT_EQ(message(o), "<valid>");
}

}  // namespace
}  // namespace dteach::tuning
