// The teaching state machine of Fig. 10 on synthetic 100 Hz host samples.
#include "dteach/behavior/teaching.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "../common/alloc_counter.hpp"
#include "dteach/behavior/audit.hpp"
#include "dteach/core/error.hpp"
#include "signals.hpp"

namespace dteach::behavior {
namespace {

using test::kDof;
using test::kDt;

struct Drive {
  std::vector<Event> events;
  std::vector<BehaviorState> states;
  std::vector<std::vector<double>> segment_t;  ///< t of each saved segment
  std::vector<Trajectory> segments;
};

/// Drives the machine for `seconds`; q(t) and tau(t) given, dq by difference of q.
Drive drive(TeachingMachine& m, double seconds, const std::function<JointVector(double)>& q_of,
            const std::function<JointVector(double)>& tau_of, long first_tick = 0) {
  Drive r;
  const long n = std::lround(seconds / kDt);
  for (long i = first_tick; i <= first_tick + n; ++i) {
    const double t = static_cast<double>(i) * kDt;
    const JointVector q = q_of(t);
    const JointVector dq = (q_of(t) - q_of(t - kDt)) / kDt;
    const JointVector f = tau_of(t);
    const TeachingOutput& o = m.step({t, {q.data(), 7}, {dq.data(), 7}, {f.data(), 7}});
    for (const Event& e : o.events.view()) r.events.push_back(e);
    r.states.push_back(o.state);
    if (o.segment_done) {
      const RecordedSegment s = m.segment();
      r.segment_t.emplace_back(s.t.begin(), s.t.end());
      r.segments.push_back(make_trajectory(s, kDof, m.params().median_window, "s", "", "", ""));
    }
  }
  return r;
}

JointVector still(double /*t*/) { return JointVector::Zero(kDof); }

std::vector<Event> transitions(const std::vector<Event>& ev) {
  std::vector<Event> out;
  for (const Event& e : ev) {
    if (e.transition()) out.push_back(e);
  }
  return out;
}

TEST(TeachingParams, DefaultsAreValidAndBadValuesNamed) {
  EXPECT_NO_THROW(TeachingParams{}.validate(7));
  auto expect_bad = [](auto mutate, const char* field) {
    TeachingParams p;
    mutate(p);
    try {
      p.validate(7);
      FAIL() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_bad([](TeachingParams& p) { p.teach_force = 0.0; },
             "teaching parameter teach_force = 0: must be a finite number > 0 [Nm]");
  expect_bad([](TeachingParams& p) { p.idle_timeout_s = -1.0; },
             "teaching parameter idle_timeout_s = -1: must be a finite number >= 0 (0 disables "
             "the timeout)");
  expect_bad([](TeachingParams& p) { p.median_window = 4; },
             "teaching parameter median_window = 4: must be odd and >= 1 samples");
  expect_bad([](TeachingParams& p) { p.min_segment_s = -0.1; },
             "teaching parameter min_segment_s = -0.1: must be a finite number >= 0");
  expect_bad([](TeachingParams& p) { p.max_points = 1; },
             "teaching parameter max_points = 1: must be in [2, 1e8]");
  expect_bad([](TeachingParams& p) { p.recognizer.c1 = {8, 8}; }, "c1");
}

TEST(Teaching, StartsLockedAndOnlyADoubleTapMakesItForceFree) {
  // Quiet, then a single tap, a 2 s push (trapezoid, 15 Nm on joint 1), then a double tap on
  // joint 4 at 6.0 s: only the last frees the arm, at the recognizer's decision (the sample after
  // the second peak: 6.0 + 0.2 + 0.02 + 0.01 = 6.23 s).
  TeachingMachine m(TeachingParams{}, kDof);
  std::vector<test::Pulse> pulses{{2, 1.0, 0.03, 20.0, false}, {0, 2.5, 2.0, 15.0, true}};
  for (const auto& p : test::double_tap(3, 6.0)) pulses.push_back(p);
  const Drive r = drive(m, 7.0, still, [&](double t) { return test::torque_at(t, pulses); });
  const auto tr = transitions(r.events);
  ASSERT_EQ(tr.size(), 2u);
  EXPECT_EQ(tr[0].trigger, Trigger::start);
  EXPECT_EQ(tr[0].from, BehaviorState::closed);
  EXPECT_EQ(tr[0].to, BehaviorState::locked);
  EXPECT_EQ(tr[1].trigger, Trigger::double_tap);
  EXPECT_EQ(tr[1].to, BehaviorState::force_free);
  EXPECT_EQ(tr[1].joint, 3);
  EXPECT_NEAR(tr[1].t, 6.23, 1e-9);
  // The single tap was a rejected candidate, with its reason.
  int rejected = 0;
  for (const Event& e : r.events) {
    if (e.trigger == Trigger::tap_rejected) {
      ++rejected;
      EXPECT_EQ(e.to, BehaviorState::locked);
      EXPECT_FALSE(e.tap.recognized);
    }
  }
  EXPECT_GE(rejected, 1);
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    const double t = static_cast<double>(i) * kDt;
    EXPECT_EQ(r.states[i], t < 6.23 - 1e-9 ? BehaviorState::locked : BehaviorState::force_free)
        << t;
  }
}

TEST(Teaching, RecordsAndLocksOnADoubleTapSavingTheSegmentBeforeIt) {
  // Enter force-free at 1.23 s; the human guides joint 1 from 0 to 0.5 rad over 2-4 s with a
  // 0.5 Nm teaching force, stops at 4 s, lets go; at 4.5 s a double tap locks (decided 4.73 s).
  // The segment holds every sample from 1.23 s to the last before the second tap's excursion
  // began... precisely: the excursion of the first tap starts at its first sample over c1
  // (joint 4: c1 = 4 Nm; 20 sin(pi (t - 4.5)/0.04) > 4 first at 4.51 s), so the last point is 4.50
  // s.
  TeachingParams p;
  p.idle_timeout_s = 0.0;
  TeachingMachine m(p, kDof);
  std::vector<test::Pulse> taps = test::double_tap(3, 1.0);
  for (const auto& x : test::double_tap(3, 4.5)) taps.push_back(x);
  auto q_of = [](double t) {
    JointVector q = JointVector::Zero(kDof);
    q[0] = t < 2.0 ? 0.0 : (t > 4.0 ? 0.5 : 0.25 * (t - 2.0));
    return q;
  };
  auto tau_of = [&](double t) {
    JointVector f = test::torque_at(t, taps);
    if (t >= 2.0 && t <= 4.0) f[0] += 0.5;
    return f;
  };
  const Drive r = drive(m, 6.0, q_of, tau_of);
  const auto tr = transitions(r.events);
  for (const Event& e : r.events)
    std::printf("%.3f %s %s\n", e.t, std::string(to_string(e.trigger)).c_str(),
                event_text(e).c_str());
  ASSERT_EQ(tr.size(), 3u);
  EXPECT_NEAR(tr[1].t, 1.23, 1e-9);
  EXPECT_EQ(tr[2].trigger, Trigger::double_tap);
  EXPECT_EQ(tr[2].to, BehaviorState::locked);
  EXPECT_NEAR(tr[2].t, 4.73, 1e-9);
  ASSERT_EQ(r.segment_t.size(), 1u);
  const auto& st = r.segment_t[0];
  EXPECT_NEAR(st.front(), 1.23, 1e-9);
  EXPECT_NEAR(st.back(), 4.50, 1e-9);
  EXPECT_EQ(st.size(), 328u);  // (4.50 - 1.23) / 0.01 + 1
  EXPECT_EQ(tr[2].point, 328);
  const Trajectory& tj = r.segments[0];
  EXPECT_EQ(tj.end_reason, "double_tap");
  EXPECT_EQ(tj.filter_window, 5);
  EXPECT_DOUBLE_EQ(tj.q(tj.size() - 1, 0), 0.5);
  // Median of a ramp is the ramp: the filtered q equals q_of at the points of the ramp.
  EXPECT_NEAR(tj.q(200, 0), q_of(tj.t[200])[0], 1e-12);
}

TEST(Teaching, OneSecondWithoutTeachingForceLocks) {
  // Enter at 1.23 s; teaching force 0.5 Nm (> 0.1) from 1.5 to 3.0 s; nothing after. The last
  // sample with force is 3.00 s, so the lock is at the first sample with t - 3.00 >= 1 s: 4.00 s.
  TeachingMachine m(TeachingParams{}, kDof);
  const auto taps = test::double_tap(3, 1.0);
  auto q_of = [](double t) {
    JointVector q = JointVector::Zero(kDof);
    q[1] = t < 1.5 ? 0.0 : (t > 3.0 ? 0.3 : 0.2 * (t - 1.5));
    return q;
  };
  auto tau_of = [&](double t) {
    JointVector f = test::torque_at(t, taps);
    if (t >= 1.5 - 1e-9 && t <= 3.0 + 1e-9) f[1] += 0.5;
    return f;
  };
  const Drive r = drive(m, 6.0, q_of, tau_of);
  const auto tr = transitions(r.events);
  for (const Event& e : r.events)
    std::printf("%.3f %s %s\n", e.t, std::string(to_string(e.trigger)).c_str(),
                event_text(e).c_str());
  ASSERT_EQ(tr.size(), 3u);
  EXPECT_EQ(tr[2].trigger, Trigger::no_teaching_force);
  EXPECT_NEAR(tr[2].t, 4.00, 1e-9);
  EXPECT_NEAR(tr[2].value, 1.0, 1e-9);
  ASSERT_EQ(r.segment_t.size(), 1u);
  EXPECT_NEAR(r.segment_t[0].back(), 3.00, 1e-9);  // trimmed at the last effective force
}

TEST(Teaching, AForceFreeStateNobodyTouchesLocksAfterOneSecondAndSavesNothing) {
  TeachingMachine m(TeachingParams{}, kDof);
  const auto taps = test::double_tap(3, 1.0);
  const Drive r = drive(m, 4.0, still, [&](double t) { return test::torque_at(t, taps); });
  const auto tr = transitions(r.events);
  for (const Event& e : r.events)
    std::printf("%.3f %s %s\n", e.t, std::string(to_string(e.trigger)).c_str(),
                event_text(e).c_str());
  ASSERT_EQ(tr.size(), 3u);
  EXPECT_EQ(tr[2].trigger, Trigger::no_teaching_force);
  // The tail of the second tap (>0.1 Nm) is the last "force": 20 sin(pi u) > 0.1 until the
  // end of the pulse at 1.24 s, sampled last at 1.23 s, so the lock comes at 2.23 s.
  EXPECT_NEAR(tr[2].t, 2.23, 1e-9);
  EXPECT_EQ(tr[2].point, 0);  // too short: not saved
  EXPECT_TRUE(r.segment_t.empty());
}

TEST(Teaching, TimeoutZeroKeepsForceFreeUntilADoubleTap) {
  TeachingParams p;
  p.idle_timeout_s = 0.0;
  TeachingMachine m(p, kDof);
  const auto taps = test::double_tap(3, 1.0);
  const Drive r = drive(m, 20.0, still, [&](double t) { return test::torque_at(t, taps); });
  EXPECT_EQ(r.states.back(), BehaviorState::force_free);
  const TeachingOutput& o = m.finish(20.0);
  ASSERT_EQ(o.events.count, 1);
  EXPECT_EQ(o.events.items[0].trigger, Trigger::session_end);
  EXPECT_TRUE(o.segment_done);           // 18.8 s of (still) points
  EXPECT_EQ(m.segment().size(), 1878u);  // 1.23 .. 20.00 s
}

TEST(Teaching, ADoubleTapThatBeganBeforeTheLockDoesNotFreeTheArm) {
  // T9. Force-free from the double tap at 0.5 s (decided 0.73 s); the buffer of 100 points is
  // full at the 100th sample, 0.73 + 0.99 = 1.72 s, and locks. The next double tap's first tap
  // (1.65-1.69 s) is still in force-free, its second (1.85 s) after the lock: recognized at
  // 1.88 s, but it began before the lock, so the arm stays locked. A fresh double tap at 3.0 s
  // frees it (decided 3.23 s).
  TeachingParams p;
  p.idle_timeout_s = 0.0;
  p.max_points = 100;
  TeachingMachine m(p, kDof);
  std::vector<test::Pulse> taps = test::double_tap(0, 0.5);
  for (double t0 : {1.65, 3.0}) {
    const auto more = test::double_tap(0, t0);
    taps.insert(taps.end(), more.begin(), more.end());
  }
  const Drive r = drive(m, 4.0, still, [&](double t) { return test::torque_at(t, taps); });
  const auto tr = transitions(r.events);
  ASSERT_EQ(tr.size(), 4u);  // start, free, full, free
  EXPECT_EQ(tr[1].to, BehaviorState::force_free);
  EXPECT_NEAR(tr[1].t, 0.73, 1e-9);
  EXPECT_EQ(tr[2].trigger, Trigger::segment_full);
  EXPECT_GT(tr[2].t, 1.69);  // the set-up: the lock falls between the two taps
  EXPECT_LT(tr[2].t, 1.85);
  EXPECT_EQ(tr[3].from, BehaviorState::locked);
  EXPECT_EQ(tr[3].to, BehaviorState::force_free);
  EXPECT_NEAR(tr[3].t, 3.23, 1e-9);
  // The stale one is a notice with its start and the lock time.
  int stale = 0;
  for (const Event& e : r.events) {
    if (e.trigger != Trigger::tap_rejected || !e.tap.recognized) continue;
    ++stale;
    EXPECT_NEAR(e.t, 1.88, 1e-9);
    EXPECT_LT(e.value, e.threshold);
    EXPECT_DOUBLE_EQ(e.threshold, tr[2].t);
    EXPECT_NE(event_text(e).find("began before"), std::string::npos) << event_text(e);
  }
  EXPECT_EQ(stale, 1);
  EXPECT_EQ(m.state().double_taps, 2);
}

TEST(Teaching, StepDoesNotAllocate) {
  TeachingMachine m(TeachingParams{}, kDof);
  const auto taps = test::double_tap(3, 1.0);
  std::vector<JointVector> f;
  for (int i = 0; i < 500; ++i) f.push_back(test::torque_at(i * kDt, taps));
  const JointVector q = JointVector::Zero(kDof);
  const long before = test::allocations();
  for (int i = 0; i < 500; ++i)
    m.step({i * kDt, {q.data(), 7}, {q.data(), 7}, {f[static_cast<std::size_t>(i)].data(), 7}});
  const long after = test::allocations();
#ifdef DTEACH_COUNTS_ALLOCS
  EXPECT_EQ(after - before, 0);
#endif
  // It went force-free at 1.23 s and locked again 1 s later (nobody taught).
  EXPECT_EQ(m.state().double_taps, 1);
  EXPECT_EQ(m.state().segments, 1);
  EXPECT_EQ(m.state().state, BehaviorState::locked);
}

TEST(Teaching, StandstillOffsetRemovalLetsTheOneSecondRuleLock) {
  // A real estimate's standstill offsets (0.3-0.9 Nm per joint, ||.|| = 1.7 Nm) are always above
  // teach_force = 0.1 Nm: without offset removal force-free never times out. With standstill
  // removal (bias found while locked and still, 0.5 s in) the double tap at 1.0 s frees the arm at
  // 1.23 s and nothing but the offsets follows, so it locks 1 s after the tap's last force sample.
  const std::vector<double> offsets = {0.6, -0.9, 0.3, 0.8, -0.5, 0.4, -0.7};
  const std::vector<test::Pulse> taps = test::double_tap(3, 1.0);
  auto tau_of = [&](double t) {
    JointVector f = test::torque_at(t, taps);
    for (int j = 0; j < kDof; ++j) f[j] += offsets[static_cast<std::size_t>(j)];
    return f;
  };
  for (const auto mode : {recognizer::ZeroOffset::none, recognizer::ZeroOffset::standstill}) {
    TeachingParams p;
    p.offset.mode = mode;
    TeachingMachine m(p, kDof);
    const auto tr = transitions(drive(m, 5.0, still, tau_of).events);
    ASSERT_GE(tr.size(), 2u);
    EXPECT_EQ(tr[1].trigger, Trigger::double_tap);
    EXPECT_NEAR(tr[1].t, 1.23, 1e-9);
    if (mode == recognizer::ZeroOffset::none) {
      EXPECT_EQ(tr.size(), 2u) << "force-free must not time out: ||tau_ext|| stays 1.7 Nm";
    } else {
      ASSERT_EQ(tr.size(), 3u);
      EXPECT_EQ(tr[2].trigger, Trigger::no_teaching_force);
      // The tap's tail is the last force (> 0.1 Nm): within 1.2 s of entering force-free.
      EXPECT_GT(tr[2].t, 2.2);
      EXPECT_LT(tr[2].t, 2.45);
    }
  }
}

}  // namespace
}  // namespace dteach::behavior
