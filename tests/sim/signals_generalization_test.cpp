// Signal generator, the options that test generalization (issue #20): fast double taps (two taps
// closer than t1, a negative), the resonance drawn once per log, the shipped `generalization`
// profile and the held-out set generated from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/sim/signals.hpp"
#include "signals_fixture.hpp"

namespace dteach::sim {
namespace {

using log::BehaviorState;
using log::JointLog;
using log::LabelKind;
using namespace signals_fixture;

namespace fs = std::filesystem;

const fs::path kSource = DTEACH_SOURCE_DIR;
const fs::path kProfile = kSource / "datasets" / "signals-generalization.yaml";
const fs::path kHeldOut = kSource / "datasets" / "signals-heldout" / "heldout.h5";
/// The held-out set's documented command (datasets/signals-heldout/README.md).
constexpr std::uint64_t kHeldOutSeed = 20000;
constexpr int kHeldOutLogs = 4;

// ------------------------------------------------------------------------------------ options

TEST(Generalization, NewOptionsAtTheirDefaultsAreLeftOutOfTheYaml) {
  // Logs generated with the defaults carry to_yaml(options, true) in their metadata: it must not
  // name options that did not exist when those logs were first written.
  for (const bool flow : {false, true}) {
    const std::string y = to_yaml(SignalOptions{}, flow);
    EXPECT_EQ(y.find("fast_double_tap"), std::string::npos) << y;
    EXPECT_EQ(y.find("fast_interval"), std::string::npos);
    EXPECT_EQ(y.find("resonance_per_log"), std::string::npos);
  }
  SignalOptions o;
  o.events.fast_double_tap.per_minute = 2.5;
  o.tap.fast_interval = {0.065, 0.075};
  o.tap.resonance_per_log = true;
  for (const bool flow : {false, true}) {
    const std::string y = to_yaml(o, flow);
    EXPECT_NE(y.find("fast_double_tap"), std::string::npos) << y;
    EXPECT_NE(y.find("fast_interval: [0.065, 0.075]"), std::string::npos) << y;
    EXPECT_NE(y.find("resonance_per_log: true"), std::string::npos) << y;
    EXPECT_EQ(options_from_yaml(y), o);
  }
  // Only the option that differs is written.
  SignalOptions one;
  one.tap.resonance_per_log = true;
  const std::string y = to_yaml(one, true);
  EXPECT_NE(y.find("tap.resonance_per_log: true"), std::string::npos);
  EXPECT_EQ(y.find("fast_interval"), std::string::npos);
  // Without fast double taps the event counts read as before (they are in every log's source).
  EXPECT_EQ(SignalOptions{}.counts().fast_double_tap, 0);
}

TEST(Generalization, FastIntervalIsValidated) {
  SignalOptions o;
  o.tap.fast_interval = {0.05, 0.08};  // lo under the default tap.duration_s.hi 0.06
  EXPECT_EQ(error_of([&] { o.validate(); }),
            "signal option tap.fast_interval = [0.05, 0.08]: lo must be >= tap.duration_s.hi "
            "(0.06) so the two taps of a fast double tap cannot overlap");
  o.tap.fast_interval = {0.06, 0.12};  // hi above the double tap's shortest interval 0.1
  EXPECT_EQ(error_of([&] { o.validate(); }),
            "signal option tap.fast_interval = [0.06, 0.12]: hi must be <= tap.interval.range.lo "
            "(0.1) so a fast double tap (a negative) is never as slow as a double tap");
  o.tap.fast_interval = {0.08, 0.07};
  EXPECT_EQ(error_of([&] { o.validate(); }),
            "signal option tap.fast_interval = [0.08, 0.07]: lo must be <= hi");
  o = SignalOptions{};
  o.events.fast_double_tap.count = -2;
  EXPECT_NE(error_of([&] { o.validate(); }).find("events.fast_double_tap.count = -2"),
            std::string::npos);
  // Each fast double tap needs room: 200 of them do not fit into 120 s.
  o.events.fast_double_tap.count = 200;
  EXPECT_NE(error_of([&] { o.validate(); }).find("too short for"), std::string::npos);
}

// ---------------------------------------------------------------------------- fast double taps

TEST(Generalization, FastDoubleTapsAreNegativesCloserThanT1) {
  // Noiseless, no resonance and 2 kHz, so the half-sine peaks are measurable to 0.5 ms.
  SignalOptions o = noiseless(only(3, 0, 0, 0, 0));
  o.events.fast_double_tap.count = 12;
  o.rate_hz = 2000;
  o.duration_s = 150;
  o.tap.rebound = {0.0, 0.0};
  o.seed = 4;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  const JointLog& lg = s.logs[0];
  int fast = 0, fast_free = 0, doubles = 0;
  bool free_now = false;
  for (const auto& e : s.truth[0].events) {
    const BehaviorState expected = free_now ? BehaviorState::force_free : BehaviorState::locked;
    EXPECT_EQ(e.state, expected);
    if (e.kind == LabelKind::double_tap) {
      EXPECT_FALSE(e.fast_taps);
      ++doubles;
      free_now = !free_now;  // only genuine double taps toggle
      continue;
    }
    ASSERT_TRUE(e.fast_taps);
    ASSERT_EQ(e.kind, LabelKind::pseudo_double_tap);
    const auto& label = e.labels.back();
    ASSERT_EQ(label.kind, LabelKind::pseudo_double_tap);
    ASSERT_EQ(label.joint, e.joint);
    ASSERT_EQ(e.pulses.size(), 2u);
    const int k = e.joint - 1;
    const auto p = peaks(lg, k, label.t_start, label.t_end,
                         0.1 * o.joint_scale[static_cast<std::size_t>(k)]);
    ASSERT_EQ(p.size(), 2u) << "at " << label.t_start;
    // Measured from the samples: inside fast_interval, so under Table 2's t1 = 0.1 s.
    const double interval = p[1].t - p[0].t;
    EXPECT_GE(interval, 0.06 - 1e-3);
    EXPECT_LE(interval, 0.08 + 1e-3);
    EXPECT_NEAR(interval, e.interval_s, 1e-3);
    EXPECT_NEAR(p[1].value / p[0].value, e.amplitude_ratio, 2e-3);
    // Every sample of the event keeps the state it started in.
    for (log::Index i = 0; i < lg.size(); ++i) {
      if (lg.t()[i] < e.t_start || lg.t()[i] > e.t_end) continue;
      ASSERT_EQ(lg.samples.state[i], static_cast<int>(expected));
    }
    ++fast;
    fast_free += e.state == BehaviorState::force_free;
  }
  EXPECT_EQ(fast, 12);
  EXPECT_EQ(doubles, 3);
  EXPECT_GT(fast_free, 0);  // they happen in both states
  EXPECT_LT(fast_free, 12);
  EXPECT_EQ(s.label_counts[static_cast<std::size_t>(LabelKind::pseudo_double_tap)], 12);
  EXPECT_NE(lg.meta.source.find("fast_double_tap 12"), std::string::npos) << lg.meta.source;
  EXPECT_NE(s.full_report().find("fast double tap"), std::string::npos);
}

// ------------------------------------------------------------------------- resonance per log

TEST(Generalization, ResonancePerLogIsOneModePerLog) {
  SignalOptions o = only(6, 10, 0, 0, 0);
  o.logs = 4;
  o.seed = 9;
  o.duration_s = 90;
  o.rate_hz = 10;  // the truth is what is checked here
  o.tap.resonance_per_log = true;
  o.tap.resonance_hz = {25, 50};
  o.tap.damping_ratio = {0.03, 0.15};
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  std::set<double> modes;
  for (const auto& log_truth : s.truth) {
    const auto& first = log_truth.events.front();
    std::set<double> rebounds;
    for (const auto& e : log_truth.events) {
      EXPECT_EQ(e.resonance_hz, first.resonance_hz);
      EXPECT_EQ(e.damping_ratio, first.damping_ratio);
      rebounds.insert(e.rebound);  // still drawn per event
    }
    EXPECT_GT(rebounds.size(), 10u);
    EXPECT_GE(first.resonance_hz, 25.0);
    EXPECT_LE(first.resonance_hz, 50.0);
    EXPECT_GE(first.damping_ratio, 0.03);
    EXPECT_LE(first.damping_ratio, 0.15);
    modes.insert(first.resonance_hz);
  }
  EXPECT_EQ(modes.size(), 4u);  // each log its own
  // Per event (the default) every tap event draws its own mode.
  o.tap.resonance_per_log = false;
  const SignalSummary p = sim::GenerateSignals(o);
  std::set<double> per_event;
  for (const auto& e : p.truth[0].events) per_event.insert(e.resonance_hz);
  EXPECT_EQ(per_event.size(), p.truth[0].events.size());
}

// ------------------------------------------------------------------ the profile and the set

TEST(Generalization, ProfileDrawsWhatItPromises) {
  SignalOptions o = load_options(kProfile);
  o.seed = 1;  // a training seed, as docs/tuning.md uses
  ASSERT_NO_THROW(o.validate());
  EXPECT_EQ(o.tap.second_ratio, (Range{0.4, 1.1}));
  EXPECT_EQ(o.tap.resonance_hz, (Range{25, 50}));
  EXPECT_EQ(o.tap.damping_ratio, (Range{0.03, 0.15}));
  o.logs = 2;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  double rmin = 2, rmax = 0;
  int fast = 0, doubles = 0;
  for (const auto& lt : s.truth) {
    for (const auto& e : lt.events) {
      if (e.kind == LabelKind::double_tap) {
        ++doubles;
        rmin = std::min(rmin, e.amplitude_ratio);
        rmax = std::max(rmax, e.amplitude_ratio);
        EXPECT_GT(e.interval_s, 0.1);
      }
      if (e.fast_taps) {
        ++fast;
        EXPECT_LT(e.interval_s, 0.08 + 1e-12);
      }
      if (!e.pulses.empty() && e.kind != LabelKind::pseudo_double_tap) {
        EXPECT_GE(e.damping_ratio, 0.03);
        EXPECT_LE(e.damping_ratio, 0.15);
      }
    }
  }
  EXPECT_EQ(doubles, 20);  // 5 per minute, 2 logs of 2 minutes
  EXPECT_EQ(fast, 6);      // 1.5 per minute
  EXPECT_LT(rmin, 0.55);   // the range is covered
  EXPECT_GT(rmax, 0.95);
}

TEST(Generalization, HeldOutSetIsWhatItsCommandGenerates) {
  // datasets/signals-heldout/README.md: synth signals --config <profile> --seed 20000 --logs 4.
  ASSERT_TRUE(fs::exists(kHeldOut)) << kHeldOut;
  const std::vector<fs::path> paths{kHeldOut};
  const std::vector<JointLog> stored = log::read_logs(paths);
  SignalOptions o = load_options(kProfile);
  o.seed = kHeldOutSeed;
  o.logs = kHeldOutLogs;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  ASSERT_EQ(stored.size(), s.logs.size());
  for (std::size_t i = 0; i < stored.size(); ++i) {
    SCOPED_TRACE(stored[i].meta.name);
    EXPECT_EQ(stored[i].labels, s.logs[i].labels);
    EXPECT_EQ(stored[i].meta.source, s.logs[i].meta.source);
    ASSERT_EQ(stored[i].size(), s.logs[i].size());
    // Same samples up to a different libm's last bits (signals.hpp, "Reproducibility").
    EXPECT_LT((stored[i].tau_ext() - s.logs[i].tau_ext()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((stored[i].samples.t - s.logs[i].samples.t).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(stored[i].samples.state, s.logs[i].samples.state);
  }
}

}  // namespace
}  // namespace dteach::sim
