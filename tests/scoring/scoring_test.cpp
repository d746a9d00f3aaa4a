// Scoring: hand-built events and labels with hand-computed golden values (stated beside each
// assertion), plus one streaming end-to-end check through an HDF5 file.
#include "dteach/scoring/scoring.hpp"
#include "dteach/scoring/recognize.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"

namespace {

using dteach::log::BehaviorState;
using dteach::log::Label;
using dteach::log::LabelKind;
using dteach::recognizer::Event;
using dteach::recognizer::Reason;
using dteach::scoring::LogScore;
using dteach::scoring::ScoreOptions;
using dteach::scoring::StateTimeline;
using dteach::scoring::Tally;

Event detection(double t_d, int joint0 = 0) {
  Event e;
  e.recognized = true;
  e.reason = Reason::none;
  e.joint = joint0;
  e.t_start = t_d - 0.3;
  e.t_p1 = t_d - 0.25;
  e.t_decided = t_d;
  return e;
}

Event rejected(double t_p1, Reason reason) {
  Event e;
  e.recognized = false;
  e.reason = reason;
  e.joint = 0;
  e.t_start = t_p1 - 0.01;
  e.t_p1 = t_p1;
  e.t_decided = t_p1 + 0.3;
  return e;
}

Label label(LabelKind kind, double t0, double t1, int joint1 = 0) {
  Label l;
  l.kind = kind;
  l.t_start = t0;
  l.t_end = t1;
  l.joint = joint1;
  return l;
}

Label tap(double t0, double t1, int joint1 = 0) { return label(LabelKind::double_tap, t0, t1, joint1); }

LogScore run(const std::vector<Event>& events, const std::vector<Label>& labels,
             double duration = 100.0, const StateTimeline* timeline = nullptr,
             ScoreOptions options = {}) {
  return dteach::scoring::score_events(events, labels, duration, timeline, options);
}

// ------------------------------------------------------------------ options

TEST(ScoreOptions, DefaultsAreValid) {
  const ScoreOptions o;
  EXPECT_NO_THROW(o.validate());
  EXPECT_DOUBLE_EQ(o.tol, 0.15);
  EXPECT_EQ(o.block_rows, 65536);
  EXPECT_FALSE(o.allow_nan);
}

TEST(ScoreOptions, InvalidFieldsAreNamed) {
  ScoreOptions o;
  o.tol = -0.1;
  try {
    o.validate();
    FAIL() << "negative tol accepted";
  } catch (const dteach::ConfigError& e) {
    EXPECT_STREQ(e.what(), "score option tol = -0.1: must be a finite number >= 0 [s]");
  }
  o.tol = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.validate(), dteach::ConfigError);
  o.tol = 0.0;  // zero tolerance is legal: detections must come before t_end
  EXPECT_NO_THROW(o.validate());
  o.block_rows = 0;
  try {
    o.validate();
    FAIL() << "block_rows 0 accepted";
  } catch (const dteach::ConfigError& e) {
    EXPECT_STREQ(e.what(), "score option block_rows = 0: must be >= 1");
  }
  // score_events validates too.
  EXPECT_THROW((void)run({}, {}, 1.0, nullptr, o), dteach::ConfigError);
}

TEST(Thresholds, Validation) {
  dteach::scoring::Thresholds t;
  EXPECT_NO_THROW(t.validate());
  t.min_f1 = 1.5;
  try {
    t.validate();
    FAIL();
  } catch (const dteach::ConfigError& e) {
    EXPECT_STREQ(e.what(), "score threshold min_f1 = 1.5: must be in [0, 1]");
  }
  t.min_f1 = 0.9;
  t.max_fp_per_hour = -1.0;
  try {
    t.validate();
    FAIL();
  } catch (const dteach::ConfigError& e) {
    EXPECT_STREQ(e.what(), "score threshold max_fp_per_hour = -1: must be a finite number >= 0");
  }
}

// ------------------------------------------------------------------ matching

TEST(Matching, WindowBoundaries) {
  const double tol = 0.15;
  const std::vector<Label> labels = {tap(1.0, 1.2), tap(5.0, 5.2), tap(9.0, 9.2), tap(12.0, 12.2)};
  const std::vector<Event> events = {
      detection(1.0),                // == t_start: matched
      detection(5.2 + tol),          // == t_end + tol (same expression as the scorer): matched
      detection(9.2 + tol + 1e-9),   // just past the window: FP (background), label 3 FN
      detection(12.0 - 1e-9),        // just before t_start: FP (background), label 4 FN
  };
  const LogScore s = run(events, labels);
  EXPECT_EQ(s.total.tp, 2);
  EXPECT_EQ(s.total.tp_labels, 2);
  EXPECT_EQ(s.total.fp, 2);
  EXPECT_EQ(s.total.fn, 2);
  EXPECT_EQ(s.total.fp_by_kind.at("background"), 2);
  EXPECT_EQ(s.total.fn_by_reason.at("no_candidate"), 2);
  ASSERT_EQ(s.total.latencies_s.size(), 2u);
  EXPECT_NEAR(s.total.latencies_s[0], -0.2, 1e-12);  // 1.0 - 1.2
  EXPECT_NEAR(s.total.latencies_s[1], 0.15, 1e-12);  // (5.2 + 0.15) - 5.2
  EXPECT_EQ(s.candidates, 4);
}

TEST(Matching, ZeroToleranceEndsAtTEnd) {
  ScoreOptions o;
  o.tol = 0.0;
  const LogScore s = run({detection(1.2), detection(3.2 + 1e-9)}, {tap(1.0, 1.2), tap(3.0, 3.2)}, 10.0,
                         nullptr, o);
  EXPECT_EQ(s.total.tp, 1);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fn, 1);
}

TEST(Matching, AtMostOneMatchPerLabel) {
  // Two detections inside one double tap: the first matches, the second is an FP attributed to
  // the (already matched) double_tap label holding it.
  const LogScore s = run({detection(1.1), detection(1.15)}, {tap(1.0, 1.2)});
  EXPECT_EQ(s.total.tp, 1);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fn, 0);
  EXPECT_EQ(s.total.fp_by_kind.at("double_tap"), 1);
  ASSERT_EQ(s.total.latencies_s.size(), 1u);
  EXPECT_NEAR(s.total.latencies_s[0], -0.1, 1e-12);  // the earlier detection took the label
  // A detection in the tolerance tail of a matched label is outside [t_start, t_end]: background.
  const LogScore tail = run({detection(1.1), detection(1.3)}, {tap(1.0, 1.2)});
  EXPECT_EQ(tail.total.fp_by_kind.at("background"), 1);
}

TEST(Matching, EarliestLabelFirstInTimeOrder) {
  // A [1.0, 1.5] and B [1.2, 1.4] overlap. Detection 1.3 is inside both: it takes A (first by
  // t_start) although B ends earlier. Detection 1.45 is then inside B's window (<= 1.55): TP.
  // Events are given out of time order: the scorer sorts them by t_decided.
  const LogScore s = run({detection(1.45), detection(1.3)}, {tap(1.2, 1.4), tap(1.0, 1.5)});
  EXPECT_EQ(s.total.tp, 2);
  EXPECT_EQ(s.total.fp, 0);
  EXPECT_EQ(s.total.fn, 0);
  ASSERT_EQ(s.total.latencies_s.size(), 2u);
  EXPECT_NEAR(s.total.latencies_s[0], 1.3 - 1.5, 1e-12);   // 1.3 matched A
  EXPECT_NEAR(s.total.latencies_s[1], 1.45 - 1.4, 1e-12);  // 1.45 matched B

  // A [1.0, 1.1] (window to 1.25) and B [1.05, 1.3]: 1.2 takes A, 1.22 takes B, 1.24 is left
  // over (FP inside B's interval, kind double_tap).
  const LogScore t = run({detection(1.2), detection(1.22), detection(1.24)},
                         {tap(1.0, 1.1), tap(1.05, 1.3)});
  EXPECT_EQ(t.total.tp, 2);
  EXPECT_EQ(t.total.fp, 1);
  EXPECT_EQ(t.total.fp_by_kind.at("double_tap"), 1);
  EXPECT_NEAR(t.total.latencies_s[0], 1.2 - 1.1, 1e-12);
  EXPECT_NEAR(t.total.latencies_s[1], 1.22 - 1.3, 1e-12);

  // An expired label is skipped, not matched: A [1.0, 1.1] expires at 1.25, B [1.2, 2.0] holds 1.9.
  const LogScore u = run({detection(1.9)}, {tap(1.0, 1.1), tap(1.2, 2.0)});
  EXPECT_EQ(u.total.tp, 1);
  EXPECT_EQ(u.total.fn, 1);
  ASSERT_EQ(u.misses.size(), 1u);
  EXPECT_DOUBLE_EQ(u.misses[0].t, 1.0);  // the missed label is A
}

TEST(Matching, OnlyDoubleTapLabelsArePositives) {
  const LogScore s = run({detection(1.1)}, {label(LabelKind::pseudo_double_tap, 1.0, 1.2)});
  EXPECT_EQ(s.total.tp, 0);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fn, 0);
  EXPECT_EQ(s.total.fp_by_kind.at("pseudo_double_tap"), 1);
}

// ------------------------------------------------------------------ attribution

TEST(Attribution, FalsePositivesByKind) {
  const std::vector<Label> labels = {
      label(LabelKind::collision, 2.5, 4.0), label(LabelKind::push, 2.0, 3.0),
      label(LabelKind::single_tap, 10.0, 10.5)};
  const std::vector<Event> events = {
      detection(2.7),   // push [2, 3] and collision [2.5, 4] hold it: push starts first
      detection(3.5),   // push has ended: collision
      detection(10.5),  // == t_end of single_tap: inclusive
      detection(20.0),  // nothing: background
  };
  const LogScore s = run(events, labels);
  EXPECT_EQ(s.total.fp, 4);
  EXPECT_EQ(s.total.tp, 0);
  const std::map<std::string, long long> expected = {
      {"push", 1}, {"collision", 1}, {"single_tap", 1}, {"background", 1}};
  EXPECT_EQ(s.total.fp_by_kind, expected);
}

TEST(Attribution, MatchedDoubleTapCompetesByStart) {
  // push [0, 10] starts before the double tap [5, 5.2]: the second detection inside the double tap
  // is attributed to push, the first by t_start among the labels holding it.
  const LogScore s = run({detection(5.1), detection(5.15)},
                         {label(LabelKind::push, 0.0, 10.0), tap(5.0, 5.2)});
  EXPECT_EQ(s.total.tp, 1);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fp_by_kind.at("push"), 1);
}

TEST(Attribution, FalseNegativesByReason) {
  const std::vector<Label> labels = {tap(1.0, 1.3), tap(5.0, 5.3), tap(9.0, 9.3)};
  const std::vector<Event> events = {
      rejected(1.2, Reason::loaded),     // inside label 1 but after the next one by t_p1
      rejected(0.95, Reason::moving),    // before label 1: not inside
      rejected(1.1, Reason::timeout),    // first by t_p1 inside label 1 -> timeout
      rejected(5.3, Reason::too_early),  // == t_end of label 2: inside -> too_early
      rejected(9.31, Reason::second_peak_too_small),  // after label 3 -> no_candidate
      detection(30.0),                   // a recognized event is never a rejection reason
  };
  const LogScore s = run(events, labels);
  EXPECT_EQ(s.total.fn, 3);
  EXPECT_EQ(s.total.fp, 1);
  const std::map<std::string, long long> expected = {
      {"timeout", 1}, {"too_early", 1}, {"no_candidate", 1}};
  EXPECT_EQ(s.total.fn_by_reason, expected);
  EXPECT_EQ(s.candidates, 6);
  // Misses are listed in time order with their causes.
  ASSERT_EQ(s.misses.size(), 4u);
  EXPECT_FALSE(s.misses[0].false_positive);
  EXPECT_EQ(s.misses[0].cause, "timeout");
  EXPECT_EQ(s.misses[2].cause, "no_candidate");
  EXPECT_TRUE(s.misses[3].false_positive);
  EXPECT_EQ(s.misses[3].cause, "background");
}

// ------------------------------------------------------------------ figures

TEST(Figures, JointAccuracy) {
  const std::vector<Label> labels = {tap(1.0, 1.2, 4), tap(3.0, 3.2, 1), tap(5.0, 5.2, 0)};
  const std::vector<Event> events = {
      detection(1.1, 3),  // 0-based 3 == label joint 4: correct
      detection(3.1, 2),  // 0-based 2 == joint 3 != 1: wrong
      detection(5.1, 5),  // label names no joint: not counted
  };
  const LogScore s = run(events, labels);
  EXPECT_EQ(s.total.tp, 3);
  EXPECT_EQ(s.total.joint_named, 2);
  EXPECT_EQ(s.total.joint_correct, 1);
  EXPECT_DOUBLE_EQ(s.total.joint_accuracy(), 0.5);
  const LogScore none = run({detection(5.1, 5)}, {tap(5.0, 5.2)});
  EXPECT_TRUE(std::isnan(none.total.joint_accuracy()));
}

TEST(Figures, LatencyAgainstHandComputation) {
  // Latencies 0.05, -0.02, 0.10, 0.01, 0.12; sorted -0.02 0.01 0.05 0.10 0.12:
  // median 0.05, p95 = ceil(0.95 * 5) = 5th smallest = 0.12, max 0.12.
  const std::vector<double> lat = {0.05, -0.02, 0.10, 0.01, 0.12};
  std::vector<Label> labels;
  std::vector<Event> events;
  for (std::size_t k = 0; k < lat.size(); ++k) {
    const double t0 = 10.0 * static_cast<double>(k + 1);
    labels.push_back(tap(t0, t0 + 0.2));
    events.push_back(detection(t0 + 0.2 + lat[k]));
  }
  const auto st = run(events, labels).total.latency();
  EXPECT_EQ(st.count, 5);
  EXPECT_NEAR(st.median, 0.05, 1e-12);
  EXPECT_NEAR(st.p95, 0.12, 1e-12);
  EXPECT_NEAR(st.max, 0.12, 1e-12);

  // 1..20: median (10 + 11) / 2 = 10.5; p95 = ceil(19.0) = 19th smallest = 19; max 20.
  std::vector<double> v;
  for (int i = 20; i >= 1; --i) v.push_back(i);
  const auto s20 = dteach::scoring::latency_stats(v);
  EXPECT_EQ(s20.count, 20);
  EXPECT_DOUBLE_EQ(s20.median, 10.5);
  EXPECT_DOUBLE_EQ(s20.p95, 19.0);
  EXPECT_DOUBLE_EQ(s20.max, 20.0);
  // 21 values 1..21: p95 = ceil(19.95) = 20th smallest = 20.
  v.push_back(21);
  EXPECT_DOUBLE_EQ(dteach::scoring::latency_stats(v).p95, 20.0);

  const auto empty = dteach::scoring::latency_stats({});
  EXPECT_EQ(empty.count, 0);
  EXPECT_TRUE(std::isnan(empty.median));
  EXPECT_TRUE(std::isnan(empty.p95));
  EXPECT_TRUE(std::isnan(empty.max));
}

TEST(Figures, FalseActivationsPerHour) {
  // 3 FPs in 1800 s = 0.5 h -> 6 per hour.
  const LogScore s = run({detection(1.0), detection(2.0), detection(3.0)}, {}, 1800.0);
  EXPECT_DOUBLE_EQ(s.total.fp_per_hour(), 6.0);
  Tally t;
  EXPECT_DOUBLE_EQ(t.fp_per_hour(), 0.0);  // no FP in no time: 0, not NaN
  t.fp = 1;
  EXPECT_TRUE(std::isinf(t.fp_per_hour()));
}

TEST(Figures, PrecisionRecallF1) {
  // TP 3, FP 1, FN 2: P = 3/4, R = 3/5, F1 = 2 * 0.45 / 1.35 = 2/3.
  const LogScore s = run({detection(1.1), detection(2.1), detection(3.1), detection(50.0)},
                         {tap(1.0, 1.2), tap(2.0, 2.2), tap(3.0, 3.2), tap(4.0, 4.2), tap(6.0, 6.2)});
  EXPECT_EQ(s.total.tp, 3);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fn, 2);
  EXPECT_DOUBLE_EQ(s.total.precision(), 0.75);
  EXPECT_DOUBLE_EQ(s.total.recall(), 0.6);
  EXPECT_NEAR(s.total.f1(), 2.0 / 3.0, 1e-15);
}

TEST(Figures, ZeroOverZeroConventions) {
  // Nothing at all: P = 1 (no detections), R = 1 (no labels), F1 = 1.
  const Tally none = run({}, {}).total;
  EXPECT_DOUBLE_EQ(none.precision(), 1.0);
  EXPECT_DOUBLE_EQ(none.recall(), 1.0);
  EXPECT_DOUBLE_EQ(none.f1(), 1.0);
  // Only false positives: P = 0, R = 1, F1 = 0.
  const Tally fps = run({detection(1.0), detection(2.0)}, {}).total;
  EXPECT_DOUBLE_EQ(fps.precision(), 0.0);
  EXPECT_DOUBLE_EQ(fps.recall(), 1.0);
  EXPECT_DOUBLE_EQ(fps.f1(), 0.0);
  // Only misses: P = 1, R = 0, F1 = 0.
  const Tally fns = run({}, {tap(1.0, 1.2)}).total;
  EXPECT_DOUBLE_EQ(fns.precision(), 1.0);
  EXPECT_DOUBLE_EQ(fns.recall(), 0.0);
  EXPECT_DOUBLE_EQ(fns.f1(), 0.0);
  // P = R = 0: F1 = 0, not NaN.
  const Tally both = run({detection(10.0)}, {tap(1.0, 1.2)}).total;
  EXPECT_DOUBLE_EQ(both.precision(), 0.0);
  EXPECT_DOUBLE_EQ(both.recall(), 0.0);
  EXPECT_DOUBLE_EQ(both.f1(), 0.0);
}

TEST(Figures, MalformedInputIsRefused) {
  EXPECT_THROW((void)run({detection(std::numeric_limits<double>::quiet_NaN())}, {}), dteach::InputError);
  EXPECT_THROW((void)run({}, {tap(2.0, 1.0)}), dteach::InputError);
  EXPECT_THROW((void)run({}, {}, -1.0), dteach::InputError);
}

// ------------------------------------------------------------------ states

StateTimeline example_timeline() {
  // Samples every 0.5 s over [0, 10]: locked before 2.0, force_free in [2.0, 6.0), locked after.
  StateTimeline tl;
  for (int i = 0; i <= 20; ++i) {
    const double t = 0.5 * i;
    tl.add(t, (t >= 2.0 && t < 6.0) ? BehaviorState::force_free : BehaviorState::locked);
  }
  return tl;
}

TEST(States, TimelineLookupAndDurations) {
  const StateTimeline tl = example_timeline();
  ASSERT_EQ(tl.runs().size(), 3u);
  EXPECT_EQ(*tl.at(1.99), BehaviorState::locked);
  EXPECT_EQ(*tl.at(2.0), BehaviorState::force_free);  // the sample at 2.0 is force_free
  EXPECT_EQ(*tl.at(5.9), BehaviorState::force_free);  // between samples: the one at 5.5
  EXPECT_EQ(*tl.at(6.0), BehaviorState::locked);
  EXPECT_EQ(*tl.at(-1.0), BehaviorState::locked);     // before the log: first state
  EXPECT_EQ(*tl.at(99.0), BehaviorState::locked);
  const auto d = tl.durations();
  EXPECT_DOUBLE_EQ(d.at("locked"), 6.0);      // [0, 2) + [6, 10]
  EXPECT_DOUBLE_EQ(d.at("force_free"), 4.0);  // [2, 6)
  EXPECT_FALSE(StateTimeline().at(0.0).has_value());

  StateTimeline bad;
  bad.add(1.0, BehaviorState::locked);
  EXPECT_THROW(bad.add(1.0, BehaviorState::locked), dteach::InputError);
}

TEST(States, SplitByDetectionAndLabelState) {
  const StateTimeline tl = example_timeline();
  const std::vector<Label> labels = {
      tap(1.5, 1.9),  // starts locked; detected at 2.0, in force_free
      tap(5.9, 6.1),  // starts force_free (sample 5.5); missed
      tap(7.0, 7.2),  // starts locked; missed
  };
  const std::vector<Event> events = {detection(2.0), detection(3.0)};  // 3.0: FP in force_free
  const LogScore s = run(events, labels, 10.0, &tl);
  EXPECT_TRUE(s.has_state);
  EXPECT_EQ(s.total.tp, 1);
  EXPECT_EQ(s.total.fp, 1);
  EXPECT_EQ(s.total.fn, 2);
  ASSERT_EQ(s.by_state.size(), 2u);
  const Tally& ff = s.by_state.at("force_free");
  const Tally& lk = s.by_state.at("locked");
  // force_free: both detections (TP at 2.0, FP at 3.0), the label starting at 5.9 (FN).
  EXPECT_EQ(ff.tp, 1);
  EXPECT_EQ(ff.fp, 1);
  EXPECT_EQ(ff.tp_labels, 0);
  EXPECT_EQ(ff.fn, 1);
  EXPECT_DOUBLE_EQ(ff.precision(), 0.5);
  EXPECT_DOUBLE_EQ(ff.recall(), 0.0);
  EXPECT_DOUBLE_EQ(ff.duration_s, 4.0);
  EXPECT_DOUBLE_EQ(ff.fp_per_hour(), 900.0);  // 1 FP in 4 s
  EXPECT_EQ(ff.latencies_s.size(), 1u);       // latency goes with the detection
  // locked: the matched label starting at 1.5 and the missed one at 7.0; no detections.
  EXPECT_EQ(lk.tp, 0);
  EXPECT_EQ(lk.fp, 0);
  EXPECT_EQ(lk.tp_labels, 1);
  EXPECT_EQ(lk.fn, 1);
  EXPECT_DOUBLE_EQ(lk.precision(), 1.0);
  EXPECT_DOUBLE_EQ(lk.recall(), 0.5);
  EXPECT_DOUBLE_EQ(lk.duration_s, 6.0);
  EXPECT_EQ(s.misses[0].state, "force_free");  // FP at 3.0
  // No timeline: no split.
  EXPECT_TRUE(run(events, labels, 10.0, nullptr).by_state.empty());
}

TEST(Summary, AggregatesPoolLatenciesAndDurations) {
  dteach::scoring::ScoreSummary sum;
  LogScore a;
  a.log = "a";
  a.has_state = true;
  a.total.tp = a.total.tp_labels = 3;
  a.total.fp = 1;
  a.total.duration_s = 1800.0;
  a.total.latencies_s = {0.1, 0.2, 0.9};
  a.total.fp_by_kind = {{"push", 1}};
  a.by_state["locked"] = a.total;
  LogScore b;
  b.log = "b";
  b.total.tp = b.total.tp_labels = 2;
  b.total.fn = 1;
  b.total.duration_s = 5400.0;
  b.total.latencies_s = {0.5, 0.6};
  b.total.fn_by_reason = {{"timeout", 1}};
  dteach::scoring::accumulate(sum, a);
  dteach::scoring::accumulate(sum, b);
  EXPECT_EQ(sum.logs.size(), 2u);
  EXPECT_EQ(sum.total.tp, 5);
  EXPECT_EQ(sum.total.fp, 1);
  EXPECT_EQ(sum.total.fn, 1);
  // Pooled {0.1 0.2 0.5 0.6 0.9}: median 0.5 (the mean of per-log medians would be 0.375).
  EXPECT_DOUBLE_EQ(sum.total.latency().median, 0.5);
  // 1 FP over 2 h in total: 0.5 / h (the mean of per-log rates would be 1).
  EXPECT_DOUBLE_EQ(sum.total.fp_per_hour(), 0.5);
  EXPECT_EQ(sum.logs_without_state, 1);
  ASSERT_EQ(sum.by_state.size(), 1u);
  EXPECT_EQ(sum.by_state.at("locked").tp, 3);

  // Thresholds: P = 5/6, R = 5/6, F1 = 5/6 = 0.833333.
  dteach::scoring::Thresholds th;
  th.min_f1 = 0.9;
  th.max_fp_per_hour = 0.25;
  const auto failed = dteach::scoring::check(sum.total, th);
  ASSERT_EQ(failed.size(), 2u);
  EXPECT_EQ(failed[0].key, "min_f1");
  EXPECT_EQ(failed[0].message(), "F1 0.833333 < min_f1 0.9");
  EXPECT_EQ(failed[1].message(), "FP/h 0.5 > max_fp_per_hour 0.25");
  th.min_f1 = 5.0 / 6.0;  // equal passes
  th.max_fp_per_hour = 0.5;
  EXPECT_TRUE(dteach::scoring::check(sum.total, th).empty());

  // Reports.
  const std::string brief = sum.brief_report();
  EXPECT_EQ(brief.find('\n'), std::string::npos);
  EXPECT_NE(brief.find("TP 5 FP 1 FN 1"), std::string::npos) << brief;
  EXPECT_NE(brief.find("F1 0.833"), std::string::npos) << brief;
  const std::string full = sum.full_report();
  EXPECT_NE(full.find("push"), std::string::npos) << full;
  EXPECT_NE(full.find("timeout"), std::string::npos) << full;
  EXPECT_NE(full.find("locked"), std::string::npos) << full;
  EXPECT_NE(full.find("1 log has no state channel"), std::string::npos) << full;
  const auto j = nlohmann::json::parse(sum.to_json());
  EXPECT_EQ(j.at("schema"), "dteach.score/1");
  EXPECT_EQ(j.at("total").at("tp"), 5);
  EXPECT_DOUBLE_EQ(j.at("total").at("latency").at("median_s").get<double>(), 0.5);
  EXPECT_TRUE(j.at("logs").at(1).at("total").at("joint_accuracy").is_null());  // NaN -> null
  EXPECT_EQ(j.at("total").at("fp_by_kind").at("push"), 1);
}

// ------------------------------------------------------------------ streaming end to end

/// A log with one clear double tap on joint 1 (two 20 Nm half-sines 0.2 s apart after 1 s of
/// rest), one push-like plateau later, and a state channel that switches to force_free after the
/// tap. Whatever the recognizer's exact decisions, score_log must agree with score_events on the
/// recognizer's output for the same log in memory, at any block size.
dteach::log::JointLog example_log() {
  using namespace dteach::log;
  JointLog log;
  log.meta.name = "e2e";
  log.meta.dof = 7;
  log.meta.nominal_rate_hz = 1000.0;
  log.layout.dof = 7;
  log.layout.set_channel(Channel::tau_ext, true);
  log.layout.has_state = true;
  const Index n = 6000;
  log.samples.resize(log.layout, n);
  for (Index i = 0; i < n; ++i) {
    const double t = 0.001 * static_cast<double>(i);
    log.samples.t[i] = t;
    for (Channel c : {Channel::q, Channel::dq, Channel::tau_ext}) log.samples[c].row(i).setZero();
    auto pulse = [t](double t0) {
      const double w = 0.03;
      return (t >= t0 && t <= t0 + w) ? 20.0 * std::sin(std::numbers::pi * (t - t0) / w) : 0.0;
    };
    double f = pulse(1.0) + pulse(1.2);
    if (t >= 3.0 && t <= 3.8) f += 12.0;  // plateau: no second peak
    log.samples[Channel::tau_ext](i, 0) = f;
    log.samples.state[i] = static_cast<int>(t < 1.5 ? BehaviorState::locked : BehaviorState::force_free);
  }
  log.labels = {label(LabelKind::double_tap, 1.0, 1.23, 1), label(LabelKind::push, 3.0, 3.8)};
  return log;
}

TEST(Streaming, ScoreLogAgreesWithInMemoryScoring) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("dteach_scoring_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "e2e.h5";
  const dteach::log::JointLog log = example_log();
  dteach::log::write_hdf5(file, std::span<const dteach::log::JointLog>(&log, 1));

  const dteach::recognizer::Params params;
  const auto result = dteach::scoring::recognize(log, params);
  StateTimeline tl;
  tl.add(log.samples);
  const LogScore expected = run(result.events, log.labels, log.t()[log.size() - 1], &tl);
  // The double tap is unambiguous: any faithful recognizer finds it on joint 1.
  EXPECT_EQ(expected.total.tp, 1);
  EXPECT_EQ(expected.total.joint_correct, 1);

  for (dteach::log::Index block : {7, 4096, 65536}) {
    ScoreOptions o;
    o.block_rows = block;
    const auto refs = dteach::log::list_logs(std::vector<fs::path>{file});
    ASSERT_EQ(refs.size(), 1u);
    const LogScore s = dteach::scoring::score_log(refs[0], params, o);
    EXPECT_EQ(s.log, "e2e");
    EXPECT_EQ(s.samples, 6000);
    EXPECT_EQ(s.candidates, static_cast<long long>(result.events.size()));
    EXPECT_EQ(s.total.tp, expected.total.tp) << "block " << block;
    EXPECT_EQ(s.total.fp, expected.total.fp) << "block " << block;
    EXPECT_EQ(s.total.fn, expected.total.fn) << "block " << block;
    EXPECT_EQ(s.total.fp_by_kind, expected.total.fp_by_kind);
    EXPECT_EQ(s.total.latencies_s, expected.total.latencies_s);
    EXPECT_NEAR(s.total.duration_s, 5.999, 1e-12);
    ASSERT_EQ(s.by_state.size(), expected.by_state.size());
    EXPECT_NEAR(s.by_state.at("locked").duration_s, 1.5, 1e-9);  // 0.001 * 1500 is not exactly 1.5
    EXPECT_NEAR(s.by_state.at("force_free").duration_s, 4.499, 1e-9);
  }
  fs::remove_all(dir);
}

/// The in-memory entry point (the Python module's dteach.score on Log objects) gives what the
/// streaming one gives for the file the log was written to, field by field, and names the file.
TEST(Streaming, ScoreLogInMemoryEqualsScoreLogOfTheFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("dteach_scoring_mem_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "e2e.h5";
  const dteach::log::JointLog log = example_log();
  dteach::log::write_hdf5(file, std::span<const dteach::log::JointLog>(&log, 1));
  const auto refs = dteach::log::list_logs(std::vector<fs::path>{file});
  ASSERT_EQ(refs.size(), 1u);
  const dteach::recognizer::Params params;
  const ScoreOptions o;
  dteach::scoring::ScoreSummary from_file, from_memory;
  from_file.params = from_memory.params = params;
  dteach::scoring::accumulate(from_file, dteach::scoring::score_log(refs[0], params, o));
  const LogScore mem = dteach::scoring::score_log(dteach::log::read_log(refs[0]), file.string(), params, o);
  EXPECT_EQ(mem.file, file.string());
  EXPECT_EQ(mem.log, "e2e");
  EXPECT_EQ(mem.total.tp, 1);  // the unambiguous double tap of example_log()
  dteach::scoring::accumulate(from_memory, mem);
  EXPECT_EQ(from_memory.to_json(), from_file.to_json());
  // A log without tau_ext is refused as score_log refuses its file.
  dteach::log::JointLog no_tau = log;
  no_tau.layout.set_channel(dteach::log::Channel::tau_ext, false);
  no_tau.layout.set_channel(dteach::log::Channel::tau_J, true);
  no_tau.samples[dteach::log::Channel::tau_J] = no_tau.samples[dteach::log::Channel::tau_ext];
  no_tau.samples[dteach::log::Channel::tau_ext].resize(0, 7);
  EXPECT_THROW((void)dteach::scoring::score_log(no_tau, "", params, o), dteach::InputError);
  fs::remove_all(dir);
}

}  // namespace
