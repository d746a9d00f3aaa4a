// The playback state machine of Fig. 11 on synthetic 100 Hz host samples. The "robot" is ideal
// unless a test says otherwise: the measured q and dq are the last commanded set point.
#include "dteach/behavior/playback.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "../common/alloc_counter.hpp"
#include "dteach/core/error.hpp"
#include "signals.hpp"

namespace dteach::behavior {
namespace {

using test::kDof;
using test::kDt;

/// A trajectory of `n` points `dt` apart: joint j follows q0_j + amp * sin(2 pi i / n) * (j + 1)
/// / 7.
Trajectory wave(int n, double amp, const JointVector& q0, double dt = kDt) {
  Trajectory tr;
  tr.t.resize(n);
  tr.q.resize(n, kDof);
  tr.dq = SampleMatrix::Zero(n, kDof);
  tr.tau_ext = SampleMatrix::Zero(n, kDof);
  for (int i = 0; i < n; ++i) {
    tr.t[i] = 5.0 + i * dt;  // a source clock that does not start at 0
    for (int j = 0; j < kDof; ++j)
      tr.q(i, j) = q0[j] + amp * std::sin(2 * std::numbers::pi * i / n) * (j + 1) / 7.0;
  }
  return tr;
}

struct Sim {
  PlaybackMachine m;
  JointVector q, dq;
  std::vector<Event> events;
  std::vector<PlaybackOutput> outs;
  long tick = 0;
  Sim(PlaybackParams p, const Trajectory& tr, JointVector q0)
      : m(std::move(p), tr), q(std::move(q0)), dq(JointVector::Zero(kDof)) {}
  /// One tick with contact torque f; `measured_dq` overrides the ideal dq when given.
  const PlaybackOutput& step(const JointVector& f, const JointVector* measured_dq = nullptr,
                             bool stopped = false) {
    const double t = static_cast<double>(tick++) * kDt;
    const JointVector v = measured_dq ? *measured_dq : dq;
    const PlaybackOutput& o = m.step({t, {q.data(), 7}, {v.data(), 7}, {f.data(), 7}, stopped});
    for (const Event& e : o.events.view()) events.push_back(e);
    outs.push_back(o);
    if (o.mode == controller::Mode::position) {  // ideal position control
      dq = (o.q_set - q) / kDt;
      q = o.q_set;
    } else {
      dq.setZero();
    }
    return o;
  }
  double t() const { return static_cast<double>(tick - 1) * kDt; }
  const Event* find(Trigger tr) const {
    for (const Event& e : events) {
      if (e.trigger == tr) return &e;
    }
    return nullptr;
  }
};

JointVector zero() { return JointVector::Zero(kDof); }

TEST(PlaybackParams, DefaultsAreValidAndBadValuesNamed) {
  EXPECT_NO_THROW(PlaybackParams{}.validate(7));
  auto expect_bad = [](auto mutate, const char* field) {
    PlaybackParams p;
    mutate(p);
    try {
      p.validate(7);
      FAIL() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_bad([](PlaybackParams& p) { p.collision_threshold = {1, 2}; },
             "playback parameter collision_threshold: has 2 entries but the robot has 7 joints");
  expect_bad([](PlaybackParams& p) { p.v_max[3] = 0.0; },
             "playback parameter v_max[4] = 0: must be a finite number > 0");
  expect_bad([](PlaybackParams& p) { p.a_max[0] = -1.0; },
             "playback parameter a_max[1] = -1: must be a finite number > 0");
  expect_bad([](PlaybackParams& p) { p.estop_max_s = 0.0; },
             "playback parameter estop_max_s = 0: must be a finite number > 0");
  expect_bad([](PlaybackParams& p) { p.reach_tol = std::nan(""); },
             "playback parameter reach_tol = nan: must be a finite number > 0");
  expect_bad([](PlaybackParams& p) { p.release_s = -1.0; },
             "playback parameter release_s = -1: must be a finite number >= 0");
}

TEST(Playback, BackToStartIsATrapezoidWithinTheLimits) {
  // Start 0.5 rad (joint 1) and 0.1 rad (joint 2) away; v_max 0.5, a_max 1: the normalised
  // limits are s' <= min(0.5/0.5, 0.5/0.1) = 1 /s and s'' <= min(1/0.5, 1/0.1) = 2 /s^2, a
  // trapezoid (s'^2/s'' = 0.5 < 1) of duration 1/1 + 1/2 = 1.5 s (hand calculation).
  const Trajectory tr = wave(100, 0.1, zero());
  JointVector q0 = zero();
  q0[0] = -0.5;
  q0[1] = 0.1;
  Sim s(PlaybackParams{}, tr, q0);
  double vmax = 0.0, amax = 0.0;
  JointVector prev = zero();
  while (s.find(Trigger::reached_start) == nullptr && s.tick < 500) {
    const PlaybackOutput& o = s.step(zero());
    if (o.state != BehaviorState::back_to_start) break;
    vmax = std::max(vmax, o.dq_set.cwiseAbs().maxCoeff());
    amax = std::max(amax, ((o.dq_set - prev) / kDt).cwiseAbs().maxCoeff());
    prev = o.dq_set;
  }
  const Event* r = s.find(Trigger::reached_start);
  ASSERT_NE(r, nullptr);
  EXPECT_NEAR(r->t, 1.5, 1e-9);
  EXPECT_EQ(r->to, BehaviorState::tracking);
  // Measured (the ideal arm: last tick's set point) vs start: the profile's last step,
  // 0.5 s'' h^2 d = 0.5 * 2 * 1e-4 * 0.5 rad.
  EXPECT_NEAR(r->value, 5e-5, 1e-12);
  EXPECT_LE(vmax, 0.5 + 1e-9);
  EXPECT_GT(vmax, 0.49);  // the cruise is reached
  EXPECT_LE(amax, 1.0 + 1e-6);
}

TEST(Playback, ShortBackToStartIsATriangle) {
  // 0.1 rad on one joint: s' <= 5, s'' <= 10, 25/10 >= 1: a triangle of 2/sqrt(10) = 0.632 s.
  const Trajectory tr = wave(50, 0.1, zero());
  JointVector q0 = zero();
  q0[2] = 0.1;
  Sim s(PlaybackParams{}, tr, q0);
  for (int i = 0; i < 100; ++i) s.step(zero());
  const Event* r = s.find(Trigger::reached_start);
  ASSERT_NE(r, nullptr);
  EXPECT_NEAR(r->t, 0.64, 1e-9);  // the first tick at or after 0.632 s
}

TEST(Playback, TracksTheTaughtPointsAtTheirTaughtTiming) {
  const Trajectory tr = wave(150, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  for (int i = 0; i < 300; ++i) s.step(zero());
  const Event* r = s.find(Trigger::reached_start);
  ASSERT_NE(r, nullptr);
  EXPECT_NEAR(r->t, 0.0, 1e-12);  // already there
  // Point i is commanded exactly at t_track0 + i * 10 ms.
  for (std::size_t k = 0; k < s.outs.size(); ++k) {
    const PlaybackOutput& o = s.outs[k];
    if (o.state != BehaviorState::tracking) continue;
    const long i = static_cast<long>(k);
    ASSERT_EQ(o.point, i);
    EXPECT_LT((o.q_set - tr.q.row(i).transpose()).cwiseAbs().maxCoeff(), 1e-12) << i;
  }
  const Event* d = s.find(Trigger::end_of_trajectory);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->t, 1.49, 1e-9);
  EXPECT_EQ(d->point, 149);
  EXPECT_EQ(s.outs.back().state, BehaviorState::done);
  EXPECT_LT((s.outs.back().q_set - tr.q.row(149).transpose()).norm(), 1e-15);
}

TEST(Playback, CollisionStopsYieldsAndRestartsFromTheBreakPoint) {
  const Trajectory tr = wave(200, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  for (int i = 0; i < 50; ++i) s.step(zero());  // tracking points 0..49
  ASSERT_EQ(s.outs.back().point, 49);
  // Collision: |tau_ext_2| = 9 > 8 Nm.
  JointVector hit = zero();
  hit[1] = 9.0;
  const PlaybackOutput& c = s.step(hit);
  EXPECT_EQ(c.state, BehaviorState::emergency_stop);
  EXPECT_EQ(c.mode, controller::Mode::emergency_stop);
  const Event* ce = s.find(Trigger::collision);
  ASSERT_NE(ce, nullptr);
  EXPECT_EQ(ce->joint, 1);
  EXPECT_DOUBLE_EQ(ce->value, 9.0);
  EXPECT_DOUBLE_EQ(ce->threshold, 8.0);
  EXPECT_EQ(ce->point, 50);  // points 0..49 executed: the next is the new start
  const JointVector frozen = c.q_set;
  // Still moving for 3 ticks, then below eps = 0.01 rad/s: compliant + request to clear.
  JointVector v = JointVector::Constant(kDof, 0.02);
  for (int i = 0; i < 3; ++i) {
    const PlaybackOutput& o = s.step(zero(), &v);
    EXPECT_EQ(o.state, BehaviorState::emergency_stop);
    EXPECT_EQ(o.q_set, frozen);
  }
  v.setConstant(0.003);
  const PlaybackOutput& k = s.step(zero(), &v);
  EXPECT_EQ(k.state, BehaviorState::compliant);
  EXPECT_EQ(k.mode, controller::Mode::compliant);
  ASSERT_NE(s.find(Trigger::stopped), nullptr);
  ASSERT_NE(s.find(Trigger::request_clear), nullptr);
  const double t_comp = s.t();
  // A push (3 Nm, 1 s) yields after yield_min_s = 0.3 s; released 0.2 s after it ends.
  const double t_push = t_comp + 0.5;
  std::vector<JointVector> fs;
  while (s.t() < t_push + 2.0) {
    JointVector f = zero();
    const double tn = s.t() + kDt;
    if (tn >= t_push - 1e-9 && tn < t_push + 1.0 - 1e-9) f[0] = 3.0;
    const PlaybackOutput& o = s.step(f);
    EXPECT_EQ(o.state, BehaviorState::compliant);
  }
  const Event* y = s.find(Trigger::external_force);
  const Event* rel = s.find(Trigger::force_released);
  ASSERT_NE(y, nullptr);
  ASSERT_NE(rel, nullptr);
  EXPECT_NEAR(y->t, t_push + 0.3, 1e-9);
  EXPECT_NEAR(rel->t, t_push + 1.0 + 0.2, 1e-9);
  // A double tap restarts: back to point 50, then tracking from there on.
  const double t_tap = std::round((s.t() + 0.5) * 100) / 100;
  const auto taps = test::double_tap(0, t_tap);
  for (int i = 0; i < 300; ++i) s.step(test::torque_at(s.t() + kDt, taps));
  const Event* dt = s.find(Trigger::double_tap);
  ASSERT_NE(dt, nullptr);
  EXPECT_EQ(dt->from, BehaviorState::compliant);
  EXPECT_EQ(dt->to, BehaviorState::back_to_start);
  EXPECT_EQ(dt->point, 50);
  // Every tracked point after the restart is >= 50, and none before the collision was >= 50.
  bool after = false;
  long first_after = -1;
  for (const PlaybackOutput& o : s.outs) {
    if (o.state == BehaviorState::emergency_stop) after = true;
    if (o.state != BehaviorState::tracking) continue;
    if (!after) {
      EXPECT_LT(o.point, 50);
    }
    if (after && first_after < 0) first_after = o.point;
    if (after) {
      EXPECT_GE(o.point, 50);
    }
  }
  EXPECT_EQ(first_after, 50);
  // No motion set point while stopped and compliant: modes there were never position.
  for (const PlaybackOutput& o : s.outs) {
    if (o.state == BehaviorState::emergency_stop || o.state == BehaviorState::compliant) {
      EXPECT_NE(o.mode, controller::Mode::position);
      EXPECT_FALSE(o.moving_setpoint);
    }
  }
}

TEST(Playback, EStopEndsWithinItsBoundEvenIfTheArmNeverStops) {
  const Trajectory tr = wave(200, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  for (int i = 0; i < 20; ++i) s.step(zero());
  JointVector hit = zero();
  hit[6] = 1.5;  // > 1 Nm on joint 7
  s.step(hit);
  const double t_hit = s.t();
  const JointVector v = JointVector::Constant(kDof, 0.5);
  for (int i = 0; i < 200; ++i) s.step(zero(), &v);
  const Event* e = s.find(Trigger::estop_timeout);
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->t - t_hit, 1.0, 1e-9);
  EXPECT_EQ(e->to, BehaviorState::compliant);
}

TEST(Playback, TheControllersHandOverEndsTheEStop) {
  const Trajectory tr = wave(200, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  for (int i = 0; i < 20; ++i) s.step(zero());
  JointVector hit = zero();
  hit[0] = 10.0;
  s.step(hit);
  const JointVector v = JointVector::Constant(kDof, 0.5);
  s.step(zero(), &v, false);
  EXPECT_EQ(s.outs.back().state, BehaviorState::emergency_stop);
  s.step(zero(), &v, true);
  EXPECT_EQ(s.outs.back().state, BehaviorState::compliant);
  EXPECT_EQ(s.find(Trigger::stopped)->value, v.norm());
}

TEST(Playback, ARestartWaitsForTheContactToClearAndTreatsAPersistentOneAsACollision) {
  const Trajectory tr = wave(200, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  JointVector hit = zero();
  hit[0] = 10.0;
  s.step(zero());
  s.step(hit);     // collision while tracking
  s.step(zero());  // stopped (the ideal arm has dq = 0)
  ASSERT_EQ(s.outs.back().state, BehaviorState::compliant);
  const double t_tap = std::round((s.t() + 0.5) * 100) / 100;
  const auto taps = test::double_tap(0, t_tap);
  // From the second tap on, a 10 Nm squeeze that does not go away (> c = 8 Nm on joint 1).
  auto f_of = [&](double t) {
    JointVector f = test::torque_at(t, taps);
    if (t >= t_tap + 0.22 - 1e-9) f[0] += 10.0;
    return f;
  };
  for (int i = 0; i < 200; ++i) {
    const PlaybackOutput& o = s.step(f_of(s.t() + kDt));
    if (o.state == BehaviorState::back_to_start) {
      EXPECT_FALSE(o.moving_setpoint);
    }
  }
  const Event* d = s.find(Trigger::double_tap);
  ASSERT_NE(d, nullptr);
  int collisions = 0;
  for (const Event& e : s.events) {
    if (e.trigger != Trigger::collision || e.t < d->t) continue;
    ++collisions;
    EXPECT_EQ(e.from, BehaviorState::back_to_start);
    EXPECT_NEAR(e.t - d->t, 0.5, 1e-9);  // rearm_max_s
  }
  EXPECT_EQ(collisions, 1);
}

TEST(Playback, ViaPointSplinePassesThroughTheViaPointsWithinTheLimits) {
  // Three via points; segment durations max(1.5 d / v, sqrt(6 d / a)) over the joints (the
  // rest-to-rest cubic's peak speed and acceleration): d = 0.3 rad on joint 1 -> max(0.9,
  // sqrt(1.8) = 1.342) = 1.342 s; then d = 0.1 -> max(0.3, 0.775) = 0.775 s.
  Trajectory tr;
  tr.t = Eigen::Vector3d(0.0, 1.0, 2.0);
  tr.q = SampleMatrix::Zero(3, kDof);
  tr.q(1, 0) = 0.3;
  tr.q(2, 0) = 0.4;
  tr.dq = SampleMatrix::Zero(3, kDof);
  tr.tau_ext = SampleMatrix::Zero(3, kDof);
  PlaybackParams p;
  p.mode = PlaybackMode::via_point;
  Sim s(p, tr, zero());
  ASSERT_EQ(s.m.points(), 3);
  EXPECT_NEAR(s.m.plan_times()[1], std::sqrt(1.8), 1e-12);
  EXPECT_NEAR(s.m.plan_times()[2], std::sqrt(1.8) + std::sqrt(0.6), 1e-12);
  double vmax = 0.0;
  for (int i = 0; i < 300; ++i) {
    const PlaybackOutput& o = s.step(zero());
    if (o.state == BehaviorState::via_point) {
      vmax = std::max(vmax, o.dq_set.cwiseAbs().maxCoeff());
      // Monotone between the via points (the data are monotone, Catmull-Rom keeps it here).
      EXPECT_GE(o.q_set[0], -1e-12);
      EXPECT_LE(o.q_set[0], 0.4 + 1e-12);
    }
  }
  const Event* d = s.find(Trigger::end_of_trajectory);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->t, std::ceil((std::sqrt(1.8) + std::sqrt(0.6)) * 100 - 1e-6) / 100, 1e-9);
  EXPECT_LE(vmax, 0.5 + 1e-9);
  EXPECT_EQ(d->from, BehaviorState::via_point);
  EXPECT_DOUBLE_EQ(s.outs.back().q_set[0], 0.4);
}

/// Collision during tracking (joint 1 over 8 Nm), 3 ticks of e-stop at 0.02 rad/s, then
/// compliant; returns the tick index of the hand-over.
void collide_and_stop(Sim& s, int track_ticks) {
  for (int i = 0; i < track_ticks; ++i) s.step(zero());
  JointVector hit = zero();
  hit[0] = 10.0;
  s.step(hit);
  const JointVector v = JointVector::Constant(kDof, 0.02);
  for (int i = 0; i < 3; ++i) s.step(zero(), &v);
  s.step(zero());
  ASSERT_EQ(s.outs.back().state, BehaviorState::compliant);
}

TEST(Playback, ADoubleTapThatBeganBeforeCompliantDoesNotRestart) {
  // P12. A still trajectory (the zero-speed precondition holds while tracking). The first tap
  // of a double tap (20 Nm on joint 1 at 0.5 s) is the collision (first sample over 8 Nm:
  // 0.51 s); the e-stop lasts to 0.55 s (measured ||dq|| 0.05 rad/s); the second tap (0.7 s) comes
  // in compliant. The recognizer recognizes the pair at 0.73 s, but its first excursion began
  // before compliant: no restart. A double tap that begins in compliant (2.0 s) restarts.
  const Trajectory tr = wave(300, 0.0, zero());
  Sim s(PlaybackParams{}, tr, zero());
  std::vector<test::Pulse> taps = test::double_tap(0, 0.5);
  const auto later = test::double_tap(0, 2.0);
  taps.insert(taps.end(), later.begin(), later.end());
  const JointVector v = JointVector::Constant(kDof, 0.02);
  while (s.tick < 300) {
    const double tn = static_cast<double>(s.tick) * kDt;
    const bool braking = tn > 0.505 && tn < 0.545;  // 0.51 .. 0.54 s
    s.step(test::torque_at(tn, taps), braking ? &v : nullptr);
  }
  const Event* c = s.find(Trigger::collision);
  ASSERT_NE(c, nullptr);
  EXPECT_NEAR(c->t, 0.51, 1e-9);
  const Event* k = s.find(Trigger::stopped);
  ASSERT_NE(k, nullptr);
  EXPECT_NEAR(k->t, 0.55, 1e-9);
  const Event* stale = nullptr;
  for (const Event& e : s.events) {
    if (e.trigger == Trigger::tap_rejected && e.tap.recognized) stale = &e;
  }
  ASSERT_NE(stale, nullptr);  // the recognizer did see a double tap there
  EXPECT_NEAR(stale->t, 0.73, 1e-9);
  EXPECT_NEAR(stale->value, 0.51, 1e-9);  // its t_start: the collision sample
  EXPECT_NEAR(stale->threshold, 0.55, 1e-9);
  const Event* d = s.find(Trigger::double_tap);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->t, 2.23, 1e-9);
  EXPECT_EQ(d->from, BehaviorState::compliant);
  EXPECT_EQ(s.m.state().restarts, 1);
}

TEST(Playback, TheRestartTickHoldsTheMeasuredPositionNotTheOldEquilibrium) {
  // After the collision the compliant arm was pushed 0.05 rad on joint 3 (its equilibrium stays
  // where compliant began). The restart tick and the ticks until the contact clears (P4) are in
  // position mode: their set point must be where the arm is, at rest, not the old equilibrium
  // (a 0.05 rad jump for one host period).
  const Trajectory tr = wave(300, 0.2, zero());
  Sim s(PlaybackParams{}, tr, zero());
  collide_and_stop(s, 30);
  const JointVector q_eq = s.outs.back().q_set;
  s.q[2] += 0.05;
  const JointVector q_pushed = s.q;
  const double t_tap = std::round((s.t() + 0.5) * 100) / 100;
  const auto taps = test::double_tap(0, t_tap);
  bool restarted = false;
  int unarmed = 0;
  for (int i = 0; i < 100; ++i) {
    const PlaybackOutput& o = s.step(test::torque_at(s.t() + kDt, taps));
    if (o.state == BehaviorState::compliant) {
      EXPECT_EQ(o.q_set, q_eq);
      continue;
    }
    if (o.state != BehaviorState::back_to_start || s.m.state().profile_started) break;
    restarted = true;
    ++unarmed;
    EXPECT_EQ(o.mode, controller::Mode::position);
    EXPECT_LT((o.q_set - q_pushed).cwiseAbs().maxCoeff(), 1e-15) << s.t();
    EXPECT_EQ(o.dq_set, zero());
  }
  EXPECT_TRUE(restarted);
  EXPECT_GE(unarmed, 1);  // the restart tick at least (the tap's tail is over the threshold)
  ASSERT_NE(s.find(Trigger::double_tap), nullptr);
}

TEST(Playback, NonFiniteInputIsACollisionAndHoldsTheEStop) {
  // P11. NaN tau_ext while tracking: every |tau| > c comparison is false, so only the explicit
  // check stops the arm.
  const Trajectory tr = wave(300, 0.2, zero());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    Sim s(PlaybackParams{}, tr, zero());
    for (int i = 0; i < 20; ++i) s.step(zero());
    const JointVector last = s.outs.back().q_set;
    JointVector f = zero();
    f[2] = nan;
    const PlaybackOutput& o = s.step(f);
    EXPECT_EQ(o.state, BehaviorState::emergency_stop);
    EXPECT_EQ(o.mode, controller::Mode::emergency_stop);
    const Event* e = s.find(Trigger::non_finite_input);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->joint, 2);
    EXPECT_EQ(e->from, BehaviorState::tracking);
    EXPECT_EQ(e->point, 20);  // points 0..19 commanded
    EXPECT_TRUE(o.q_set.allFinite());
    // NaN dq (and the controller's flag) for 2 s: never compliant on bad input, past the
    // 1 s bound; finite and still again: compliant at once, equilibrium the measured q.
    JointVector v = zero();
    v[4] = nan;
    for (int i = 0; i < 200; ++i) {
      const PlaybackOutput& k = s.step(zero(), &v, true);
      ASSERT_EQ(k.state, BehaviorState::emergency_stop) << s.t();
      ASSERT_TRUE(k.q_set.allFinite());
    }
    const PlaybackOutput& k = s.step(zero());
    EXPECT_EQ(k.state, BehaviorState::compliant);
    EXPECT_EQ(k.q_set, s.q);
    (void)last;
    // Compliant: a NaN q sends it back to the e-stop, the set point stays the last finite one.
    const JointVector q_ok = s.q;
    s.q[0] = nan;
    const PlaybackOutput& b = s.step(zero());
    EXPECT_EQ(b.state, BehaviorState::emergency_stop);
    EXPECT_EQ(b.q_set, q_ok);
    EXPECT_EQ(s.m.state().collisions, 2);
  }
  {
    // NaN q while tracking: the e-stop holds the last command, not the NaN.
    Sim s(PlaybackParams{}, tr, zero());
    for (int i = 0; i < 20; ++i) s.step(zero());
    const JointVector last = s.outs.back().q_set;
    s.q[6] = std::numeric_limits<double>::infinity();
    const PlaybackOutput& o = s.step(zero());
    EXPECT_EQ(o.state, BehaviorState::emergency_stop);
    EXPECT_EQ(o.q_set, last);
    EXPECT_EQ(s.find(Trigger::non_finite_input)->joint, 6);
  }
  {
    // NaN before the restart is armed (P4): no waiting for rearm_max_s.
    Sim s(PlaybackParams{}, tr, zero());
    JointVector f = zero();
    f[1] = nan;
    const PlaybackOutput& o = s.step(f);  // the first tick: CLOSED -> BACK_TO_START -> e-stop
    EXPECT_EQ(o.state, BehaviorState::emergency_stop);
    EXPECT_EQ(s.find(Trigger::non_finite_input)->from, BehaviorState::back_to_start);
  }
}

TEST(Playback, ABreakPointBetweenHostTicksIsTheFirstPointNotYetCommanded) {
  // P5 with a trajectory sampled at 1 kHz and the host at 100 Hz: tracking starts at t = 0 at
  // point 0 (the arm is there), so at host tick k the plan time is 10 k ms and, between ticks,
  // the set point ran on to it: points 0 .. 10 k - 1 were commanded. A collision at tick 31
  // (t = 0.31 s) must break at point 310, not at the newest point seen at a tick + 1
  // (300 + 1 = 301, which re-executes 9 points and steps backwards at the restart).
  const Trajectory tr = wave(2000, 0.2, zero(), 0.001);
  Sim s(PlaybackParams{}, tr, zero());
  for (int i = 0; i < 31; ++i) s.step(zero());
  ASSERT_EQ(s.outs.back().point, 300);
  JointVector hit = zero();
  hit[0] = 10.0;
  s.step(hit);
  const Event* c = s.find(Trigger::collision);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->point, 310);
  EXPECT_EQ(s.m.state().first, 310);
  s.step(zero());
  ASSERT_EQ(s.outs.back().state, BehaviorState::compliant);
  const double t_tap = std::round((s.t() + 0.5) * 100) / 100;
  const auto taps = test::double_tap(0, t_tap);
  for (int i = 0; i < 300; ++i) s.step(test::torque_at(s.t() + kDt, taps));
  const Event* d = s.find(Trigger::double_tap);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->point, 310);
  // After the restart the first tracked point is the break point itself.
  bool after = false;
  for (const PlaybackOutput& o : s.outs) {
    if (o.state == BehaviorState::emergency_stop) after = true;
    if (after && o.state == BehaviorState::tracking) {
      EXPECT_EQ(o.point, 310);
      break;
    }
  }
}

TEST(Playback, StepDoesNotAllocate) {
  const Trajectory tr = wave(300, 0.2, zero());
  PlaybackMachine m(PlaybackParams{}, tr);
  JointVector hit = zero();
  hit[0] = 9.0;
  const JointVector z = zero();
  m.step({0.0, {z.data(), 7}, {z.data(), 7}, {z.data(), 7}, false});
  const long before = test::allocations();
  for (int i = 1; i < 100; ++i) {
    const JointVector& f = i == 50 ? hit : z;
    m.step({i * kDt, {z.data(), 7}, {z.data(), 7}, {f.data(), 7}, false});
  }
  const long after = test::allocations();
#ifdef DTEACH_COUNTS_ALLOCS
  EXPECT_EQ(after - before, 0);
#endif
  EXPECT_EQ(m.state().state, BehaviorState::compliant);  // the collision at 0.5 s, stopped at once
  EXPECT_EQ(m.state().collisions, 1);
}

}  // namespace
}  // namespace dteach::behavior
