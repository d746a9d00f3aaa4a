// Per-state recognizer sets in the teaching machine (docs/behavior.md, T10): the locked set
// decides while locked, the force-free set in force-free, and a candidate that began before a
// switch does not switch back. Hand-constructed 100 Hz samples of a 2-joint arm.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "dteach/behavior/teaching.hpp"

namespace dteach::behavior {
namespace {

constexpr double kDt = 0.01;
constexpr int kDof = 2;

/// A tap on joint 1 peaking `peak` Nm at tick k: peak/2, peak, peak/2 (one-sample peak,
/// confirmed at k+1, R1). c1 = 2 Nm below: the first sample over it is k-1 when peak/2 > 2.
void tap(std::map<long, double>& f, long k, double peak) {
  f[k - 1] = peak / 2;
  f[k] = peak;
  f[k + 1] = peak / 2;
}

struct Outcome {
  std::vector<Event> transitions;
  std::vector<Event> notices;
  BehaviorState final_state = BehaviorState::closed;
};

/// Runs `ticks` samples of a still arm (q = dq = 0) with joint 1's torque from `f` (0 elsewhere).
Outcome run_session(const TeachingParams& p, const std::map<long, double>& f, long ticks) {
  TeachingMachine m(p, kDof);
  Outcome r;
  const std::vector<double> zero(kDof, 0.0);
  for (long i = 0; i <= ticks; ++i) {
    std::vector<double> tau(kDof, 0.0);
    if (auto it = f.find(i); it != f.end()) tau[0] = it->second;
    const TeachingOutput& o = m.step({static_cast<double>(i) * kDt, zero, zero, tau});
    for (const Event& e : o.events.view())
      (e.transition() ? r.transitions : r.notices).push_back(e);
    r.final_state = o.state;
  }
  return r;
}

recognizer::Params set_with_a(double a) {
  recognizer::Params p;
  p.c1 = {2, 2};
  p.a = a;
  return p;
}

/// Locked: Table 2's a = 0.99; force-free: a = 0.5. No idle timeout, so only taps switch.
TeachingParams per_state(double locked_a, double free_a) {
  TeachingParams p;
  p.recognizer = set_with_a(locked_a);
  p.force_free_recognizer = set_with_a(free_a);
  p.idle_timeout_s = 0.0;
  return p;
}

// Pattern A: two equal 5 Nm taps 0.2 s apart (t = 1.00, 1.20): c2 = a p1 <= 4.95 < 5 for both
// sets, recognized at the sample after the second peak, t = 1.21. Pattern B: 5 Nm then 3.5 Nm
// 0.2 s later (t = 3.00, 3.20): the second tap is 0.7 of the first, so it passes c2 = 0.5 * 5 =
// 2.5 (force-free set: recognized at t = 3.21) but not c2 = 0.99 * 5 = 4.95 (locked set: a
// spike below c2 is resonance, R6, and at t_p1 + t2 = 3.30 the candidate ends
// second_peak_too_small).
std::map<long, double> unlock_then_weak_second_tap() {
  std::map<long, double> f;
  tap(f, 100, 5.0);
  tap(f, 120, 5.0);
  tap(f, 300, 5.0);
  tap(f, 320, 3.5);
  return f;
}

TEST(TeachingSets, AWeakSecondTapLocksUnderTheForceFreeSet) {
  const Outcome r = run_session(per_state(0.99, 0.5), unlock_then_weak_second_tap(), 400);
  ASSERT_EQ(r.transitions.size(), 3u);
  EXPECT_EQ(r.transitions[0].trigger, Trigger::start);
  EXPECT_EQ(r.transitions[1].to, BehaviorState::force_free);
  EXPECT_NEAR(r.transitions[1].t, 1.21, 1e-9);
  EXPECT_EQ(r.transitions[2].from, BehaviorState::force_free);
  EXPECT_EQ(r.transitions[2].to, BehaviorState::locked);
  EXPECT_EQ(r.transitions[2].trigger, Trigger::double_tap);
  EXPECT_NEAR(r.transitions[2].t, 3.21, 1e-9);
  EXPECT_NEAR(r.transitions[2].tap.c2, 2.5, 1e-12);  // the force-free set's c2 = 0.5 * 5
  EXPECT_EQ(r.final_state, BehaviorState::locked);
  // The locked set, now deciding, ends its own candidate on pattern B (begun at 2.99, in
  // force-free) at 3.30: a notice, as every rejection of the deciding set (T7), no transition.
  ASSERT_EQ(r.notices.size(), 1u);
  EXPECT_EQ(r.notices[0].tap.reason, recognizer::Reason::second_peak_too_small);
  EXPECT_NEAR(r.notices[0].t, 3.30, 1e-9);
}

TEST(TeachingSets, TheSameTapsAreRejectedUnderTheLockedSet) {
  // One set everywhere (the locked one): pattern B is a notice and the arm stays force-free.
  TeachingParams p = per_state(0.99, 0.99);
  ASSERT_FALSE(p.per_state());
  const Outcome r = run_session(p, unlock_then_weak_second_tap(), 400);
  ASSERT_EQ(r.transitions.size(), 2u);
  EXPECT_EQ(r.final_state, BehaviorState::force_free);
  ASSERT_EQ(r.notices.size(), 1u);
  EXPECT_EQ(r.notices[0].trigger, Trigger::tap_rejected);
  EXPECT_EQ(r.notices[0].tap.reason, recognizer::Reason::second_peak_too_small);
  EXPECT_NEAR(r.notices[0].t, 3.30, 1e-9);
}

TEST(TeachingSets, WhileLockedTheLockedSetDecides) {
  // Pattern B first, on the locked arm: the force-free set would accept it, the locked one
  // rejects it (second_peak_too_small at 1.00 + 0.3), so the arm stays locked.
  std::map<long, double> f;
  tap(f, 100, 5.0);
  tap(f, 120, 3.5);
  const Outcome r = run_session(per_state(0.99, 0.5), f, 200);
  ASSERT_EQ(r.transitions.size(), 1u);  // start only
  EXPECT_EQ(r.final_state, BehaviorState::locked);
  ASSERT_EQ(r.notices.size(), 1u);
  EXPECT_EQ(r.notices[0].tap.reason, recognizer::Reason::second_peak_too_small);
  EXPECT_NEAR(r.notices[0].t, 1.30, 1e-9);
}

TEST(TeachingSets, ACandidateOpenAtTheSwitchDoesNotSwitchBack) {
  // 5 Nm at t = 1.00, 3.5 Nm at 1.15, 5.5 Nm at 1.25. Locked set a = 0.5 (c2 = 2.5): the 3.5 Nm
  // tap completes a double tap, t_v = 0.15, unlocking at 1.16. The force-free set a = 0.99
  // (c2 = 4.95) takes 3.5 Nm for resonance and its candidate, open at the switch, is recognized
  // with the 5.5 Nm tap at 1.26 (t_v = 0.25). It began at 0.99, before force-free was entered:
  // a notice (value = its t_start, threshold = the switch time), not a lock.
  std::map<long, double> f;
  tap(f, 100, 5.0);
  tap(f, 115, 3.5);
  tap(f, 125, 5.5);
  const Outcome r = run_session(per_state(0.5, 0.99), f, 200);
  ASSERT_EQ(r.transitions.size(), 2u);
  EXPECT_NEAR(r.transitions[1].t, 1.16, 1e-9);
  EXPECT_EQ(r.final_state, BehaviorState::force_free);
  ASSERT_EQ(r.notices.size(), 1u);
  const Event& n = r.notices[0];
  EXPECT_EQ(n.trigger, Trigger::tap_rejected);
  EXPECT_TRUE(n.tap.recognized);
  EXPECT_NEAR(n.t, 1.26, 1e-9);
  EXPECT_NEAR(n.value, 0.99, 1e-9);
  EXPECT_NEAR(n.threshold, 1.16, 1e-9);
}

}  // namespace
}  // namespace dteach::behavior
