// Safety properties of the behaviour state machines in closed loop (docs/behavior.md, "Safety
// properties"), each checked at every host tick of randomized simulated sessions:
//   S1 never force-free unless a double tap was recognized since the last lock (recognition
//      recomputed here by an independent Recognizer over the samples the host saw);
//   S2 in force-free, 1 s without effective teaching force always locks;
//   S3 after a collision no motion set point is commanded (never position mode, the held set
//      point constant) until a recognized double tap;
//   S4 the e-stop always ends within its bound (estop_max_s);
//   S5 no trajectory point is executed twice, in particular after a restart.
// 100 teaching and 100 playback sessions of 4-5 s each (the draws: Rng streams of the
// session index, so the sessions are the same on every run).
#include <gtest/gtest.h>

#include <cstdio>

#include "dteach/sim/session.hpp"
#include "dteach/model/kdl_workspace.hpp"

namespace dteach::sim {
namespace {

using behavior::Event;
using behavior::Trigger;
using log::BehaviorState;

constexpr int kSessions = 100;

JointVector home() {
  JointVector q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

Eigen::Vector3d unit(Rng& r) {
  Eigen::Vector3d v(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
  return v.norm() < 1e-3 ? Eigen::Vector3d::UnitY() : v.normalized();
}

Entry tap_entry(Rng& r, double t, bool dbl) {
  static const char* links[] = {"panda_link3", "panda_link5", "panda_link7"};
  Entry e;
  e.kind = dbl ? EntryKind::double_tap : EntryKind::tap;
  e.at = {t, t};
  e.where.link = links[r.below(3)];
  e.where.point = Eigen::Vector3d(0, 0, 0.1);
  e.direction = unit(r);
  const double d = r.uniform(0.02, 0.05);
  e.tap_s = {d, d};
  const double p = r.uniform(25, 70);
  e.peak_n = {p, p};
  const double iv = r.uniform(0.08, 0.35);
  e.interval_s = {iv, iv};
  const double ratio = r.uniform(0.75, 1.15);
  e.second_ratio = {ratio, ratio};
  return e;
}

Entry push_entry(Rng& r, double t) {
  Entry e;
  e.kind = EntryKind::push;
  e.at = {t, t};
  e.where.link = r.below(2) ? "panda_link7" : "panda_link4";
  e.where.point = Eigen::Vector3d(0, 0, 0.05);
  e.direction = unit(r);
  const double p = r.uniform(3, 15), pl = r.uniform(0.1, 1.0);
  e.peak_n = {p, p};
  e.ramp_s = {0.2, 0.2};
  e.plateau_s = {pl, pl};
  return e;
}

Entry hand_entry(Rng& r, double t) {
  Entry e;
  e.kind = EntryKind::teaching;
  e.at = {t, t};
  e.where.link = "panda_link7";
  e.where.point = Eigen::Vector3d(0, 0, 0.1);
  const int n = 1 + static_cast<int>(r.below(2));
  for (int i = 0; i < n; ++i) {
    e.waypoints.emplace_back(r.uniform(-0.1, 0.1), r.uniform(-0.1, 0.1), r.uniform(-0.1, 0.05));
    const double s = r.uniform(0.4, 1.2);
    e.segment_s.push_back({s, s});
  }
  const double g = r.uniform(0.1, 0.4), h = r.uniform(0.1, 1.2), rel = r.uniform(0.2, 0.5);
  e.grip_s = {g, g};
  e.hold_s = {h, h};
  e.release_s = {rel, rel};
  e.stiffness = 800;
  e.damping = 40;
  return e;
}

/// A recognizer over exactly the samples the host saw: S1 / S3 do not trust the machine's own.
std::vector<recognizer::Event> recognized(const SessionTrace& tr, const recognizer::Params& p) {
  recognizer::Recognizer rec(p, tr.dof, 1e-3);
  std::vector<recognizer::Event> out;
  const auto n = static_cast<std::size_t>(tr.dof);
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const auto e = rec.step({tr.t[i], {tr.dq.data() + i * n, n}, {tr.tau_ext.data() + i * n, n}});
    if (e && e->recognized) out.push_back(*e);
  }
  return out;
}

/// The scripted taps (the simulator's truth, not a recognizer) that explain a switch at t_switch
/// out of a state entered at t_entered: two tap pulses (of one double_tap entry, or two single
/// taps close enough to be one double tap), the first peaking after the entry (less the
/// observer's lag, 20 ms, and a host period), the switch after the second's peak and shortly
/// after its end (the decision follows the second peak's confirmation). -1: none, i.e. the
/// switch came from something that began before the state (a collision spike, a rebound, a tap
/// started in the previous state) or from no double tap at all; else the second pulse's entry.
int scripted_double_tap(const ScenarioSummary& run, double t_entered, double t_switch) {
  constexpr double kLag = 0.03, kDecide = 0.15;
  std::vector<std::pair<TapPulse, int>> pulses;
  for (std::size_t i = 0; i < run.truth.size(); ++i) {
    const EntryTruth& e = run.truth[i];
    if (e.kind != EntryKind::double_tap && e.kind != EntryKind::tap) continue;
    for (const TapPulse& p : e.pulses) pulses.emplace_back(p, static_cast<int>(i));
  }
  for (const auto& [a, ia] : pulses) {
    if (a.t_peak() < t_entered - kLag) continue;
    for (const auto& [b, ib] : pulses) {
      if (b.t_peak() <= a.t_peak()) continue;
      if (t_switch >= b.t_peak() - 1e-9 && t_switch <= b.t_end() + kDecide) return ib;
    }
  }
  return -1;
}

double fnorm(const SessionTrace& tr, std::size_t i) {
  const auto n = static_cast<std::size_t>(tr.dof);
  return Eigen::Map<const JointVector>(tr.tau_ext.data() + i * n, tr.dof).norm();
}

TEST(Safety, TeachingSessions) {
  int ff_episodes = 0, timeouts = 0, tap_locks = 0, matched_unlocks = 0;
  for (int k = 0; k < kSessions; ++k) {
    Rng r = Rng::stream(20260505, static_cast<std::uint64_t>(k), 1);
    Scenario sc;
    sc.name = "safety-teach-" + std::to_string(k);
    sc.seed = static_cast<std::uint64_t>(k);
    sc.duration_s = 4.0;
    JointVector q0 = home();
    for (int j = 0; j < 4; ++j) q0[j] += r.uniform(-0.2, 0.2);
    sc.initial_q.assign(q0.data(), q0.data() + 7);
    // A double tap early (so most sessions go force-free), then 1-3 random interactions.
    sc.timeline.push_back(tap_entry(r, r.uniform(0.3, 0.8), true));
    sc.timeline.back().interval_s = {0.2, 0.2};
    sc.timeline.back().second_ratio = {1.0, 1.0};
    const int extra = 1 + static_cast<int>(r.below(3));
    for (int i = 0; i < extra; ++i) {
      const double t = r.uniform(1.0, 3.5);
      switch (r.below(4)) {
        case 0:
          sc.timeline.push_back(tap_entry(r, t, true));
          break;
        case 1:
          sc.timeline.push_back(tap_entry(r, t, false));
          break;
        case 2:
          sc.timeline.push_back(push_entry(r, t));
          break;
        default:
          sc.timeline.push_back(hand_entry(r, t));
          break;
      }
    }
    const TeachOptions o;
    const TeachSummary s = RunTeach(sc, o);
    ASSERT_TRUE(s.ok()) << sc.name << ": " << s.message;
    const SessionTrace& tr = s.trace;
    ASSERT_GT(tr.size(), 390u);
    // S1, with an independent recognizer.
    const auto rec = recognized(tr, o.teaching.recognizer);
    std::size_t next = 0;
    bool armed = false;
    double t_entry = 0.0, t_force = 0.0, t_locked = tr.t[0];
    BehaviorState prev = BehaviorState::closed;
    for (std::size_t i = 0; i < tr.size(); ++i) {
      while (next < rec.size() && rec[next].t_decided <= tr.t[i] + 1e-9) armed = true, ++next;
      const BehaviorState st = tr.state[i];
      if (st == BehaviorState::force_free) {
        ASSERT_TRUE(armed || prev == BehaviorState::force_free) << sc.name << " t " << tr.t[i];
        // ... and by a double tap the scenario scripted after the lock (simulator truth).
        if (prev != BehaviorState::force_free) {
          ASSERT_GE(scripted_double_tap(s.run, t_locked, tr.t[i]), 0)
              << sc.name << " unlock at " << tr.t[i] << ", locked since " << t_locked;
          ++matched_unlocks;
        }
        EXPECT_EQ(tr.mode[i], controller::Mode::force_free);
        if (prev != BehaviorState::force_free) t_entry = t_force = tr.t[i], ++ff_episodes;
        if (fnorm(tr, i) > o.teaching.teach_force) t_force = tr.t[i];
        // S2: never 1 s in force-free without effective teaching force.
        ASSERT_LT(tr.t[i] - std::max(t_entry, t_force), o.teaching.idle_timeout_s - 1e-9)
            << sc.name << " t " << tr.t[i];
        armed = false;  // consumed by this force-free episode
      } else {
        EXPECT_EQ(tr.mode[i], controller::Mode::position);
        if (prev == BehaviorState::force_free) armed = false, t_locked = tr.t[i];  // a lock
      }
      prev = st;
    }
    for (const Event& e : s.timeline) {
      if (e.from == BehaviorState::force_free && e.to == BehaviorState::locked) {
        timeouts += e.trigger == Trigger::no_teaching_force;
        tap_locks += e.trigger == Trigger::double_tap;
      }
    }
  }
  std::printf(
      "teaching: %d sessions, %d force-free episodes, %d locked by 1 s without force, %d by a "
      "double tap\n",
      kSessions, ff_episodes, timeouts, tap_locks);
  EXPECT_GT(ff_episodes, kSessions / 2);  // the properties were exercised
  EXPECT_EQ(matched_unlocks, ff_episodes);
  EXPECT_GT(timeouts, 10);
}

behavior::Trajectory random_trajectory(Rng& r, const JointVector& q0) {
  JointVector d = JointVector::Zero(7);
  for (int j = 0; j < 4; ++j) d[j] = r.uniform(-0.35, 0.35);
  const double T = r.uniform(1.5, 2.5);
  const int n = static_cast<int>(std::lround(T * 100)) + 1;
  behavior::Trajectory tr;
  tr.t.resize(n);
  tr.q.resize(n, 7);
  tr.dq = SampleMatrix::Zero(n, 7);
  tr.tau_ext = SampleMatrix::Zero(n, 7);
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);
    const double s = u * u * u * (10 - 15 * u + 6 * u * u);
    tr.t[i] = 0.01 * i;
    tr.q.row(i) = (q0 + s * d).transpose();
  }
  return tr;
}

TEST(Safety, PlaybackSessions) {
  const model::RobotModel m = model::RobotModel::panda();
  model::Workspace ws(m);
  int collisions = 0, restarts = 0, done = 0, stopped = 0, timed_out = 0;
  double worst_estop = 0.0;
  for (int k = 0; k < kSessions; ++k) {
    Rng r = Rng::stream(20260505, static_cast<std::uint64_t>(k), 2);
    const JointVector q0 = home();
    const behavior::Trajectory traj = random_trajectory(r, q0);
    Scenario sc;
    sc.name = "safety-replay-" + std::to_string(k);
    sc.seed = static_cast<std::uint64_t>(k);
    sc.duration_s = 5.0;
    JointVector qi = q0;
    for (int j = 0; j < 4; ++j) qi[j] += r.uniform(-0.08, 0.08);
    sc.initial_q.assign(qi.data(), qi.data() + 7);
    // Most sessions: an obstacle on the path (a sphere around the flange at a random point).
    if (r.below(4) != 0) {
      const auto i = static_cast<Eigen::Index>(r.below(static_cast<std::uint64_t>(traj.size())));
      const JointVector qp = traj.q.row(std::max<Eigen::Index>(i, traj.size() / 3)).transpose();
      Entry e;
      e.kind = EntryKind::obstacle;
      e.at = {0.0, 0.0};
      e.shape = ObstacleShape::sphere;
      e.origin = ws.position(qp, 6, Eigen::Vector3d(0, 0, 0.1)) + 0.03 * unit(r);
      e.radius = r.uniform(0.03, 0.06);
      e.stiffness = 2e4;
      e.damping = 200;
      e.until = r.uniform(1.0, 4.0);
      e.touch = {{"panda_link7", Eigen::Vector3d(0, 0, 0.1)}};
      sc.timeline.push_back(e);
    }
    const int extra = static_cast<int>(r.below(4));
    for (int i = 0; i < extra; ++i) {
      const double t = r.uniform(0.5, 4.5);
      switch (r.below(3)) {
        case 0:
          sc.timeline.push_back(tap_entry(r, t, true));
          break;
        case 1:
          sc.timeline.push_back(tap_entry(r, t, false));
          break;
        default:
          sc.timeline.push_back(push_entry(r, t));
          break;
      }
    }
    // A restart double tap (equal taps, on the grid) late in most sessions.
    if (r.below(3) != 0) {
      Entry e = tap_entry(r, std::round(r.uniform(3.0, 4.2) * 100) / 100, true);
      e.interval_s = {0.2, 0.2};
      e.second_ratio = {1.0, 1.0};
      e.where.link = "panda_link3";
      sc.timeline.push_back(e);
    }
    ReplayOptions o;
    if (k % 4 == 3) o.playback.mode = behavior::PlaybackMode::via_point, o.via_points = 5;
    const ReplaySummary s = RunReplay(sc, traj, o);
    ASSERT_TRUE(s.ok()) << sc.name << ": " << s.message;
    const SessionTrace& tr = s.trace;
    const auto rec = recognized(tr, o.playback.recognizer);
    const auto n = static_cast<std::size_t>(tr.dof);
    bool reacting = false;  // from a collision to the restart
    std::size_t next = 0;
    double t_estop = -1.0, t_compliant = 0.0;
    long long hi = -1, hi_at_collision = -1;
    Eigen::VectorXd held;
    for (std::size_t i = 0; i < tr.size(); ++i) {
      const BehaviorState st = tr.state[i];
      bool tap_now = false;
      while (next < rec.size() && rec[next].t_decided <= tr.t[i] + 1e-9) tap_now = true, ++next;
      const Eigen::Map<const JointVector> qs(tr.q_set.data() + i * n, tr.dof);
      if (st == BehaviorState::emergency_stop || st == BehaviorState::compliant) {
        if (!reacting) {
          reacting = true;
          hi_at_collision = hi;
          ++collisions;
        }
      }
      if (reacting) {
        if (st == BehaviorState::back_to_start) {
          // S3: the only way out of the reaction is a recognized double tap, at this tick, and
          // one the scenario scripted after compliant began (simulator truth).
          ASSERT_TRUE(tap_now) << sc.name << " t " << tr.t[i];
          ASSERT_GE(scripted_double_tap(s.run, t_compliant, tr.t[i]), 0)
              << sc.name << " restart at " << tr.t[i] << ", compliant since " << t_compliant;
          reacting = false;
          ++restarts;
        } else {
          ASSERT_TRUE(st == BehaviorState::emergency_stop || st == BehaviorState::compliant)
              << sc.name;
          ASSERT_NE(tr.mode[i], controller::Mode::position) << sc.name << " t " << tr.t[i];
          if (st == BehaviorState::compliant) {
            if (i > 0 && tr.state[i - 1] != BehaviorState::compliant) t_compliant = tr.t[i];
            if (i > 0 && tr.state[i - 1] == BehaviorState::compliant) {
              ASSERT_EQ(qs, held) << sc.name << " t " << tr.t[i];
            }
            held = qs;
          }
        }
      }
      // S4.
      if (st == BehaviorState::emergency_stop) {
        if (t_estop < 0.0) t_estop = tr.t[i];
        ASSERT_LT(tr.t[i] - t_estop, o.playback.estop_max_s - 1e-9) << sc.name;
        worst_estop = std::max(worst_estop, tr.t[i] - t_estop + 0.01);
      } else {
        t_estop = -1.0;
      }
      // S5.
      if (st == BehaviorState::tracking || st == BehaviorState::via_point) {
        ASSERT_GE(tr.point[i], hi) << sc.name << " t " << tr.t[i];
        if (hi_at_collision >= 0) {
          ASSERT_GT(tr.point[i], hi_at_collision) << sc.name << " t " << tr.t[i];
        }
        hi = std::max(hi, tr.point[i]);
      }
    }
    for (const auto& c : s.stats.collisions) (c.timed_out ? timed_out : stopped) += 1;
    done += std::isfinite(s.stats.t_done);
  }
  std::printf(
      "playback: %d sessions, %d collisions (%d stopped, %d e-stop timeouts; longest e-stop %.2f "
      "s), "
      "%d restarts, %d finished\n",
      kSessions, collisions, stopped, timed_out, worst_estop, restarts, done);
  EXPECT_GT(collisions, kSessions / 3);
  EXPECT_GT(restarts, 5);
  EXPECT_GT(done, 10);
}

}  // namespace
}  // namespace dteach::sim
