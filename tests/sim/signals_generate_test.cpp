// Signal generator, the rendered logs: determinism (seeds, log counts, noise) and the structure
// their labels claim, measured from the samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <set>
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

// ----------------------------------------------------------------- determinism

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

// ------------------------------------------------------------------- structure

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

}  // namespace
}  // namespace dteach::sim
