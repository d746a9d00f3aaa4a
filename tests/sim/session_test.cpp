// Golden closed-loop behaviour sessions on the simulated Panda (libs/sim session.hpp):
// Section III.C (teaching machine toggled by double taps) and Table 3 (playback with a
// collision, e-stop, compliant yield and double-tap restart). The expected times come from the
// scenarios' own ground truth (labels, contact intervals, scripted push) and the trajectory's
// taught timing, never from a previous run.
#include "dteach/sim/session.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace dteach::sim {
namespace {

using behavior::Event;
using behavior::Trigger;
using log::BehaviorState;

const std::filesystem::path kRoot = DTEACH_SOURCE_DIR;

std::vector<Event> transitions(const std::vector<Event>& ev) {
  std::vector<Event> out;
  for (const Event& e : ev) {
    if (e.transition()) out.push_back(e);
  }
  return out;
}

std::vector<log::Label> labels_of(const log::JointLog& lg, log::LabelKind k) {
  std::vector<log::Label> out;
  for (const auto& l : lg.labels) {
    if (l.kind == k) out.push_back(l);
  }
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.t_start < b.t_start; });
  return out;
}

BehaviorState state_at(const log::JointLog& lg, double t) {
  return static_cast<BehaviorState>(
      lg.samples.state[static_cast<log::Index>(std::lround(t * 100))]);
}

TEST(SessionOptions, DefaultsAreValid) {
  EXPECT_NO_THROW(TeachOptions{}.validate(7, 1000.0));
  EXPECT_NO_THROW(ReplayOptions{}.validate(7, 1000.0));
  EXPECT_THROW(TeachOptions{}.validate(7, 250.0), ConfigError);  // 100 Hz does not divide 250 Hz
  TeachOptions t;
  t.host_hz = 0.0;
  try {
    t.validate(7, 1000.0);
    ADD_FAILURE() << "host_hz 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "session option host_hz = 0: must be a finite number > 0");
  }
  ReplayOptions r;
  r.via_points = 1;
  EXPECT_THROW(r.validate(7, 1000.0), ConfigError);
  // The simulator's recognizer is the behaviour's default (calibration/panda-sim.yaml's, checked
  // in tests/behavior): Table 2 with a = 0.8.
  EXPECT_EQ(TeachOptions::default_teaching().recognizer, behavior::default_recognizer_params());
  EXPECT_EQ(ReplayOptions::default_playback().recognizer, behavior::default_recognizer_params());
  EXPECT_DOUBLE_EQ(TeachOptions::default_teaching().recognizer.a, 0.8);
  EXPECT_EQ(TeachOptions::default_teaching().recognizer.c1, (std::vector<double>{8, 8, 4, 4, 2, 2, 1}));
  // The playback machine's e-stop speed is the simulated controller's.
  EXPECT_EQ(ReplayOptions::default_playback().estop_speed, panda_sim_controller_params().estop_speed);
}

TEST(Session, PaperSection3CTogglesAtTheDoubleTapsAndRejectsTheRest) {
  // Section III.C is the toggle experiment: the robot switches between locked and force-free at
  // every recognized double tap. The 1 s no-teaching-force lock of Fig. 10 is off here (the
  // scripted human takes 1.25 s to grip after the first double tap; see the next test).
  const Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-section3c.yaml");
  TeachOptions o;
  o.teaching.idle_timeout_s = 0.0;
  const TeachSummary s = RunTeach(sc, o);
  ASSERT_TRUE(s.ok()) << s.message;
  std::printf("%s", s.full_report().c_str());
  const auto dt = labels_of(s.run.log, log::LabelKind::double_tap);
  ASSERT_EQ(dt.size(), 5u);
  const auto tr = transitions(s.timeline);
  const BehaviorState L = BehaviorState::locked, F = BehaviorState::force_free;
  const std::vector<BehaviorState> to = {L, F, L, F, L, F, L};
  ASSERT_EQ(tr.size(), to.size());
  for (std::size_t i = 0; i < tr.size(); ++i) EXPECT_EQ(tr[i].to, to[i]) << i;
  EXPECT_EQ(tr.front().trigger, Trigger::start);
  EXPECT_EQ(tr.back().trigger, Trigger::session_end);
  EXPECT_DOUBLE_EQ(tr.back().t, 34.0);
  for (std::size_t i = 1; i + 1 < tr.size(); ++i) {
    const log::Label& l = dt[i - 1];
    EXPECT_EQ(tr[i].trigger, Trigger::double_tap) << i;
    EXPECT_GE(tr[i].t, l.t_start) << i;
    EXPECT_LE(tr[i].t, l.t_end) << i;
    EXPECT_EQ(tr[i].tap.joint + 1, l.joint) << "receptor of double tap " << i;
  }
  // The paper's receptor joints: 4, 1, 4, 3, 1.
  EXPECT_EQ(tr[1].tap.joint + 1, 4);
  EXPECT_EQ(tr[2].tap.joint + 1, 1);
  EXPECT_EQ(tr[5].tap.joint + 1, 1);
  // Rejections: the two pseudo double taps (teaching reversals) as moving, in force-free; the
  // single tap as a timeout, locked.
  const auto pseudo = labels_of(s.run.log, log::LabelKind::pseudo_double_tap);
  const auto single = labels_of(s.run.log, log::LabelKind::single_tap);
  ASSERT_EQ(pseudo.size(), 2u);
  ASSERT_EQ(single.size(), 1u);
  std::vector<Event> rej;
  for (const Event& e : s.timeline) {
    if (e.trigger == Trigger::tap_rejected) rej.push_back(e);
  }
  ASSERT_EQ(rej.size(), 3u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(rej[static_cast<std::size_t>(i)].tap.reason, recognizer::Reason::moving);
    EXPECT_EQ(rej[static_cast<std::size_t>(i)].to, F);
    EXPECT_GE(rej[static_cast<std::size_t>(i)].tap.t_p1,
              pseudo[static_cast<std::size_t>(i)].t_start);
    EXPECT_LE(rej[static_cast<std::size_t>(i)].tap.t_p1, pseudo[static_cast<std::size_t>(i)].t_end);
  }
  EXPECT_EQ(rej[2].tap.reason, recognizer::Reason::timeout);
  EXPECT_EQ(rej[2].to, L);
  EXPECT_GE(rej[2].tap.t_p1, single[0].t_start);
  EXPECT_LE(rej[2].tap.t_p1, single[0].t_end);
  // The log's state column is the machine's.
  EXPECT_EQ(state_at(s.run.log, 1.0), L);
  EXPECT_EQ(state_at(s.run.log, 6.0), F);
  EXPECT_EQ(state_at(s.run.log, 15.5), L);
  EXPECT_EQ(state_at(s.run.log, 22.0), F);
  EXPECT_EQ(state_at(s.run.log, 29.0), L);
  // Three segments: two ended by double taps (cut before the tap's excursion), one by the end.
  ASSERT_EQ(s.trajectories.size(), 3u);
  EXPECT_EQ(s.trajectories[0].end_reason, "double_tap");
  EXPECT_NEAR(s.trajectories[0].t[0], tr[1].t, 1e-9);
  EXPECT_LT(s.trajectories[0].t[s.trajectories[0].size() - 1], tr[2].tap.t_start);
  EXPECT_EQ(s.trajectories[2].end_reason, "session_end");
  const auto& q = s.trajectories[0].q;
  EXPECT_GT((q.colwise().maxCoeff() - q.colwise().minCoeff()).maxCoeff(),
            0.1);  // the teaching moved it
}

TEST(Session, OneSecondWithoutTeachingForceLocksAfterTheFirstDoubleTap) {
  // With Fig. 10's 1 s timeout, the same scenario locks again 1 s after the first double tap,
  // because nothing touches the arm until the teaching hand grips at 3.5 s.
  const Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-section3c.yaml");
  TeachOptions o;
  const TeachSummary s = RunTeach(sc, o);
  ASSERT_TRUE(s.ok()) << s.message;
  const auto tr = transitions(s.timeline);
  ASSERT_GE(tr.size(), 3u);
  EXPECT_EQ(tr[1].to, BehaviorState::force_free);
  EXPECT_EQ(tr[2].trigger, Trigger::no_teaching_force);
  // Last effective force: the second tap's observer tail (|tau| > 0.1 Nm for some 0.1 s after
  // the decision); the lock is 1 s after it and before the hand grips at 3.5 s.
  EXPECT_GT(tr[2].t - tr[1].t, 1.0);
  EXPECT_LT(tr[2].t - tr[1].t, 1.2);
  EXPECT_LT(tr[2].t, 3.5);
}

struct Table3 {
  TeachSummary teach;
  ReplaySummary replay;
};

const Table3& table3() {
  static const Table3 r = [] {
    Table3 x;
    x.teach =
        RunTeach(load_scenario(kRoot / "datasets/scenarios/teach-example.yaml"), TeachOptions{});
    if (x.teach.trajectories.size() == 1) {
      x.replay = RunReplay(load_scenario(kRoot / "datasets/scenarios/paper-table3.yaml"),
                           x.teach.trajectories[0], ReplayOptions{});
    }
    return x;
  }();
  return r;
}

TEST(Session, TeachExampleLocksWhenTheHumanLetsGo) {
  const TeachSummary& s = table3().teach;
  ASSERT_TRUE(s.ok()) << s.message;
  std::printf("%s", s.full_report().c_str());
  const auto tr = transitions(s.timeline);
  ASSERT_EQ(tr.size(), 3u);
  const auto dt = labels_of(s.run.log, log::LabelKind::double_tap);
  ASSERT_EQ(dt.size(), 1u);
  EXPECT_EQ(tr[1].trigger, Trigger::double_tap);
  EXPECT_GE(tr[1].t, dt[0].t_start);
  EXPECT_LE(tr[1].t, dt[0].t_end);
  EXPECT_EQ(tr[2].trigger, Trigger::no_teaching_force);
  // The hand: grip at 1.5 s, strokes 1.8-5.3 s, holds still 5.3-5.8 s, opens 5.8-6.3 s; the lock
  // comes 1 s after the last effective force, i.e. within 1 s after the strokes end + 1 s.
  EXPECT_GT(tr[2].t, 5.3);
  EXPECT_LT(tr[2].t, 7.3);
  ASSERT_EQ(s.trajectories.size(), 1u);
  const auto& traj = s.trajectories[0];
  EXPECT_NEAR(traj.t[0], tr[1].t, 1e-9);
  EXPECT_NEAR(traj.t[traj.size() - 1], tr[2].t - 1.0, 0.011);  // trimmed at the last force
  EXPECT_EQ(traj.filter_window, 5);
  EXPECT_EQ(traj.source_log, "teach-example");
}

TEST(Session, PaperTable3SequenceInOrderWithItsTiming) {
  const Table3& t3 = table3();
  ASSERT_EQ(t3.teach.trajectories.size(), 1u);
  const ReplaySummary& s = t3.replay;
  ASSERT_TRUE(s.ok()) << s.message;
  std::printf("%s", s.full_report().c_str());
  const behavior::Trajectory& traj = t3.teach.trajectories[0];
  // The whole sequence, in order (Table 3): passively open -> back to start -> reach start ->
  // tracking -> collision -> e-stop -> velocities zero -> compliant (sound) -> external force:
  // yield -> diminish: back to equilibrium -> double tap: restart -> back to the break point ->
  // tracking -> end of the trajectory: stop.
  std::vector<Trigger> seq;
  for (const Event& e : s.timeline) {
    if (e.trigger != Trigger::tap_rejected) seq.push_back(e.trigger);
  }
  const std::vector<Trigger> want = {Trigger::start,          Trigger::reached_start,
                                     Trigger::collision,      Trigger::stopped,
                                     Trigger::request_clear,  Trigger::external_force,
                                     Trigger::force_released, Trigger::double_tap,
                                     Trigger::reached_start,  Trigger::end_of_trajectory};
  ASSERT_EQ(seq, want);
  const auto tr = transitions(s.timeline);
  const std::vector<std::pair<BehaviorState, BehaviorState>> moves = {
      {BehaviorState::closed, BehaviorState::back_to_start},
      {BehaviorState::back_to_start, BehaviorState::tracking},
      {BehaviorState::tracking, BehaviorState::emergency_stop},
      {BehaviorState::emergency_stop, BehaviorState::compliant},
      {BehaviorState::compliant, BehaviorState::back_to_start},
      {BehaviorState::back_to_start, BehaviorState::tracking},
      {BehaviorState::tracking, BehaviorState::done}};
  ASSERT_EQ(tr.size(), moves.size());
  for (std::size_t i = 0; i < tr.size(); ++i) {
    EXPECT_EQ(tr[i].from, moves[i].first) << i;
    EXPECT_EQ(tr[i].to, moves[i].second) << i;
  }
  auto at = [&](Trigger t, int nth = 0) {
    for (const Event& e : s.timeline) {
      if (e.trigger == t && nth-- == 0) return e;
    }
    ADD_FAILURE() << "no " << behavior::to_string(t);
    return Event{};
  };
  // Timing against the scenario's truth. Collision: the sphere (entry 2) first touched at
  // truth.t_start; detected within 50 ms (observer lag 20 ms + the 10 ms host period).
  const EntryTruth& sphere = s.run.truth[2];
  ASSERT_EQ(sphere.kind, EntryKind::obstacle);
  ASSERT_GT(sphere.contact_s, 0.0);
  const Event hit = at(Trigger::collision);
  EXPECT_GE(hit.t, sphere.t_start);
  EXPECT_LE(hit.t, sphere.t_start + 0.05);
  EXPECT_LT(hit.t, 3.5);  // before the human's arm is withdrawn
  // E-stop: ends within its bound (estop_max_s = 1 s) by stopping, in well under 0.5 s.
  const Event stop = at(Trigger::stopped);
  EXPECT_GT(stop.t, hit.t);
  EXPECT_LT(stop.t - hit.t, 0.5);
  // The push (entry 5) starts at 5.0 s with a 0.5 s ramp to 8 N and ends at 8.5 s: yield
  // within a second of its start, back to equilibrium within 0.5 s of its end.
  const Event yield = at(Trigger::external_force);
  EXPECT_GT(yield.t, 5.0);
  EXPECT_LT(yield.t, 6.0);
  const Event back = at(Trigger::force_released);
  EXPECT_GT(back.t, 8.0);
  EXPECT_LT(back.t, 9.0);
  // Double tap inside its label; restart to the break point, then tracking to the end.
  const auto dt = labels_of(s.run.log, log::LabelKind::double_tap);
  ASSERT_EQ(dt.size(), 1u);
  const Event tap = at(Trigger::double_tap);
  EXPECT_GE(tap.t, dt[0].t_start);
  EXPECT_LE(tap.t, dt[0].t_end);
  EXPECT_EQ(tap.point, hit.point);  // the break point is the new start
  const Event reach2 = at(Trigger::reached_start, 1);
  EXPECT_GT(reach2.t, tap.t);
  EXPECT_LT(reach2.t - tap.t, 1.5);
  // The rest of the trajectory at its taught timing: end = reach2 + (t_last - t_break).
  const Event end = at(Trigger::end_of_trajectory);
  const double rest = traj.t[traj.size() - 1] - traj.t[hit.point];
  EXPECT_NEAR(end.t - reach2.t, rest, 0.011);
  EXPECT_EQ(s.run.log.samples.state[s.run.log.size() - 1], static_cast<int>(BehaviorState::done));
  // First tracking: from the first reach to the collision at the taught timing too: the break
  // point is the first point not yet passed at the collision.
  const Event reach1 = at(Trigger::reached_start, 0);
  EXPECT_NEAR(traj.t[hit.point - 1] - traj.t[0], hit.t - reach1.t, 0.011);

  // Compliant: displacement proportional to force. At rest in compliant mode the controller's
  // spring balances the contact torque: kp_compliant (q - q_eq) = tau_ext (gravity cancels), so
  // with the true contact torque over the push plateau (6.5-7.5 s) and q_eq = q before the push.
  const log::JointLog& lg = s.run.log;
  const auto row = [](double t) { return static_cast<log::Index>(std::lround(t * 100)); };
  const JointVector q_eq = lg.q().row(row(4.9)).transpose();
  const JointVector kp = panda_sim_controller_params().kp_compliant;
  JointVector lhs = JointVector::Zero(7), rhs = JointVector::Zero(7);
  for (log::Index r = row(6.5); r <= row(7.5); ++r) {
    lhs += kp.cwiseProduct(lg.q().row(r).transpose() - q_eq);
    rhs += lg.samples[log::Channel::tau_ext_true].row(r).transpose();
  }
  int checked = 0;
  for (int j = 0; j < 7; ++j) {
    if (std::abs(rhs[j]) < 0.1 * rhs.cwiseAbs().maxCoeff()) continue;
    EXPECT_NEAR(lhs[j] / rhs[j], 1.0, 0.1) << "joint " << j + 1;
    ++checked;
  }
  EXPECT_GE(checked, 2);
  const double moved = (lg.q().row(row(7.5)).transpose() - q_eq).cwiseAbs().maxCoeff();
  const double after = (lg.q().row(row(9.9)).transpose() - q_eq).cwiseAbs().maxCoeff();
  EXPECT_GT(moved, 0.01);
  EXPECT_LT(after, 0.05 * moved);  // back to the equilibrium after the release

  // Statistics.
  const ReplayStats& st = s.stats;
  ASSERT_EQ(st.collisions.size(), 1u);
  EXPECT_EQ(st.collisions[0].cause, "obstacle");
  EXPECT_DOUBLE_EQ(st.collisions[0].force_peak_n, sphere.max_force_n);
  EXPECT_GT(st.collisions[0].force_peak_n, 5.0);
  EXPECT_NEAR(st.collisions[0].stop_time_s, stop.t - hit.t, 1e-12);
  EXPECT_FALSE(st.collisions[0].timed_out);
  EXPECT_EQ(st.restarts, 1);
  EXPECT_NEAR(st.t_done, end.t, 1e-12);
  EXPECT_GT(st.max_tracking_error_m, 0.0);
  EXPECT_LT(st.max_tracking_error_m, 0.01);  // the paper: 5 mm at its low playback stiffness
  // Every point exactly once: those before the break point in the first pass (erased at the
  // collision, P5), the rest after the restart, the last one at DONE; the trajectory finished.
  EXPECT_EQ(st.points_executed, st.points);
  // No point executed twice: tracked points never go back, and after the restart all are new.
  long long hi = -1;
  bool restarted = false;
  long long hi_before = -1;
  for (std::size_t i = 0; i < s.trace.size(); ++i) {
    if (s.trace.state[i] == BehaviorState::emergency_stop && !restarted) {
      restarted = true;
      hi_before = hi;
    }
    if (s.trace.state[i] != BehaviorState::tracking) continue;
    EXPECT_GE(s.trace.point[i], hi);
    hi = std::max(hi, s.trace.point[i]);
    if (restarted) {
      EXPECT_GT(s.trace.point[i], hi_before);
    }
  }
}

TEST(Session, TheTimelineIsReservedForTheWholeRunAndAnOverflowIsAFailureStatus) {
  // H4: teach-example runs 8 s at 100 Hz, ceil(8 * 100) + 2 = 802 ticks; the timeline is
  // reserved for (ticks + 1) x kMaxEventsPerStep = 3212 events before the run, so the per-period
  // host never reallocates it (the old fixed 1024 would for a long session).
  const Scenario sc = load_scenario(kRoot / "datasets/scenarios/teach-example.yaml");
  const TeachSummary& full = table3().teach;
  ASSERT_TRUE(full.ok()) << full.message;
  EXPECT_GE(full.timeline.capacity(), 803u * behavior::kMaxEventsPerStep);
  EXPECT_EQ(full.events_dropped, 0);
  ASSERT_GT(full.timeline.size(), 2u);
  // A capacity of 2: the rest is counted, and the session is not ok (the CLI exits 2 on it).
  TeachOptions o;
  o.max_events = 2;
  const TeachSummary s = RunTeach(sc, o);
  EXPECT_EQ(s.status, SessionStatus::events_dropped);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.timeline.size(), 2u);
  EXPECT_EQ(s.events_dropped, static_cast<long long>(full.timeline.size()) - 2);
  EXPECT_NE(s.message.find(std::to_string(s.events_dropped) + " timeline event(s) dropped"),
            std::string::npos)
      << s.message;
  EXPECT_EQ(s.message.find('\n'), std::string::npos);
  EXPECT_EQ(to_string(SessionStatus::segment_dropped), "segment_dropped");
}

TEST(Session, ViaPointReplayRunsTheSameSafetySequence) {
  const Table3& t3 = table3();
  ASSERT_EQ(t3.teach.trajectories.size(), 1u);
  ReplayOptions o;
  o.playback.mode = behavior::PlaybackMode::via_point;
  o.via_points = 6;
  const ReplaySummary s = RunReplay(load_scenario(kRoot / "datasets/scenarios/paper-table3.yaml"),
                                    t3.teach.trajectories[0], o);
  ASSERT_TRUE(s.ok()) << s.message;
  std::printf("%s", s.full_report().c_str());
  const auto tr = transitions(s.timeline);
  ASSERT_GE(tr.size(), 2u);
  EXPECT_EQ(tr[1].to, BehaviorState::via_point);
  EXPECT_EQ(tr.back().to, BehaviorState::done);
  EXPECT_EQ(s.run.log.meta.extra.at("behavior"), "playback_via_point");
}

TEST(Session, ViaPointModeDefaultsToStartAndEnd) {
  // P7: the default plans the trajectory's first point -> its last one (2 via points), one
  // rest-to-rest cubic, not every taught point as its own >= 10 ms rest-to-rest move.
  EXPECT_EQ(ReplayOptions{}.via_points, 2);
  const Table3& t3 = table3();
  ASSERT_EQ(t3.teach.trajectories.size(), 1u);
  const behavior::Trajectory& traj = t3.teach.trajectories[0];
  ReplayOptions o;
  o.playback.mode = behavior::PlaybackMode::via_point;
  Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-table3.yaml");
  sc.timeline.erase(std::remove_if(sc.timeline.begin(), sc.timeline.end(),
                                   [](const Entry& e) { return e.kind != EntryKind::mode; }),
                    sc.timeline.end());  // no disturbances
  const ReplaySummary s = RunReplay(sc, traj, o);
  ASSERT_TRUE(s.ok()) << s.message;
  EXPECT_EQ(s.stats.points, 2);
  EXPECT_EQ(s.stats.points_executed, 2);
  ASSERT_TRUE(std::isfinite(s.stats.t_done));
  // The duration of the one segment: max_i max(1.5 d_i / v_max, sqrt(6 d_i / a_max)) (P7),
  // after the move back to the start; the end is commanded at the first tick past it.
  double T = 0.01;
  for (int j = 0; j < 7; ++j) {
    const double d = std::abs(traj.q(traj.size() - 1, j) - traj.q(0, j));
    T = std::max({T, 1.5 * d / 0.5, std::sqrt(6.0 * d / 1.0)});
  }
  double t_reach = -1.0;
  for (const Event& e : s.timeline) {
    if (e.trigger == Trigger::reached_start) t_reach = e.t;
  }
  ASSERT_GE(t_reach, 0.0);
  EXPECT_NEAR(s.stats.t_done - t_reach, T, 0.0101);
}

}  // namespace
}  // namespace dteach::sim
