// Tests of the signal-level generator: determinism, validation, and that the generated signals
// have the properties their labels and ground truth claim (measured from the samples).
#include "dteach/sim/signals.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/log.hpp"

namespace dteach::sim {
namespace {

using log::BehaviorState;
using log::Index;
using log::JointLog;
using log::LabelKind;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

SignalOptions noiseless(SignalOptions o = {}) {
  o.noise.tau_std = {0.0};
  o.noise.dq_std = 0.0;
  return o;
}

/// Only the given counts of events (every other kind 0).
SignalOptions only(int double_taps, int single_taps, int pseudo, int push, int teaching) {
  SignalOptions o;
  o.events.double_tap.count = double_taps;
  o.events.single_tap.count = single_taps;
  o.events.pseudo_double_tap.count = pseudo;
  o.events.push.count = push;
  o.events.teaching.count = teaching;
  return o;
}

template <typename M>
bool same_bytes(const M& a, const M& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  const auto bytes = static_cast<std::size_t>(a.size()) * sizeof(typename M::Scalar);
  return bytes == 0 || std::memcmp(a.data(), b.data(), bytes) == 0;
}

bool same_log(const JointLog& a, const JointLog& b) {
  if (!same_bytes(a.samples.t, b.samples.t) || !same_bytes(a.samples.state, b.samples.state)) {
    return false;
  }
  for (log::Channel c : log::kAllChannels) {
    if (!same_bytes(a.samples[c], b.samples[c])) return false;
  }
  return a.labels == b.labels && a.meta == b.meta && a.layout == b.layout;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no ConfigError>";
}

/// Integral of ||row|| dt over the samples with t in (t_end - window, t_end] (the recognizer's
/// rectangle rule: each sample contributes its norm times the dt before it).
double window_integral(const JointLog& lg, const SampleMatrix& m, double t_end, double window) {
  double acc = 0.0;
  const auto& t = lg.t();
  for (Index i = 1; i < lg.size(); ++i) {
    if (t[i] <= t_end - window) continue;
    if (t[i] > t_end) break;
    acc += m.row(i).norm() * (t[i] - t[i - 1]);
  }
  return acc;
}

struct Peak {
  double t;
  double value;
};

/// Local maxima of |x| (strictly above the previous sample, not below the next) above `floor`,
/// for samples with t in [a, b].
std::vector<Peak> peaks(const JointLog& lg, int joint0, double a, double b, double floor) {
  std::vector<Peak> out;
  const auto& t = lg.t();
  const auto& x = lg.tau_ext();
  for (Index i = 1; i + 1 < lg.size(); ++i) {
    if (t[i] < a || t[i] > b) continue;
    const double v = std::abs(x(i, joint0));
    if (v > floor && v > std::abs(x(i - 1, joint0)) && v >= std::abs(x(i + 1, joint0))) {
      out.push_back({t[i], v});
    }
  }
  return out;
}

// ----------------------------------------------------------------------------- validation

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

TEST(Options, YamlRoundTripsExactly) {
  SignalOptions o;
  o.seed = 18446744073709551615ULL;
  o.jitter = 0.1 + 0.2;  // not a short decimal: needs the shortest round-trip form
  o.tap.interval.shape = IntervalShape::normal;
  o.noise.tau_std = {0.05};
  o.motion.home_pose = {};
  o.write_tau_ext_true = true;
  o.events.push.count = 4;
  EXPECT_EQ(options_from_yaml(to_yaml(o)), o);
  EXPECT_EQ(options_from_yaml(to_yaml(o, true)), o);
  EXPECT_EQ(to_yaml(o, true).find('\n'), std::string::npos);
}

TEST(Options, YamlNestedAndDottedKeysAgree) {
  const SignalOptions a = options_from_yaml(
      "seed: 5\ntap:\n  duration_s: [0.02, 0.05]\n  interval:\n    shape: normal\n"
      "noise:\n  tau_std: 0.01\nevents:\n  push: {count: 2}\n");
  const SignalOptions b = options_from_yaml(
      "{seed: 5, tap.duration_s: [0.02, 0.05], tap.interval.shape: normal, noise.tau_std: [0.01],"
      " events.push.count: 2}");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.seed, 5u);
  EXPECT_EQ(a.tap.duration_s, (Range{0.02, 0.05}));
  EXPECT_EQ(a.tap.interval.shape, IntervalShape::normal);
  EXPECT_EQ(a.noise.tau_std, std::vector<double>{0.01});
  EXPECT_EQ(a.events.push.count, 2);
  EXPECT_EQ(a.logs, SignalOptions{}.logs);  // untouched keys keep the base
}

TEST(Options, YamlErrorsNameTheKey) {
  auto msg = [](const std::string& text) {
    return error_of([&] { (void)options_from_yaml(text, {}, "test.yaml"); });
  };
  EXPECT_NE(msg("tap:\n  durration_s: [1, 2]\n").find("key 'tap.durration_s': unknown option"),
            std::string::npos);
  EXPECT_NE(msg("logs: many\n").find("key 'logs': expected an integer, got 'many'"),
            std::string::npos);
  EXPECT_NE(msg("tap.duration_s: 0.02\n").find("key 'tap.duration_s': expected [lo, hi]"),
            std::string::npos);
  EXPECT_NE(msg("tap: 3\n").find("key 'tap': expected a map"), std::string::npos);
  EXPECT_NE(msg("tap.interval.shape: poisson\n").find("expected uniform or normal"),
            std::string::npos);
  EXPECT_NE(msg("- 1\n- 2\n").find("test.yaml"), std::string::npos);
  EXPECT_NE(msg("seed: [\n").find("not valid YAML"), std::string::npos);
  // Located at the entry's value: the YAML layer keeps keys as text (dteach/core/yaml.hpp).
  EXPECT_NE(msg("logs: 2\nbogus: 1\n").find("test.yaml, line 2, column 8"), std::string::npos);
}

// ---------------------------------------------------------------------------- determinism

TEST(Determinism, SameSeedIsBitIdentical) {
  SignalOptions o;
  o.seed = 42;
  o.logs = 2;
  o.jitter = 0.3;
  o.write_tau_ext_true = true;
  const SignalSummary a = sim::GenerateSignals(o);
  const SignalSummary b = sim::GenerateSignals(o);
  ASSERT_EQ(a.logs.size(), 2u);
  for (std::size_t i = 0; i < a.logs.size(); ++i) EXPECT_TRUE(same_log(a.logs[i], b.logs[i])) << i;
  EXPECT_EQ(a.full_report(), b.full_report());
}

TEST(Determinism, DifferentSeedOrLogDiffers) {
  SignalOptions o;
  o.logs = 2;
  o.seed = 1;
  const SignalSummary a = sim::GenerateSignals(o);
  o.seed = 2;
  const SignalSummary b = sim::GenerateSignals(o);
  EXPECT_FALSE(same_bytes(a.logs[0].tau_ext(), b.logs[0].tau_ext()));
  EXPECT_NE(a.logs[0].labels, b.logs[0].labels);
  EXPECT_FALSE(same_bytes(a.logs[0].tau_ext(), a.logs[1].tau_ext()));
  EXPECT_NE(a.logs[0].labels, a.logs[1].labels);
  EXPECT_NE(a.logs[0].meta.name, a.logs[1].meta.name);
}

TEST(Determinism, LogDoesNotDependOnLogCount) {
  SignalOptions o;
  o.seed = 9;
  o.logs = 2;
  const SignalSummary a = sim::GenerateSignals(o);
  o.logs = 3;
  const SignalSummary b = sim::GenerateSignals(o);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(same_bytes(a.logs[i].tau_ext(), b.logs[i].tau_ext()));
    EXPECT_TRUE(same_bytes(a.logs[i].dq(), b.logs[i].dq()));
    EXPECT_EQ(a.logs[i].labels, b.logs[i].labels);
  }
}

TEST(Determinism, NoiseDoesNotMoveEvents) {
  SignalOptions o;
  o.seed = 3;
  o.write_tau_ext_true = true;
  const SignalSummary noisy = sim::GenerateSignals(o);
  const SignalSummary clean = sim::GenerateSignals(noiseless(o));
  const JointLog& a = noisy.logs[0];
  const JointLog& b = clean.logs[0];
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_TRUE(same_bytes(a.samples[log::Channel::tau_ext_true], b.tau_ext()));
  EXPECT_TRUE(same_bytes(b.samples[log::Channel::tau_ext_true], b.tau_ext()));
  // The difference is the noise, with the configured standard deviation per joint.
  const SampleMatrix n = a.tau_ext() - b.tau_ext();
  for (Index j = 0; j < 7; ++j) {
    const double sd = std::sqrt(n.col(j).squaredNorm() / static_cast<double>(n.rows()));
    EXPECT_NEAR(sd, o.noise.tau_std[static_cast<std::size_t>(j)],
                0.05 * o.noise.tau_std[static_cast<std::size_t>(j)])
        << j;
  }
  const SampleMatrix m = a.dq() - b.dq();
  EXPECT_NEAR(std::sqrt(m.squaredNorm() / static_cast<double>(m.size())), o.noise.dq_std,
              0.05 * o.noise.dq_std);
}

// ----------------------------------------------------------------------------- structure

TEST(Structure, LogsAreValidLabelsInsideAndDisjoint) {
  SignalOptions o;
  o.seed = 11;
  o.logs = 3;
  o.jitter = 0.5;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  for (std::size_t i = 0; i < s.logs.size(); ++i) {
    const JointLog& lg = s.logs[i];
    EXPECT_NO_THROW(log::validate(lg, {}, {}));
    EXPECT_EQ(lg.meta.robot, "synthetic-signal");
    EXPECT_EQ(lg.meta.nominal_rate_hz, 100.0);
    EXPECT_NE(lg.meta.source.find("seed=11"), std::string::npos);
    EXPECT_NE(lg.meta.source.find(std::string(kSignalsGenerator)), std::string::npos);
    EXPECT_EQ(options_from_yaml(lg.meta.extra.at("synth_options")), o);
    ASSERT_FALSE(lg.labels.empty());
    for (std::size_t k = 0; k < lg.labels.size(); ++k) {
      const auto& l = lg.labels[k];
      EXPECT_GE(l.t_start, lg.t()[0]);
      EXPECT_LE(l.t_end, lg.t()[lg.size() - 1]);
      EXPECT_LT(l.t_start, l.t_end);
      if (k > 0) {
        EXPECT_LT(lg.labels[k - 1].t_end, l.t_start) << "labels overlap at " << k;
      }
    }
    // Events are separated by at least min_gap_s of quiet, and contain their labels.
    const auto& ev = s.truth[i].events;
    for (std::size_t k = 0; k < ev.size(); ++k) {
      if (k > 0) {
        EXPECT_GE(ev[k].t_start - ev[k - 1].t_end, o.min_gap_s - 1e-9);
      }
      for (const auto& l : ev[k].labels) {
        EXPECT_GE(l.t_start, ev[k].t_start);
        EXPECT_LE(l.t_end, ev[k].t_end);
      }
    }
    EXPECT_GE(ev.front().t_start, o.lead_in_s);
  }
}

TEST(Structure, NoiselessSignalsAreZeroOutsideEventsAndDqZeroWhenLocked) {
  SignalOptions o = noiseless();
  o.seed = 5;
  const SignalSummary s = sim::GenerateSignals(o);
  const JointLog& lg = s.logs[0];
  const auto& ev = s.truth[0].events;
  std::size_t e = 0;
  Index outside = 0, locked = 0;
  for (Index i = 0; i < lg.size(); ++i) {
    const double t = lg.t()[i];
    while (e < ev.size() && t > ev[e].t_end) ++e;
    const bool inside = e < ev.size() && t >= ev[e].t_start;
    if (!inside) {
      ++outside;
      EXPECT_EQ(lg.tau_ext().row(i).cwiseAbs().maxCoeff(), 0.0) << "t " << t;
      EXPECT_EQ(lg.dq().row(i).cwiseAbs().maxCoeff(), 0.0) << "t " << t;
    }
    if (lg.samples.state[i] == static_cast<int>(BehaviorState::locked)) {
      ++locked;
      EXPECT_EQ(lg.dq().row(i).cwiseAbs().maxCoeff(), 0.0) << "t " << t;
    }
  }
  EXPECT_GT(outside, lg.size() / 10);
  EXPECT_GT(locked, lg.size() / 10);
  // q is the integral of dq: constant while locked, moving while taught.
  double moved = 0.0;
  for (Index i = 1; i < lg.size(); ++i) moved += (lg.q().row(i) - lg.q().row(i - 1)).norm();
  EXPECT_GT(moved, 0.5);
}

TEST(Structure, PoseStaysNearHome) {
  // q integrates the taught motion; the human steers joints that strayed > 0.5 rad back home,
  // so over many teaching events the arm stays in a plausible workspace.
  SignalOptions o;
  o.seed = 7;
  o.logs = 6;
  o.duration_s = 240;
  const SignalSummary s = sim::GenerateSignals(o);
  double worst = 0.0;
  for (const auto& lg : s.logs) {
    for (Index i = 0; i < lg.size(); ++i) {
      for (Index j = 0; j < 7; ++j) {
        worst = std::max(worst,
                         std::abs(lg.q()(i, j) - o.motion.home_pose[static_cast<std::size_t>(j)]));
      }
    }
  }
  EXPECT_LT(worst, 2.0);
  EXPECT_GT(worst, 0.5);  // but it does move
}

TEST(Structure, StateFollowsTheDoubleTaps) {
  SignalOptions o;
  o.seed = 21;
  o.logs = 3;
  const SignalSummary s = sim::GenerateSignals(o);
  for (std::size_t i = 0; i < s.logs.size(); ++i) {
    const JointLog& lg = s.logs[i];
    EXPECT_EQ(lg.samples.state[0], static_cast<int>(BehaviorState::locked));
    bool free_now = false;
    int double_taps = 0, free_samples = 0;
    for (const auto& e : s.truth[i].events) {
      const BehaviorState expected = free_now ? BehaviorState::force_free : BehaviorState::locked;
      EXPECT_EQ(e.state, expected) << log::to_string(e.kind) << " at " << e.t_start;
      if (e.kind == LabelKind::push) {
        EXPECT_EQ(e.state, BehaviorState::locked);
      }
      if (e.kind == LabelKind::teaching || e.kind == LabelKind::pseudo_double_tap) {
        EXPECT_EQ(e.state, BehaviorState::force_free);
      }
      // Every sample of the event carries its state.
      for (Index k = 0; k < lg.size(); ++k) {
        const double t = lg.t()[k];
        if (t < e.t_start || t > e.t_end) continue;
        EXPECT_EQ(lg.samples.state[k], static_cast<int>(expected)) << t;
        free_samples += expected == BehaviorState::force_free;
      }
      if (e.kind == LabelKind::double_tap) {
        ++double_taps;
        free_now = !free_now;
      }
    }
    EXPECT_EQ(double_taps, 6);
    EXPECT_GT(free_samples, 1000);
    // After the last event the state is whatever the double taps left.
    EXPECT_EQ(lg.samples.state[lg.size() - 1],
              static_cast<int>(free_now ? BehaviorState::force_free : BehaviorState::locked));
  }
}

TEST(Structure, JitterGivesNonUniformIncreasingTime) {
  SignalOptions o;
  o.jitter = 0.4;
  const JointLog lg = sim::GenerateSignals(o).logs[0];
  double dmin = 1, dmax = 0;
  for (Index i = 1; i < lg.size(); ++i) {
    const double dt = lg.t()[i] - lg.t()[i - 1];
    ASSERT_GT(dt, 0.0);
    dmin = std::min(dmin, dt);
    dmax = std::max(dmax, dt);
  }
  EXPECT_GE(dmin, 0.6 / 100.0 - 1e-12);
  EXPECT_LE(dmax, 1.4 / 100.0 + 1e-12);
  EXPECT_LT(dmin, 0.8 / 100.0);  // the spread is actually used
  EXPECT_GT(dmax, 1.2 / 100.0);
  // No drift: every sample stays within jitter / rate behind its grid point.
  for (Index i = 0; i < lg.size(); ++i) {
    const double grid = static_cast<double>(i) / 100.0;
    EXPECT_GE(lg.t()[i], grid - 1e-12);
    EXPECT_LT(lg.t()[i], grid + 0.4 / 100.0 + 1e-12);
  }
  o.jitter = 0;
  const JointLog uniform = sim::GenerateSignals(o).logs[0];
  for (Index i = 0; i < uniform.size(); ++i)
    EXPECT_EQ(uniform.t()[i], static_cast<double>(i) / 100.0);
}

// ------------------------------------------------------------------------------- double taps

TEST(DoubleTap, IntervalAndRatioMeasuredFromTheSignal) {
  // Noiseless, no resonance and a fast rate, so the two half-sine peaks are exactly measurable.
  SignalOptions o = noiseless(only(20, 0, 0, 0, 0));
  o.rate_hz = 2000;
  o.tap.rebound = {0.0, 0.0};
  o.duration_s = 120;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  const JointLog& lg = s.logs[0];
  int n = 0;
  for (const auto& e : s.truth[0].events) {
    ASSERT_EQ(e.kind, LabelKind::double_tap);
    const auto& label = e.labels.back();
    ASSERT_EQ(label.kind, LabelKind::double_tap);
    ASSERT_EQ(label.joint, e.joint);
    const int k = e.joint - 1;
    const double scale = o.joint_scale[static_cast<std::size_t>(k)];
    const auto p = peaks(lg, k, label.t_start, label.t_end, 0.1 * scale);
    ASSERT_EQ(p.size(), 2u) << "at " << label.t_start;
    const double interval = p[1].t - p[0].t;
    const double ratio = p[1].value / p[0].value;
    EXPECT_GE(interval, o.tap.interval.range.lo - 1e-3);
    EXPECT_LE(interval, o.tap.interval.range.hi + 1e-3);
    EXPECT_GE(ratio, o.tap.second_ratio.lo - 2e-3);
    EXPECT_LE(ratio, o.tap.second_ratio.hi + 2e-3);
    EXPECT_NEAR(interval, e.interval_s, 1e-3);
    EXPECT_NEAR(ratio, e.amplitude_ratio, 2e-3);
    EXPECT_NEAR(p[0].value, std::abs(e.pulses[0].amplitude),
                2e-3 * std::abs(e.pulses[0].amplitude));
    EXPECT_GE(p[0].value / scale, o.tap.peak_ratio.lo - 2e-3);
    EXPECT_LE(p[0].value / scale, o.tap.peak_ratio.hi + 2e-3);
    // The receptor is the joint with the largest peak / scale, as the paper picks it.
    int best = -1;
    double best_ratio = 0;
    for (int j = 0; j < 7; ++j) {
      double m = 0;
      for (Index i = 0; i < lg.size(); ++i) {
        if (lg.t()[i] >= label.t_start && lg.t()[i] <= label.t_end)
          m = std::max(m, std::abs(lg.tau_ext()(i, j)));
      }
      if (m / o.joint_scale[static_cast<std::size_t>(j)] > best_ratio) {
        best_ratio = m / o.joint_scale[static_cast<std::size_t>(j)];
        best = j;
      }
    }
    EXPECT_EQ(best, k);
    ++n;
  }
  EXPECT_EQ(n, 20);
}

TEST(DoubleTap, TruthSpansTheConfiguredRangesWithResonance) {
  SignalOptions o = only(30, 0, 0, 0, 0);
  o.duration_s = 200;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  double imin = 1, imax = 0, rmin = 2, rmax = 0;
  for (const auto& e : s.truth[0].events) {
    const auto& l = e.labels.back();
    // The label covers both taps and the resonance tail.
    EXPECT_LE(l.t_start, e.pulses[0].t_start);
    EXPECT_GT(l.t_end, e.pulses[1].t_start + e.pulses[1].duration);
    imin = std::min(imin, e.interval_s);
    imax = std::max(imax, e.interval_s);
    rmin = std::min(rmin, e.amplitude_ratio);
    rmax = std::max(rmax, e.amplitude_ratio);
    EXPECT_GE(e.resonance_hz, 8.0);
    EXPECT_LE(e.resonance_hz, 25.0);
  }
  EXPECT_GE(imin, 0.1);
  EXPECT_LE(imax, 0.3);
  EXPECT_LT(imin, 0.15);  // the range is actually covered
  EXPECT_GT(imax, 0.25);
  EXPECT_GE(rmin, 0.6);
  EXPECT_LE(rmax, 1.1);
}

TEST(DoubleTap, NormalIntervalDistribution) {
  SignalOptions o = only(80, 0, 0, 0, 0);
  o.duration_s = 600;
  o.rate_hz = 10;  // the truth is what is checked here; keep the log small
  o.tap.interval = {IntervalShape::normal, {0.1, 0.3}, 0.2, 0.02};
  const SignalSummary s = sim::GenerateSignals(o);
  double sum = 0, sum2 = 0;
  for (const auto& e : s.truth[0].events) {
    EXPECT_GE(e.interval_s, 0.1);
    EXPECT_LE(e.interval_s, 0.3);
    sum += e.interval_s;
    sum2 += e.interval_s * e.interval_s;
  }
  const double n = static_cast<double>(s.truth[0].events.size());
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.2, 0.008);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), 0.02, 0.006);  // uniform would be 0.058
}

TEST(DoubleTap, PreconditionsHoldBeforeEveryTap) {
  // Zero speed and zero force over the paper's s = 0.1 s before the first tap, in both states
  // (in force_free the human has stopped the robot and let go).
  SignalOptions o;
  o.logs = 4;
  const SignalSummary s = sim::GenerateSignals(o);
  int free_taps = 0;
  for (std::size_t i = 0; i < s.logs.size(); ++i) {
    const JointLog& lg = s.logs[i];
    for (const auto& e : s.truth[i].events) {
      if (e.kind != LabelKind::double_tap && e.kind != LabelKind::single_tap) continue;
      const double t0 = e.pulses[0].t_start;
      const double v = kRadToDeg * window_integral(lg, lg.dq(), t0, 0.1);
      const double f = window_integral(lg, lg.tau_ext(), t0, 0.1);
      EXPECT_LT(v, 0.25) << "deg before tap at " << t0;   // half of e_v = 0.5 deg
      EXPECT_LT(f, 0.25) << "Nm s before tap at " << t0;  // half of e_f = 0.5 Nm s
      if (e.state == BehaviorState::force_free) {
        ++free_taps;
        // ... but the robot was moving under a teaching force shortly before.
        ASSERT_EQ(e.labels.front().kind, LabelKind::teaching);
        const double mid = 0.5 * (e.labels.front().t_start + e.labels.front().t_end);
        EXPECT_GT(kRadToDeg * window_integral(lg, lg.dq(), mid, 0.1), 0.05) << mid;
        EXPECT_GE(t0 - e.labels.front().t_end, o.stop.settle_s.lo - 1e-9);
      }
    }
  }
  EXPECT_GT(free_taps, 8);
}

// ------------------------------------------------------------------------------- single taps

/// Resonance frequency from the zero crossings of the receptor torque after the tap.
double zero_crossing_hz(const JointLog& lg, int k, double from, double to) {
  std::vector<double> cross;
  const auto& t = lg.t();
  const auto& x = lg.tau_ext();
  for (Index i = 1; i < lg.size(); ++i) {
    if (t[i - 1] < from || t[i] > to) continue;
    const double a = x(i - 1, k), b = x(i, k);
    if ((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0)) {
      cross.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
    }
  }
  if (cross.size() < 3) return 0.0;
  return static_cast<double>(cross.size() - 1) / (2.0 * (cross.back() - cross.front()));
}

void check_resonance(double rate_hz, std::uint64_t seed) {
  SignalOptions o = noiseless(only(1, 30, 0, 0, 0));
  o.seed = seed;
  o.rate_hz = rate_hz;
  o.duration_s = 200;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  int n = 0;
  for (const auto& e : s.truth[0].events) {
    if (e.kind != LabelKind::single_tap) continue;
    const Pulse& p = e.pulses.at(0);
    const double f =
        zero_crossing_hz(s.logs[0], e.joint - 1, p.t_start + p.duration, e.labels.back().t_end);
    EXPECT_NEAR(f, e.resonance_hz, 0.1 * e.resonance_hz)
        << "rate " << rate_hz << " tap at " << p.t_start << " zeta " << e.damping_ratio;
    ++n;
  }
  EXPECT_EQ(n, 30);
}

TEST(SingleTap, ResonanceFrequencyFromZeroCrossings) {
  check_resonance(2000.0, 1);
  check_resonance(100.0, 2);  // the paper's 100 Hz: 4-12 samples per period still suffice
}

TEST(SingleTap, ResonanceDecaysAndMayExceedTheThreshold) {
  SignalOptions o = noiseless(only(1, 40, 0, 0, 0));
  o.duration_s = 250;
  o.rate_hz = 1000;
  const SignalSummary s = sim::GenerateSignals(o);
  int rebound_over_c1 = 0;
  for (const auto& e : s.truth[0].events) {
    if (e.kind != LabelKind::single_tap) continue;
    const int k = e.joint - 1;
    const double c1 = o.joint_scale[static_cast<std::size_t>(k)];
    const Pulse& p = e.pulses[0];
    const double end = p.t_start + p.duration;
    const auto rebounds = peaks(s.logs[0], k, end, e.labels.back().t_end, 0.0);
    ASSERT_GE(rebounds.size(), 2u);
    EXPECT_LT(rebounds[0].value, std::abs(p.amplitude));
    // Each lobe smaller than the last: a decaying resonance, not a second tap.
    for (std::size_t i = 1; i < rebounds.size(); ++i)
      EXPECT_LT(rebounds[i].value, rebounds[i - 1].value);
    rebound_over_c1 += rebounds[0].value > c1;
  }
  EXPECT_GT(rebound_over_c1, 5);
}

// ------------------------------------------------------------------------- pseudo double taps

TEST(PseudoDoubleTap, RobotMovesThroughoutTheLabel) {
  SignalOptions o = only(1, 0, 6, 0, 0);
  o.logs = 3;
  o.duration_s = 60;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  int n = 0;
  for (std::size_t i = 0; i < s.logs.size(); ++i) {
    const JointLog& lg = s.logs[i];
    for (const auto& l : lg.labels) {
      if (l.kind != LabelKind::pseudo_double_tap) continue;
      ++n;
      double lowest = 1e9;
      for (Index k = 0; k < lg.size(); ++k) {
        const double t = lg.t()[k];
        if (t < l.t_start + 0.1 || t > l.t_end) continue;
        lowest = std::min(lowest, kRadToDeg * window_integral(lg, lg.dq(), t, 0.1));
      }
      EXPECT_GT(lowest, 0.5) << "pseudo at " << l.t_start;
      EXPECT_EQ(lg.samples.state[static_cast<Index>(l.t_start * 100.0) + 1],
                static_cast<int>(BehaviorState::force_free));
    }
  }
  EXPECT_EQ(n, 18);
}

TEST(PseudoDoubleTap, ReceptorTorqueIsBimodal) {
  SignalOptions o = noiseless(only(1, 0, 8, 0, 0));
  o.duration_s = 80;
  o.rate_hz = 1000;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok()) << s.message;
  int n = 0;
  for (const auto& e : s.truth[0].events) {
    if (e.kind != LabelKind::pseudo_double_tap) continue;
    ++n;
    ASSERT_EQ(e.labels.size(), 3u);
    EXPECT_EQ(e.labels[0].kind, LabelKind::teaching);
    EXPECT_EQ(e.labels[2].kind, LabelKind::teaching);
    const auto& l = e.labels[1];
    const int k = e.joint - 1;
    const double c1 = o.joint_scale[static_cast<std::size_t>(k)];
    auto p = peaks(s.logs[0], k, l.t_start, l.t_end, c1);
    ASSERT_GE(p.size(), 2u) << "at " << l.t_start;
    // The two strongest peaks are the humps, of opposite sign, inside the recognizer's window.
    std::sort(p.begin(), p.end(), [](const Peak& a, const Peak& b) { return a.value > b.value; });
    const double t1 = std::min(p[0].t, p[1].t), t2 = std::max(p[0].t, p[1].t);
    EXPECT_GT(t2 - t1, 0.1);
    EXPECT_LT(t2 - t1, 0.3);
    const auto i1 = static_cast<Index>(std::llround(t1 * 1000.0));
    const auto i2 = static_cast<Index>(std::llround(t2 * 1000.0));
    EXPECT_LT(s.logs[0].tau_ext()(i1, k) * s.logs[0].tau_ext()(i2, k), 0.0);
    EXPECT_NEAR(t1, e.pulses[0].t_peak, 0.03);
    EXPECT_NEAR(t2, e.pulses[1].t_peak, 0.03);
  }
  EXPECT_EQ(n, 8);
}

TEST(PseudoDoubleTap, InfeasibleWhenTheRobotCannotMoveEnough) {
  SignalOptions o = only(1, 0, 1, 0, 0);
  o.pseudo.force_nm = {0.0, 0.0};
  o.pseudo.min_motion_deg = 5.0;
  const SignalSummary s = sim::GenerateSignals(o);
  EXPECT_EQ(s.status, SignalStatus::infeasible);
  EXPECT_NE(s.message.find("pseudo.min_motion_deg"), std::string::npos) << s.message;
  EXPECT_TRUE(s.logs.empty());
  EXPECT_NE(s.brief_report().find("infeasible"), std::string::npos);
}

// -------------------------------------------------------------------- pushes, teaching, reports

TEST(PushAndTeaching, ShapesMatchTheirTruth) {
  SignalOptions o = noiseless(only(1, 0, 0, 6, 6));
  o.duration_s = 120;
  const SignalSummary s = sim::GenerateSignals(o);
  ASSERT_TRUE(s.ok());
  const JointLog& lg = s.logs[0];
  int pushes = 0, teachings = 0;
  for (const auto& e : s.truth[0].events) {
    const auto& l = e.labels.front();
    if (e.kind == LabelKind::push) {
      ++pushes;
      const int k = e.joint - 1;
      // On the plateau the principal joint holds the plateau force within the fluctuation.
      for (Index i = 0; i < lg.size(); ++i) {
        const double t = lg.t()[i];
        if (t < l.t_start + e.ramp_up_s || t > l.t_start + e.ramp_up_s + e.plateau_s) continue;
        EXPECT_NEAR(lg.tau_ext()(i, k), e.force_nm,
                    o.push.fluctuation * std::abs(e.force_nm) + 1e-9);
        EXPECT_EQ(lg.dq().row(i).norm(), 0.0);
      }
    } else if (e.kind == LabelKind::teaching) {
      ++teachings;
      double fmax = 0, vmax = 0;
      for (Index i = 0; i < lg.size(); ++i) {
        const double t = lg.t()[i];
        if (t < l.t_start || t > l.t_end) continue;
        fmax = std::max(fmax, lg.tau_ext().row(i).cwiseAbs().maxCoeff());
        vmax = std::max(vmax, lg.dq().row(i).cwiseAbs().maxCoeff());
      }
      EXPECT_LE(fmax, e.force_nm + 1e-9);
      EXPECT_GT(fmax, 0.3 * e.force_nm);
      EXPECT_GT(vmax, 0.0);
      // Steady state of the admittance: at most force / (damping_per_scale * largest scale).
      EXPECT_LE(vmax, e.force_nm / (o.motion.damping_per_scale * 8.0) + 1e-9);
    }
  }
  EXPECT_EQ(pushes, 6);
  EXPECT_EQ(teachings, 6);
}

TEST(Reports, BriefAndFull) {
  SignalOptions o;
  o.seed = 77;
  o.logs = 2;
  const SignalSummary s = sim::GenerateSignals(o);
  const std::string brief = s.brief_report();
  EXPECT_NE(brief.find("seed 77"), std::string::npos);
  EXPECT_NE(brief.find("2 logs"), std::string::npos);
  EXPECT_NE(brief.find("double_tap 12"), std::string::npos) << brief;
  const std::string full = s.full_report();
  std::size_t events = 0;
  for (const auto& t : s.truth) events += t.events.size();
  std::size_t lines = static_cast<std::size_t>(std::count(full.begin(), full.end(), '\n'));
  EXPECT_EQ(lines,
            static_cast<std::size_t>(std::count(brief.begin(), brief.end(), '\n')) + 2 + events);
  EXPECT_NE(full.find("resonance"), std::string::npos);
}

}  // namespace
}  // namespace dteach::sim
