// Signal generator, the waveforms of each kind of event: double taps, single taps with their
// resonance, pseudo double taps, pushes and teaching, measured from the samples against their
// ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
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

// ----------------------------------------------------------------- double taps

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

// ----------------------------------------------------------------- single taps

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

// ---------------------------------------------------------- pseudo double taps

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

// --------------------------------------------------------- pushes and teaching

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

}  // namespace
}  // namespace dteach::sim
