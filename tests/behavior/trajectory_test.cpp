// The trajectory file (median filter, HDF5 round trip, refusal of other logs), the timeline
// writers and the open-loop audit.
#include "dteach/behavior/trajectory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "dteach/behavior/audit.hpp"
#include "dteach/behavior/events.hpp"
#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "signals.hpp"

namespace dteach::behavior {
namespace {

namespace fs = std::filesystem;

fs::path tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dteach_behavior_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

Trajectory seven_points() {
  Trajectory tr;
  tr.t.resize(7);
  tr.q = SampleMatrix::Zero(7, 2);
  tr.dq = SampleMatrix::Zero(7, 2);
  tr.tau_ext = SampleMatrix::Zero(7, 2);
  const double q0[7] = {0, 10, 1, 2, 3, 100, 4};
  for (int i = 0; i < 7; ++i) {
    tr.t[i] = 1.0 + 0.01 * i;
    tr.q(i, 0) = q0[i];
    tr.q(i, 1) = -q0[i];
    tr.tau_ext(i, 0) = 0.1 * i;
  }
  tr.source_log = "demo";
  return tr;
}

TEST(MedianFilter, HandComputedWindowsShrinkAtTheEnds) {
  const Trajectory raw = seven_points();
  // Window 3: the ends keep their point; inside, the median of each triple:
  // (0,10,1)->1, (10,1,2)->2, (1,2,3)->2, (2,3,100)->3, (3,100,4)->4.
  const Trajectory f3 = median_filter(raw, 3);
  const double w3[7] = {0, 1, 2, 2, 3, 4, 4};
  for (int i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(f3.q(i, 0), w3[i]) << i;
    EXPECT_DOUBLE_EQ(f3.q(i, 1), -w3[i]) << i;
  }
  // Window 5: i = 1 and 5 shrink to 3; (0,10,1,2,3)->2, (10,1,2,3,100)->3, (1,2,3,100,4)->3.
  const Trajectory f5 = median_filter(raw, 5);
  const double w5[7] = {0, 1, 2, 3, 3, 4, 4};
  for (int i = 0; i < 7; ++i) EXPECT_DOUBLE_EQ(f5.q(i, 0), w5[i]) << i;
  // dq by central differences of the filtered q: (w5[3] - w5[1]) / 0.02 = 100 rad/s at i = 2.
  EXPECT_NEAR(f5.dq(2, 0), 100.0, 1e-9);
  EXPECT_NEAR(f5.dq(0, 0), (1.0 - 0.0) / 0.01, 1e-9);  // one-sided at the ends
  EXPECT_EQ(f5.filter_window, 5);
  EXPECT_EQ(f5.tau_ext, raw.tau_ext);  // the felt torque is kept as recorded
  EXPECT_THROW((void)median_filter(raw, 4), ConfigError);
  EXPECT_THROW((void)median_filter(raw, 0), ConfigError);
}

TEST(TrajectoryFile, RoundTripsBitExactlyAndNamesItsSource) {
  Trajectory a = median_filter(seven_points(), 3);
  a.name = "segment_1";
  a.source_file = "run/log.h5";
  a.end_reason = "double_tap";
  Trajectory b = a;
  b.name = "segment_2";
  b.t.array() += 5.0;
  const fs::path f = tmp("traj.h5");
  fs::remove(f);
  const std::vector<Trajectory> both{a, b};
  write_trajectories(f, both);
  const Trajectory last = read_trajectory(f);
  EXPECT_EQ(last.name, "segment_2");
  const Trajectory r = read_trajectory(f, "segment_1");
  EXPECT_EQ(r.t, a.t);
  EXPECT_EQ(r.q, a.q);
  EXPECT_EQ(r.dq, a.dq);
  EXPECT_EQ(r.tau_ext, a.tau_ext);
  EXPECT_EQ(r.source_log, "demo");
  EXPECT_EQ(r.source_file, "run/log.h5");
  EXPECT_EQ(r.filter, "median");
  EXPECT_EQ(r.filter_window, 3);
  EXPECT_EQ(r.end_reason, "double_tap");
  try {
    (void)read_trajectory(f, "segment_9");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("segment_1, segment_2"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryFile, TheLastSegmentIsTheHighestNumberNotTheLastName) {
  // HDF5 lists groups in name order: segment_1, segment_10, segment_11, segment_2, ... The last
  // taught segment is segment_11.
  const std::vector<std::string> names{"segment_1", "segment_10", "segment_11", "segment_2",
                                       "segment_9"};
  EXPECT_EQ(last_segment(names), 2u);
  EXPECT_EQ(last_segment(std::vector<std::string>{"b", "a"}), 1u);      // none numbered: the later
  EXPECT_EQ(last_segment(std::vector<std::string>{"x_3", "zzz"}), 0u);  // numbered beats not
  EXPECT_EQ(last_segment(std::vector<std::string>{"segment_7"}), 0u);
  std::vector<Trajectory> segs;
  for (int k = 1; k <= 11; ++k) {
    Trajectory s = median_filter(seven_points(), 1);
    s.name = "segment_" + std::to_string(k);
    s.t.array() += 10.0 * k;
    segs.push_back(s);
  }
  const fs::path f = tmp("eleven.h5");
  fs::remove(f);
  write_trajectories(f, segs);
  const Trajectory last = read_trajectory(f);
  EXPECT_EQ(last.name, "segment_11");
  EXPECT_DOUBLE_EQ(last.t[0], 1.0 + 110.0);
}

TEST(Timeline, TextNeedsACsvOrJsonTarget) {
  EXPECT_THROW((void)timeline_text("x.txt", {}), ConfigError);
}

TEST(TrajectoryFile, AJointLogThatIsNotATrajectoryIsRefused) {
  log::JointLog lg = to_log(seven_points());
  lg.meta.extra.clear();
  const fs::path f = tmp("plain.h5");
  fs::remove(f);
  log::write_hdf5(f, std::vector<log::JointLog>{lg});
  try {
    (void)read_trajectory(f);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a trajectory"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("plain.h5"), std::string::npos) << e.what();
  }
}

std::vector<Event> sample_events() {
  Event a;
  a.t = 0.0;
  a.from = BehaviorState::closed;
  a.to = BehaviorState::back_to_start;
  a.trigger = Trigger::start;
  Event c;
  c.t = 2.5;
  c.from = BehaviorState::tracking;
  c.to = BehaviorState::emergency_stop;
  c.trigger = Trigger::collision;
  c.joint = 1;
  c.value = 9.5;
  c.threshold = 8.0;
  c.point = 42;
  Event d;
  d.t = 10.25;
  d.from = BehaviorState::compliant;
  d.to = BehaviorState::back_to_start;
  d.trigger = Trigger::double_tap;
  d.tap.recognized = true;
  d.tap.joint = 0;
  d.tap.p1 = 12.0;
  d.tap.p2 = 11.5;
  d.tap.t_v = 0.2;
  return {a, c, d};
}

TEST(Timeline, CsvJsonAndTableCarryTheNumbersBehindEachTrigger) {
  const auto ev = sample_events();
  const std::string csv = timeline_csv(ev);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  EXPECT_NE(csv.find("2.5,tracking,emergency_stop,collision,2,9.5,8,42,"), std::string::npos)
      << csv;
  const auto j = nlohmann::json::parse(timeline_json(ev));
  ASSERT_EQ(j.size(), 3u);
  EXPECT_EQ(j[1]["trigger"], "collision");
  EXPECT_EQ(j[1]["joint"], 2);
  EXPECT_DOUBLE_EQ(j[1]["value"].get<double>(), 9.5);
  EXPECT_TRUE(j[0]["joint"].is_null());
  EXPECT_EQ(j[2]["tap"]["reason"], "recognized");
  EXPECT_DOUBLE_EQ(j[2]["tap"]["p2"].get<double>(), 11.5);
  const std::string table = format_table(ev);
  EXPECT_NE(table.find("collision (|tau_ext_2| = 9.50 Nm > 8.00 Nm)"), std::string::npos) << table;
  EXPECT_NE(table.find("emergency stop"), std::string::npos);
  EXPECT_NE(table.find("restart: back to starting point"), std::string::npos);
  EXPECT_THROW(write_timeline(tmp("t.txt"), ev), ConfigError);
}

TEST(Audit, OpenLoopTeachingOnALogDecidesAsTheMachine) {
  // A 4 s log: a double tap at 1.0 s, quiet after: force-free from 1.23 s, locked 1 s later.
  log::JointLog lg;
  lg.meta.name = "rec";
  lg.meta.dof = 7;
  lg.layout.dof = 7;
  lg.layout.set_channel(log::Channel::tau_ext, true);
  lg.layout.has_state = true;
  const int n = 401;
  lg.samples.resize(lg.layout, n);
  lg.samples.state.resize(n);
  const auto taps = test::double_tap(3, 1.0);
  for (int i = 0; i < n; ++i) {
    lg.samples.t[i] = 0.01 * i;
    lg.samples[log::Channel::q].row(i).setZero();
    lg.samples[log::Channel::dq].row(i).setZero();
    lg.samples[log::Channel::tau_ext].row(i) = test::torque_at(0.01 * i, taps).transpose();
    lg.samples.state[i] = static_cast<int>(BehaviorState::locked);
  }
  AuditOptions o;
  EXPECT_NO_THROW(o.validate(7));
  const AuditSummary s = Audit(lg, o);
  EXPECT_EQ(s.machine, "teaching");
  // Force-free 1.23 .. 2.22 s: 100 samples differ from the recorded "locked".
  EXPECT_EQ(s.disagreements, 100);
  EXPECT_EQ(s.decided.samples.state[150], static_cast<int>(BehaviorState::force_free));
  EXPECT_EQ(s.decided.samples.state[300], static_cast<int>(BehaviorState::locked));
  lg.layout.set_channel(log::Channel::tau_ext, false);
  lg.layout.set_channel(log::Channel::tau_J, true);
  lg.samples.resize(lg.layout, n);
  EXPECT_THROW((void)Audit(lg, o), InputError);
}

}  // namespace
}  // namespace dteach::behavior
