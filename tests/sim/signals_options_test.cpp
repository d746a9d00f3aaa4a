// Signal generator options: the defaults run, every bad field is named with its value, and event
// counts follow from rates and overrides.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "dteach/sim/signals.hpp"
#include "signals_fixture.hpp"

namespace dteach::sim {
namespace {

using log::BehaviorState;
using log::Index;
using log::JointLog;
using log::LabelKind;
using namespace signals_fixture;

TEST(Options, DefaultsAreValidAndRun) {
  SignalOptions o;
  EXPECT_NO_THROW(o.validate());
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  ASSERT_EQ(s.logs.size(), 1u);
  EXPECT_EQ(s.logs[0].size(), 12001);
  EXPECT_EQ(s.logs[0].dof(), 7);
}

TEST(Options, EachBadFieldIsNamedWithItsValue) {
  struct Case {
    std::function<void(SignalOptions&)> set;
    std::string field;
    std::string value;
  };
  const std::vector<Case> cases = {
      {[](SignalOptions& o) { o.logs = 0; }, "logs", "0"},
      {[](SignalOptions& o) { o.rate_hz = 0; }, "rate_hz", "0"},
      {[](SignalOptions& o) { o.rate_hz = std::nan(""); }, "rate_hz", "nan"},
      {[](SignalOptions& o) { o.duration_s = -1; }, "duration_s", "-1"},
      {[](SignalOptions& o) { o.duration_s = 1e9; }, "duration_s", "1e+09"},
      {[](SignalOptions& o) { o.jitter = 0.95; }, "jitter", "0.95"},
      {[](SignalOptions& o) { o.dof = 0; }, "dof", "0"},
      {[](SignalOptions& o) { o.dof = 6; }, "joint_scale", "[8, 8, 4, 4, 2, 2, 1]"},
      {[](SignalOptions& o) { o.joint_scale[3] = 0; }, "joint_scale[4]", "0"},
      {[](SignalOptions& o) { o.lead_in_s = 0; }, "lead_in_s", "0"},
      {[](SignalOptions& o) { o.min_gap_s = 0; }, "min_gap_s", "0"},
      {[](SignalOptions& o) { o.events.push.per_minute = -1; }, "events.push.per_minute", "-1"},
      {[](SignalOptions& o) { o.events.teaching.count = -2; }, "events.teaching.count", "-2"},
      {[](SignalOptions& o) {
         o.tap.duration_s = {0.0, 0.06};
       },
       "tap.duration_s", "[0, 0.06]"},
      {[](SignalOptions& o) {
         o.tap.duration_s = {0.05, 0.02};
       },
       "tap.duration_s", "[0.05, 0.02]"},
      {[](SignalOptions& o) {
         o.tap.peak_ratio = {-1, 2};
       },
       "tap.peak_ratio", "[-1, 2]"},
      {[](SignalOptions& o) {
         o.tap.interval.range = {0.05, 0.3};
       },
       "tap.interval.range", "[0.05, 0.3]"},
      {[](SignalOptions& o) {
         o.tap.interval.shape = IntervalShape::normal;
         o.tap.interval.mean = 0.5;
       },
       "tap.interval.mean", "0.5"},
      {[](SignalOptions& o) {
         o.tap.interval.shape = IntervalShape::normal;
         o.tap.interval.stddev = 0;
       },
       "tap.interval.stddev", "0"},
      {[](SignalOptions& o) {
         o.tap.second_ratio = {0, 1};
       },
       "tap.second_ratio", "[0, 1]"},
      {[](SignalOptions& o) {
         o.tap.resonance_hz = {0, 25};
       },
       "tap.resonance_hz", "[0, 25]"},
      {[](SignalOptions& o) {
         o.tap.damping_ratio = {0.1, 1.0};
       },
       "tap.damping_ratio", "[0.1, 1]"},
      {[](SignalOptions& o) {
         o.tap.rebound = {0.2, 1.5};
       },
       "tap.rebound", "[0.2, 1.5]"},
      {[](SignalOptions& o) { o.tap.cross_gain_max = 1.0; }, "tap.cross_gain_max", "1"},
      {[](SignalOptions& o) { o.tap.tail_cutoff = 0; }, "tap.tail_cutoff", "0"},
      {[](SignalOptions& o) {
         o.stop.ramp_s = {0, 1};
       },
       "stop.ramp_s", "[0, 1]"},
      {[](SignalOptions& o) {
         o.stop.settle_s = {-0.1, 1};
       },
       "stop.settle_s", "[-0.1, 1]"},
      {[](SignalOptions& o) {
         o.push.plateau_s = {1, 0.5};
       },
       "push.plateau_s", "[1, 0.5]"},
      {[](SignalOptions& o) { o.push.fluctuation = 0.5; }, "push.fluctuation", "0.5"},
      {[](SignalOptions& o) {
         o.teaching.duration_s = {1, 6};
       },
       "teaching.duration_s", "[1, 6]"},
      {[](SignalOptions& o) {
         o.teaching.force_nm = {-1, 6};
       },
       "teaching.force_nm", "[-1, 6]"},
      {[](SignalOptions& o) {
         o.pseudo.cruise_s = {0.2, 1};
       },
       "pseudo.cruise_s", "[0.2, 1]"},
      {[](SignalOptions& o) {
         o.pseudo.interval_s = {0.05, 0.3};
       },
       "pseudo.interval_s", "[0.05, 0.3]"},
      {[](SignalOptions& o) { o.pseudo.min_motion_deg = -1; }, "pseudo.min_motion_deg", "-1"},
      {[](SignalOptions& o) { o.motion.damping_per_scale = 0; }, "motion.damping_per_scale", "0"},
      {[](SignalOptions& o) { o.motion.time_constant_s = 0; }, "motion.time_constant_s", "0"},
      {[](SignalOptions& o) {
         o.motion.home_pose = {0, 1};
       },
       "motion.home_pose", "[0, 1]"},
      {[](SignalOptions& o) { o.motion.pose_spread_rad = 4; }, "motion.pose_spread_rad", "4"},
      {[](SignalOptions& o) {
         o.noise.tau_std = {0.1, 0.1};
       },
       "noise.tau_std", "[0.1, 0.1]"},
      {[](SignalOptions& o) { o.noise.dq_std = -1; }, "noise.dq_std", "-1"},
      // Teaching needs a force-free stretch, which needs a double tap to get there.
      {[](SignalOptions& o) { o.events.double_tap.count = 0; }, "events.double_tap", "0 per log"},
      // Worst case of the default event mix does not fit into 20 s.
      {[](SignalOptions& o) { o.duration_s = 20; }, "duration_s", "20"},
  };
  for (const Case& c : cases) {
    SignalOptions o;
    c.set(o);
    const std::string msg = error_of([&] { o.validate(); });
    EXPECT_NE(msg.find("signal option " + c.field + " = " + c.value + ":"), std::string::npos)
        << "field " << c.field << ": " << msg;
    EXPECT_THROW((void)sim::GenerateSignals(o), ConfigError) << c.field;
  }
}

TEST(Options, CountsFromRatesAndOverrides) {
  SignalOptions o;
  o.duration_s = 100;  // 5/3 min: 5, 3.33, 1.67, 2.5, 2.5 events (halves round away from zero)
  EXPECT_EQ(o.counts(), (EventCounts{5, 3, 2, 3, 3}));
  o.events.push.count = 0;
  o.events.single_tap.count = 4;
  EXPECT_EQ(o.counts().push, 0);
  EXPECT_EQ(o.counts().single_tap, 4);
  o.validate();
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  const auto& c = s.label_counts;
  EXPECT_EQ(c[static_cast<std::size_t>(LabelKind::double_tap)], 5);
  EXPECT_EQ(c[static_cast<std::size_t>(LabelKind::single_tap)], 4);
  EXPECT_EQ(c[static_cast<std::size_t>(LabelKind::pseudo_double_tap)], 2);
  EXPECT_EQ(c[static_cast<std::size_t>(LabelKind::push)], 0);
  // Teaching labels: the teaching events, two per pseudo double tap (lead-in, lead-out) and one
  // per force-free tap (its stopping preamble).
  long long free_taps = 0;
  for (const auto& e : s.truth[0].events) {
    if ((e.kind == LabelKind::double_tap || e.kind == LabelKind::single_tap) &&
        e.state == BehaviorState::force_free) {
      ++free_taps;
    }
  }
  EXPECT_GE(free_taps, 2);  // double taps 2 and 4 at least
  EXPECT_EQ(c[static_cast<std::size_t>(LabelKind::teaching)], 3 + 2 * 2 + free_taps);
  EXPECT_EQ(s.truth[0].events.size(), 5u + 4u + 2u + 3u);
}

}  // namespace
}  // namespace dteach::sim
