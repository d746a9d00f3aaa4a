// Recognizer tuning end to end on simulated data (the signal-level generator), its determinism,
// its errors, and the pieces with closed-form answers (SHA-256 vectors, the split).
#include "dteach/tuning/tune.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/tuning/tune_search.hpp"

namespace dteach::tuning {
namespace {

std::string config_error(const TuneOptions& o) {
  try {
    o.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

/// Six 60 s logs of the signal-level generator (seed 11): double taps, single taps with
/// resonance, pseudo double taps, pushes and teaching, as in the CI dataset.
const TuneData& sim_data() {
  static const TuneData data = [] {
    sim::SignalOptions o;
    o.seed = 11;
    o.logs = 6;
    o.duration_s = 60.0;
    sim::SignalSummary s = sim::GenerateSignals(o);
    EXPECT_TRUE(s.ok()) << s.message;
    return make_data(std::move(s.logs));
  }();
  return data;
}

/// The deliberately bad prior of the issue: Table 2 with c1 tripled (a = 0.99 already).
TuneOptions bad_prior_options() {
  TuneOptions o;
  for (double& c : o.prior.c1) c *= 3.0;
  o.prior.a = 0.99;
  o.fixed = parse_fixed("t1,t2");
  o.val_fraction = 1.0 / 3.0;
  o.seed = 5;
  o.starts = 3;
  return o;
}

TEST(TuneOptions, DefaultsAreValid) { EXPECT_EQ(config_error(TuneOptions{}), "<valid>"); }

TEST(TuneOptions, ViolationsNameFieldValueAndRule) {
  TuneOptions o;
  o.val_fraction = 1.0;
  EXPECT_EQ(config_error(o), "tune option val_fraction = 1: must be in (0, 1)");
  o = {};
  o.fa_weight = 0.5;
  EXPECT_EQ(config_error(o), "tune option fa_weight = 0.5: must be a finite number >= 1");
  o = {};
  o.temperatures = {0.1, 0.3};
  EXPECT_EQ(config_error(o),
            "tune option temperatures[2] = 0.3: must be < temperatures[1] = 0.1 (they decrease: "
            "annealing)");
  o = {};
  o.temperatures = {1.0, 0.0};
  EXPECT_EQ(config_error(o), "tune option temperatures[2] = 0: must be a finite number > 0");
  o = {};
  o.e_v_range = {0.0, 1.0};  // searched in log space: lo must be > 0
  EXPECT_EQ(config_error(o), "tune option e_v_range = [0, 1]: must be finite with 0 < lo < hi");
  o = {};
  o.t1_range = {0.0, 0.25};
  EXPECT_EQ(config_error(o),
            "tune option t1_range.hi = 0.25: must be < t2_range.lo = 0.21 (keeps t1 < t2)");
}

TEST(TuneOptions, ContradictoryFixesAreRefused) {
  TuneOptions o;
  o.fixed = parse_fixed("t1=0.3,t2=0.2");
  EXPECT_NE(config_error(o).find("contradict"), std::string::npos) << config_error(o);
  o.fixed = parse_fixed("a=0.5,a=0.6");
  EXPECT_EQ(config_error(o),
            "tune option a (fixed) = 0.6: contradicts the earlier fix of a to 0.5");
  o.fixed = parse_fixed("e_v=0.4,e_v");
  EXPECT_EQ(
      config_error(o),
      "tune option e_v (fixed) = the prior's value: contradicts the earlier fix of e_v to 0.4");
  o.fixed = parse_fixed("c1,a,t1,t2,e_v,e_f");
  o.tune_window = false;  // dip and s held too
  EXPECT_EQ(
      config_error(o),
      "tune option fixed: every parameter (c1, a, t1, t2, e_v, e_f) is fixed: nothing to tune");
  o.tune_window = true;  // the default: dip and s are left
  EXPECT_EQ(config_error(o), "<valid>");
  o.fixed = parse_fixed("c1,a,t1,t2,e_v,e_f,dip,s");
  EXPECT_EQ(config_error(o),
            "tune option fixed: every parameter (c1, a, t1, t2, e_v, e_f, dip, s) is fixed: "
            "nothing to tune");
  o.tune_window = false;
  o.fixed = parse_fixed("a,a");  // the same fix twice is not a contradiction
  EXPECT_EQ(config_error(o), "<valid>");
  EXPECT_THROW((void)parse_fixed("b"), ConfigError);
  EXPECT_THROW((void)parse_fixed("a=x"), ConfigError);
  EXPECT_THROW((void)parse_fixed("c1=3"), ConfigError);
}

TEST(TuneOptions, ParseFixedMessagesNameTheItem) {
  auto msg = [](std::string_view list) {
    try {
      (void)parse_fixed(list);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<ok>");
  };
  EXPECT_EQ(msg("t1,a=x"), "tune --fix: 'a=x': 'x' is not a finite number");
  EXPECT_EQ(msg("a=inf"), "tune --fix: 'a=inf': 'inf' is not a finite number");
  EXPECT_EQ(msg("b"), "tune --fix: 'b': unknown parameter (expected c1, a, t1, t2, e_v, e_f, "
                      "a_min, dip or s)");
  EXPECT_EQ(msg("a_min=0.2,dip=0.5,s=0.08"), "<ok>");
  EXPECT_EQ(msg("c1=3"),
            "tune --fix: 'c1=3': c1 is held at the prior's values; set them in the prior "
            "calibration");
  EXPECT_EQ(msg(""), "tune --fix: empty list (expected e.g. t1,t2)");
  EXPECT_EQ(msg("a=0.5"), "<ok>");
}

TEST(TuneOptions, FixedValuesOutsideTheirRangeAreRefused) {
  TuneOptions o;
  o.fixed = parse_fixed("a=5");
  EXPECT_EQ(config_error(o), "tune option a (fixed) = 5: must be in a_range = [0.1, 1.5]");
  o.fixed = parse_fixed("e_f=0.001");
  EXPECT_EQ(config_error(o), "tune option e_f (fixed) = 0.001: must be in e_f_range = [0.01, 20]");
  o.fixed = parse_fixed("t2=1.2");
  EXPECT_EQ(config_error(o), "tune option t2 (fixed) = 1.2: must be in t2_range = [0.21, 1]");
  o.fixed = parse_fixed("a=1.5,t1=0.12");  // the ends of the range are inside
  EXPECT_EQ(config_error(o), "<valid>");
}

TEST(TuneSplit, ByLogDeterministicAndDisjoint) {
  const Split a = make_split(10, 0.3, 4);
  const Split b = make_split(10, 0.3, 4);
  EXPECT_EQ(a.train, b.train);
  EXPECT_EQ(a.val, b.val);
  EXPECT_EQ(a.val.size(), 3U);  // round(0.3 * 10)
  EXPECT_EQ(a.train.size(), 7U);
  std::set<std::size_t> all(a.train.begin(), a.train.end());
  all.insert(a.val.begin(), a.val.end());
  EXPECT_EQ(all.size(), 10U);
  EXPECT_EQ(make_split(2, 0.01, 0).val.size(), 1U);  // at least one log each side
  EXPECT_EQ(make_split(2, 0.99, 0).train.size(), 1U);
  EXPECT_THROW((void)make_split(1, 0.3, 0), InputError);
  // Another seed gives another split for some seed (not all splits of 10 logs coincide).
  bool differs = false;
  for (std::uint64_t s = 0; s < 8 && !differs; ++s) differs = make_split(10, 0.3, s).val != a.val;
  EXPECT_TRUE(differs);
}

TEST(Tune, FromABadPriorMatchesTheBestGridSearchOnValidation) {
  const TuneOptions o = bad_prior_options();
  const TuneSummary sum = tuning::Tune(o, sim_data());
  const Split split = make_split(sim_data().logs.size(), o.val_fraction, o.seed);
  SearchOptions so;
  so.levels = 4;  // c1 scale, a, e_v, e_f: 256 exact evaluations
  so.target_train_f1 = sum.tuned_train.total.f1();
  so.target_val_f1 = sum.tuned_val.total.f1();
  const SearchResult grid = search(o, so, sim_data(), split);
  std::cout << sum.full_report() << grid.brief_report() << "\n";
  // compare_search() (tune --compare-search, dteach.tune) is this search: Tune()'s split, the
  // tuned F1s as its targets.
  const SearchResult compared = compare_search(o, SearchOptions{.levels = 4}, sim_data(), sum);
  EXPECT_EQ(compared.best, grid.best);
  EXPECT_EQ(compared.evaluations, grid.evaluations);
  EXPECT_EQ(compared.evaluations_to_train_target, grid.evaluations_to_train_target);
  EXPECT_EQ(compared.evaluations_to_val_target, grid.evaluations_to_val_target);
  // The targets are in play: without them (0, reached at once) the count differs.
  EXPECT_NE(compared.evaluations_to_train_target,
            search(o, SearchOptions{.levels = 4}, sim_data(), split).evaluations_to_train_target);
  EXPECT_EQ(sum.status, Status::ok);
  EXPECT_GE(sum.tuned_val.total.f1(), grid.val.total.f1() - 0.01);
  // The bad prior sees few double taps at all (c1 x 3) and takes none of those (a = 0.99).
  EXPECT_GT(sum.tuned_val.total.f1(), sum.prior_val.total.f1() + 0.3);
  EXPECT_LE(sum.tuned_val.fa_locked, sum.prior_val.fa_locked + 0);
  EXPECT_EQ(grid.evaluations, 256);
  // Fixed parameters stay bit-exactly at the prior.
  EXPECT_EQ(sum.tuned.t1, o.prior.t1);
  EXPECT_EQ(sum.tuned.t2, o.prior.t2);
  // The search's exact evaluations: the prior plus one per start and temperature, less the
  // temperatures a dropped start skips (dropped after temperature k: size - k - 1 of them).
  long long skipped = 0;
  for (const DroppedStart& d : sum.dropped) {
    const auto k = std::find(o.temperatures.begin(), o.temperatures.end(), d.temperature) -
                   o.temperatures.begin();
    skipped += static_cast<long long>(o.temperatures.size()) - k - 1;
  }
  EXPECT_EQ(sum.exact_evaluations,
            1 + o.starts * static_cast<long long>(o.temperatures.size()) - skipped);
  EXPECT_EQ(sum.exact_evaluations, 1 + static_cast<long long>(sum.stages.size()));
  // The reported "after" is what the real recognizer gives for the tuned params.
  const Metrics again = evaluate(sim_data(), split.val, sum.tuned, o);
  EXPECT_EQ(again.total.f1(), sum.tuned_val.total.f1());
}

TEST(Tune, SameSeedSameCalibrationBytesAndTheLoaderReadsThem) {
  TuneOptions o = bad_prior_options();
  o.starts = 1;
  o.temperatures = {0.3, 0.05};
  const TuneSummary a = tuning::Tune(o, sim_data());
  const TuneSummary b = tuning::Tune(o, sim_data());
  const Provenance prov{"dteach tune test", "bad prior"};
  const std::string ya = calibration_yaml(a, sim_data(), prov);
  EXPECT_EQ(ya, calibration_yaml(b, sim_data(), prov));
  EXPECT_EQ(recognizer::parse_params(ya, "tuned"), a.tuned);
  EXPECT_NE(ya.find("tuning:\n  schema: dteach.tune/1\n"), std::string::npos);
  // The JSON report too: no wall time in it (the two runs took different times).
  EXPECT_EQ(report_json(a, nullptr), report_json(b, nullptr));
  EXPECT_EQ(report_json(a, nullptr).find("wall_time"), std::string::npos);
}

/// A fixed value that differs from the prior (t1 = 0.12, prior 0.1) must be what the baseline
/// candidate, the status and the written calibration use. Only e_f is free, in a box of +-0.1 %
/// around the prior's, so no stage can change an exact result: ties never beat the baseline
/// and the prior-with-fixes is kept (the old code kept the prior itself, t1 = 0.1, while the
/// file's tuning.fixed said 0.12).
TEST(Tune, TheBaselineIsThePriorWithTheFixedValues) {
  TuneOptions o;
  o.fixed = parse_fixed("c1,a,t1=0.12,t2,e_v");
  o.e_f_range = {o.prior.e_f * 0.999, o.prior.e_f * 1.001};
  o.val_fraction = 1.0 / 3.0;
  o.seed = 5;
  o.starts = 1;
  o.temperatures = {0.3};
  const TuneSummary sum = tuning::Tune(o, sim_data());
  recognizer::Params base = o.prior;
  base.t1 = 0.12;
  EXPECT_EQ(sum.status, Status::no_improvement);
  EXPECT_EQ(sum.tuned, base);
  const Split split = make_split(sim_data().logs.size(), o.val_fraction, o.seed);
  const Metrics before = evaluate(sim_data(), split.train, base, o);
  // Premise: t1 = 0.12 does not beat t1 = 0.1 here, so code that took the unfixed prior as the
  // baseline would keep it (and this test would catch it).
  EXPECT_FALSE(better(before, evaluate(sim_data(), split.train, o.prior, o)));
  EXPECT_EQ(sum.prior_train.cost, before.cost);
  EXPECT_EQ(sum.prior_train.total.tp, before.total.tp);
  const std::string y = calibration_yaml(sum, sim_data(), {"dteach tune test", ""});
  EXPECT_EQ(recognizer::parse_params(y, "tuned").t1, 0.12);
  EXPECT_NE(y.find("fixed: [c1, a, t1=0.12, t2, e_v]"), std::string::npos);
}

/// Provenance text is escaped, not folded: YAML turns a raw newline inside double quotes into a
/// space, so "a\nb" must be written as the escape sequence (and a control byte as \xNN).
TEST(Tune, CalibrationEscapesControlCharactersInQuotedText) {
  TuneOptions o = bad_prior_options();
  o.starts = 1;
  o.temperatures = {0.3};
  const TuneSummary sum = tuning::Tune(o, sim_data());
  const std::string y =
      calibration_yaml(sum, sim_data(), {std::string("dteach tune a\nb\t\"c\"\x01"), "p"});
  EXPECT_NE(y.find("  command: \"dteach tune a\\nb\\t\\\"c\\\"\\x01\"\n"), std::string::npos) << y;
  EXPECT_EQ(recognizer::parse_params(y, "tuned"), sum.tuned);
}

TEST(Tune, ClearErrors) {
  auto message = [](const TuneOptions& o, const TuneData& d) {
    try {
      (void)tuning::Tune(o, d);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("<ok>");
  };
  const TuneOptions o = bad_prior_options();
  // A single log: nothing to validate on.
  std::vector<log::JointLog> one = {sim_data().logs[0].log};
  EXPECT_NE(message(o, make_data(one)).find("need at least two"), std::string::npos);
  // No double-tap labels.
  std::vector<log::JointLog> no_taps;
  for (const auto& e : sim_data().logs) {
    log::JointLog l = e.log;
    std::erase_if(l.labels, [](const log::Label& x) { return x.kind == log::LabelKind::double_tap; });
    no_taps.push_back(std::move(l));
  }
  EXPECT_NE(message(o, make_data(no_taps)).find("no double_tap label"), std::string::npos);
  // Silent logs: labels but not one candidate episode.
  std::vector<log::JointLog> silent;
  for (const auto& e : sim_data().logs) {
    log::JointLog l = e.log;
    l.samples[log::Channel::tau_ext].setZero();
    silent.push_back(std::move(l));
  }
  EXPECT_NE(message(o, make_data(silent)).find("no candidate episode"), std::string::npos);
  // Contradictory fixes.
  TuneOptions c = o;
  c.fixed = parse_fixed("t1=0.25,t2=0.2");
  EXPECT_NE(message(c, sim_data()).find("contradict"), std::string::npos);
}

}  // namespace
}  // namespace dteach::tuning
