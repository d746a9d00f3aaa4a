// Interactions (closed forms), scenario parsing and validation, the shipped Section III.C
// scenario through the recognizer, human variation against a = 0.99, collisions, determinism.
#include "dteach/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <unistd.h>
#include <vector>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/sim/realism.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::sim {
namespace {

constexpr double kPi = std::numbers::pi;
const std::filesystem::path kRoot = DTEACH_SOURCE_DIR;

std::string error_of(const std::string& yaml) {
  try {
    const Scenario s = parse_scenario(yaml, "t.yaml");
    s.validate(model::RobotModel::panda());
  } catch (const Error& e) {  // ConfigError for values, InputError for the YAML's shape
    return e.what();
  }
  return "";
}

// ------------------------------------------------------------------ interactions

TEST(Interactions, TapIsHalfSinePulses) {
  TapLaw tap({{1.0, 0.04, 30.0}, {1.2, 0.02, 15.0}}, Eigen::Vector3d(0, 0, 2));
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  EXPECT_NEAR(tap.force(1.02, z, z).z(), 30.0, 1e-12);               // peak at mid-pulse
  EXPECT_NEAR(tap.force(1.01, z, z).z(), 30.0 * std::sin(kPi / 4), 1e-12);
  EXPECT_EQ(tap.force(1.05, z, z).norm(), 0.0);                       // between pulses
  EXPECT_NEAR(tap.force(1.21, z, z).z(), 15.0, 1e-12);
  EXPECT_EQ(tap.force(0.99, z, z).x(), 0.0);
  EXPECT_NEAR(tap.force(1.01, z, z).head<2>().norm(), 0.0, 1e-15);   // unit direction
}

TEST(Interactions, PushIsATrapezoid) {
  PushProfile p;
  p.t_start = 2.0, p.ramp_up = 0.5, p.plateau = 1.0, p.ramp_down = 0.25, p.peak = 8.0;
  EXPECT_NEAR(p.value(2.25), 4.0, 1e-12);
  EXPECT_NEAR(p.value(3.0), 8.0, 1e-12);
  EXPECT_NEAR(p.value(3.625), 4.0, 1e-12);
  EXPECT_EQ(p.value(3.75), 0.0);
  EXPECT_DOUBLE_EQ(p.t_end(), 3.75);
}

TEST(Interactions, HandFollowsAMinimumJerkPathWithReversals) {
  HandPlan hp;
  hp.t_grip = 1.0, hp.grip_s = 0.5, hp.t_move = 1.5;
  hp.waypoints = {Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0.2, 0.1, 0)};
  hp.segment_s = {2.0, 1.0};
  hp.reversals = {{2.0, 0.4, 0.03}};
  hp.hold_s = 1.0, hp.release_s = 0.5, hp.stiffness = 500, hp.damping = 20;
  HandLaw hand(hp);
  const Eigen::Vector3d x0(0.3, -0.1, 0.5);
  EXPECT_EQ(hand.force(1.2, x0, Eigen::Vector3d::Zero()).norm(), 0.0);  // before begin()
  hand.begin(x0);
  Eigen::Vector3d x, v;
  hand.target(2.5, x, v);  // mid first segment: s(1/2) = 1/2, ds/dt = 30/16 / 2 s
  EXPECT_NEAR((x - (x0 + Eigen::Vector3d(0.1, 0, 0))).norm(), 0.0, 1e-12);
  EXPECT_NEAR(v.x(), 0.2 * 30.0 / 16.0 / 2.0, 1e-12);
  hand.target(2.2, x, v);  // inside the reversal (2.0..2.4): pulled back by 0.03 sin^2(pi/2)
  Eigen::Vector3d xr, vr;
  hp.reversals.clear();
  HandLaw plain(hp);
  plain.begin(x0);
  plain.target(2.2, xr, vr);
  EXPECT_NEAR(xr.x() - x.x(), 0.03, 1e-12);
  // Velocity is the derivative of the target (central differences), reversal included.
  Eigen::Vector3d xa, xb, va;
  for (double t : {1.7, 2.1, 2.33, 3.9}) {
    hand.target(t + 1e-6, xa, va);
    hand.target(t - 1e-6, xb, va);
    hand.target(t, x, v);
    EXPECT_NEAR(((xa - xb) / 2e-6 - v).norm(), 0.0, 1e-6) << t;
  }
  hand.target(5.0, x, v);  // stopped at the last waypoint, holding
  EXPECT_NEAR((x - (x0 + hp.waypoints[1])).norm(), 0.0, 1e-12);
  EXPECT_EQ(v.norm(), 0.0);
  EXPECT_DOUBLE_EQ(hand.grip(1.25), 0.5);  // closing over 1.0 .. 1.5
  EXPECT_DOUBLE_EQ(hand.grip(5.25), 1.0);  // t_stop 4.5, holding until t_release 5.5
  EXPECT_DOUBLE_EQ(hand.grip(5.75), 0.5);  // opening over 5.5 .. 6.0
  EXPECT_EQ(hand.grip(6.0), 0.0);
  // Force: spring-damper times grip.
  const Eigen::Vector3d f = hand.force(5.0, x + Eigen::Vector3d(0, 0, 0.01), Eigen::Vector3d(0, 0, 0.1));
  EXPECT_NEAR(f.z(), -500 * 0.01 - 20 * 0.1, 1e-9);
}

TEST(Interactions, ObstaclePushesOnlyWhilePenetrated) {
  ObstacleSpec s;
  s.origin = Eigen::Vector3d(0, 0, 0.2);
  s.normal = Eigen::Vector3d(0, 0, 2);
  s.stiffness = 1e4, s.damping = 100, s.t_appear = 1.0;
  ObstacleLaw plane(s);
  const Eigen::Vector3d inside(0, 0, 0.198), v_in(0, 0, -0.1);
  EXPECT_EQ(plane.force(0.5, inside, v_in).norm(), 0.0);  // not there yet
  EXPECT_NEAR(plane.force(1.5, inside, v_in).z(), 1e4 * 0.002 + 100 * 0.1, 1e-9);
  EXPECT_EQ(plane.force(1.5, Eigen::Vector3d(0, 0, 0.21), v_in).norm(), 0.0);
  EXPECT_EQ(plane.force(1.5, inside, Eigen::Vector3d(0, 0, 1.0)).norm(), 0.0);  // never pulls
  s.shape = ObstacleShape::sphere, s.origin = Eigen::Vector3d(1, 0, 0), s.radius = 0.1;
  ObstacleLaw ball(s);
  const Eigen::Vector3d f = ball.force(2.0, Eigen::Vector3d(1.0, 0.095, 0), Eigen::Vector3d::Zero());
  EXPECT_NEAR(f.y(), 1e4 * 0.005, 1e-9);
  EXPECT_NEAR(minimum_jerk(0.5), 0.5, 1e-15);
  EXPECT_EQ(minimum_jerk(2.0), 1.0);
}

// ------------------------------------------------------------------ parsing

TEST(Scenario, RealismKeysAreReadAndChecked) {
  const Scenario s = parse_scenario(
      "noise: {torque_scale: 2, encoder_resolution: 1.2e-5, velocity_sd: 5e-4}\n"
      "observer: {gain: 100, method: momentum, inertia_scale: 0.8}\n"
      "joint_limits: {enabled: false, stop_stiffness: 1e4, stop_damping_ratio: 0.5}\n",
      "t.yaml");
  EXPECT_EQ(s.torque_noise_scale, 2.0);
  EXPECT_EQ(s.encoder_resolution, 1.2e-5);
  EXPECT_EQ(s.velocity_noise, 5e-4);
  EXPECT_EQ(s.estimator, estimator::Method::momentum);
  EXPECT_EQ(s.inertia_scale, 0.8);
  EXPECT_FALSE(s.joint_limits);
  EXPECT_EQ(s.stop_stiffness, 1e4);
  EXPECT_EQ(s.stop_damping_ratio, 0.5);
  EXPECT_NO_THROW(s.validate(model::RobotModel::panda()));
  EXPECT_EQ(parse_scenario("observer: {method: static}", "t.yaml").estimator, estimator::Method::static_model);
  EXPECT_EQ(error_of("observer: {method: kalman}"),
            "t.yaml, line 1, column 20: observer.method: 'kalman' is not an estimator (momentum, "
            "static)");
  EXPECT_EQ(error_of("joint_limits: {enabled: maybe}"),
            "t.yaml, line 1, column 25: joint_limits.enabled: 'maybe' is not true or false");
  EXPECT_EQ(error_of("observer: {inertia_scale: 0}"),
            "scenario t: observer.inertia_scale = 0: must be a finite number > 0");
  EXPECT_EQ(error_of("noise: {velocity_sd: -1}"), "scenario t: noise.velocity_sd = -1: must be in [0, 1] rad/s");
}

TEST(Scenario, ErrorsNameFileFieldAndProblem) {
  EXPECT_EQ(error_of("durations: 3"),
            "t.yaml, line 1, column 1: top level: unknown key 'durations' (known: name, description, seed, duration_s, "
            "initial_q, rates, noise, observer, joint_limits, controller, realism, labels, timeline)");
  EXPECT_EQ(error_of("timeline:\n  - {at: 1, tap: {link: panda_link4, peak: 3}}"),
            "t.yaml, line 2, column 18: timeline[0].tap: unknown key 'peak' (known: link, point, direction, duration_s, "
            "peak_n, label)");
  EXPECT_EQ(error_of("timeline:\n  - {at: 1, double_tap: {link: panda_link4, interval_s: [0.3, 0.1]}}"),
            "t.yaml, line 2, column 57: timeline[0].double_tap.interval_s: range [0.3, 0.1]: lo must be <= hi");
  EXPECT_NE(error_of("timeline:\n  - {at: 1, tap: {link: hand}}").find(
                "timeline[0].tap.link = hand: is not a link of the model"),
            std::string::npos);
  EXPECT_EQ(error_of("rates: {log_hz: 300}"),
            "scenario t: rates.log_hz = 300: must divide control_hz = 1000");
  EXPECT_EQ(error_of("duration_s: 4000"), "scenario t: duration_s = 4000: must be in (0, 3600] s");
  EXPECT_EQ(error_of("initial_q: [0, 0]"), "scenario t: initial_q: has 2 entries but the robot has 7 joints");
  EXPECT_EQ(error_of("observer: {gain: [100, 0, 100, 100, 100, 100, 100]}"),
            "scenario t: observer.gain[2] = 0: must be a finite number > 0");
  EXPECT_EQ(error_of("observer: {gain: [100, 100]}"),
            "scenario t: observer.gain = 2 entries: must have dof entries or one");
  EXPECT_EQ(error_of("timeline:\n  - {at: 1, mode: floating}"),
            "t.yaml, line 2, column 19: timeline[0].mode: 'floating' is not a mode (position, compliant, force_free, "
            "emergency_stop)");
  EXPECT_EQ(error_of("timeline:\n  - {at: 1}"),
            "t.yaml, line 2, column 5: timeline[0]: needs exactly one of mode, move, tap, double_tap, push, teaching, "
            "release, obstacle");
  EXPECT_EQ(error_of("duration_s: abc"), "t.yaml, line 1, column 13: duration_s: 'abc' is not a finite number");
  // A key without a value (found by fuzzing: the missing value was dereferenced).
  EXPECT_EQ(error_of("timeline:\n  - {at: 1, mode}"),
            "t.yaml, line 2, column 5: timeline[0]: 'mode' has no value");
  EXPECT_THROW((void)load_scenario(kRoot / "no-such.yaml"), InputError);
}

TEST(Scenario, TapsTheLogCannotHoldAreRefused) {
  // Each was simulated and labelled: a double tap at 5 s of a 1.5 s scenario as double_tap
  // [1.5, 1.5], one whose second tap fell after the end as a double tap, a tap of no force or a
  // second tap of none as a tap.
  const std::string head = "duration_s: 1.5\ntimeline:\n  - ";
  const std::string dt = "double_tap: {link: panda_link5, duration_s: 0.04, interval_s: 0.2";
  EXPECT_EQ(error_of(head + "{at: 5, " + dt + "}}"),
            "scenario t: timeline[0].at = 5: must be before the scenario's end (duration_s = 1.5)");
  EXPECT_EQ(error_of(head + "{at: 1.3, " + dt + "}}"),
            "scenario t: timeline[0].at = 1.3: lets the double_tap end at up to 1.54 s, "
            "after the scenario's end (duration_s = 1.5): its label would cover force the log does "
            "not have");
  EXPECT_EQ(error_of(head + "{at: 0.5, " + dt + ", peak_n: 0}}"),
            "scenario t: timeline[0].double_tap.peak_n = 0: must be finite, > 0, lo <= hi");
  EXPECT_EQ(error_of(head + "{at: 0.5, " + dt + ", second_ratio: 0}}"),
            "scenario t: timeline[0].double_tap.second_ratio = 0: must be finite, > 0, lo <= hi");
  EXPECT_EQ(error_of(head + "{at: 1.47, tap: {link: panda_link5, duration_s: 0.04}}"),
            "scenario t: timeline[0].at = 1.47: lets the tap end at up to 1.51 s, after the "
            "scenario's end (duration_s = 1.5): its label would cover force the log does not have");
  EXPECT_EQ(error_of(head + "{at: 0.5, " + dt + "}}"), "");
}

TEST(Scenario, AnglesInDegreesAreRefused) {
  // 135 in initial_q ran as an "unstable" simulation; a move target in degrees drove the arm at
  // 10 rad/s into its stops, and both ended "ok" or with a message about contact gains.
  EXPECT_EQ(
      error_of("initial_q: [0, -45, 0, -135, 0, 90, 45]"),
      "scenario t: initial_q[1] = -45: is more than a turn (2 pi rad) from zero: angles are in "
      "rad (degrees? -45 deg = -0.7853981633974483 rad)");
  EXPECT_NE(error_of("timeline:\n  - {at: 1, move: {q: [0, 0, 0, -90, 0, 1.5, 0.8]}}")
                .find("timeline[0].move.q[3] = -90: is more than a turn"),
            std::string::npos);
  EXPECT_EQ(error_of("timeline:\n  - {at: 1, move: {q: [0, 0, 0, -3.1, 0, 1.5, 0.8]}}"), "");
}

// ------------------------------------------------------------------ the paper's experiment

struct Outcome {
  int recognized = 0;
  std::vector<std::string> rejections;  // reasons, in time order
  int matched_labels = 0;               // double_tap labels with a recognition inside
  int double_tap_labels = 0;
  bool false_recognition = false;       // a recognition outside every double_tap label
};

Outcome judge(const log::JointLog& lg, const recognizer::Params& p) {
  Outcome o;
  const recognizer::Result r = scoring::recognize(lg, p);
  std::vector<bool> used(lg.labels.size(), false);
  for (const auto& l : lg.labels) o.double_tap_labels += l.kind == log::LabelKind::double_tap;
  for (const recognizer::Event& e : r.events) {
    if (!e.recognized) {
      o.rejections.emplace_back(recognizer::to_string(e.reason));
      continue;
    }
    ++o.recognized;
    bool hit = false;
    for (std::size_t i = 0; i < lg.labels.size(); ++i) {
      const auto& l = lg.labels[i];
      if (l.kind == log::LabelKind::double_tap && !used[i] && e.t_decided >= l.t_start &&
          e.t_decided <= l.t_end) {
        used[i] = hit = true;
        ++o.matched_labels;
        break;
      }
    }
    o.false_recognition |= !hit;
  }
  return o;
}

TEST(Scenario, PaperSection3CIsRecognizedAsInThePaper) {
  // datasets/scenarios/paper-section3c.yaml: locked -> double tap -> force-free teaching with two
  // quick reversals -> the human stops and lets go -> double tap -> locked -> single tap -> double
  // tap -> force-free teaching -> double tap -> locked -> double tap -> force-free. With the
  // paper's Table 2 (calibration/paper-dcra.yaml) on the logged observer output: every true
  // double tap recognized inside its label, the two pseudo double taps rejected because the arm
  // moves, the single tap rejected (timeout), nothing else. Same with panda-sim.yaml.
  const Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-section3c.yaml");
  const ScenarioSummary sum = sim::Simulate(sc);
  ASSERT_TRUE(sum.ok()) << sum.message;
  std::fputs(sum.brief_report().c_str(), stdout);
  EXPECT_EQ(sum.label_counts[static_cast<int>(log::LabelKind::double_tap)], 5);
  EXPECT_EQ(sum.label_counts[static_cast<int>(log::LabelKind::pseudo_double_tap)], 2);
  EXPECT_EQ(sum.label_counts[static_cast<int>(log::LabelKind::single_tap)], 1);
  for (const char* cal : {"calibration/paper-dcra.yaml", "calibration/panda-sim.yaml"}) {
    const Outcome o = judge(sum.log, recognizer::load_params(kRoot / cal));
    EXPECT_EQ(o.recognized, 5) << cal;
    EXPECT_EQ(o.matched_labels, 5) << cal;
    EXPECT_FALSE(o.false_recognition) << cal;
    EXPECT_EQ(o.rejections, (std::vector<std::string>{"moving", "moving", "timeout"})) << cal;
  }
  // The receptor joints of the labels (largest |tau_true| / c1) are those the taps were aimed
  // at: 4, 1, 4, 3, 1; the states follow the script.
  std::vector<int> joints;
  for (const auto& l : sum.log.labels)
    if (l.kind == log::LabelKind::double_tap) joints.push_back(l.joint);
  EXPECT_EQ(joints, (std::vector<int>{4, 1, 4, 3, 1}));
  const auto state_at = [&](double t) {
    return static_cast<log::BehaviorState>(sum.log.samples.state[static_cast<log::Index>(std::lround(t * 100))]);
  };
  EXPECT_EQ(state_at(1.0), log::BehaviorState::locked);
  EXPECT_EQ(state_at(6.0), log::BehaviorState::force_free);
  EXPECT_EQ(state_at(14.0), log::BehaviorState::locked);
  EXPECT_EQ(state_at(33.0), log::BehaviorState::force_free);
}

TEST(Scenario, HumanVariationNeedsALowerA) {
  // The same experiment with human-like taps: each tap's start uniform within 10 ms (a random
  // phase against the 100 Hz log), double-tap intervals uniform in [0.12, 0.28] s and second
  // taps 85-110 % of the first. a = 0.8 (panda-sim.yaml) still recognizes every double tap and
  // rejects the rest; the paper's a = 0.99 misses some (docs/simulator.md explains why).
  Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-section3c.yaml");
  for (Entry& e : sc.timeline) {
    if (e.kind == EntryKind::tap || e.kind == EntryKind::double_tap) e.at.hi = e.at.lo + 0.01;
    if (e.kind == EntryKind::double_tap) {
      e.interval_s = {0.12, 0.28};
      e.second_ratio = {0.85, 1.1};
    }
  }
  int paper_recognized = 0, total = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    sc.seed = seed;
    const ScenarioSummary sum = sim::Simulate(sc);
    ASSERT_TRUE(sum.ok());
    const Outcome sim = judge(sum.log, recognizer::load_params(kRoot / "calibration/panda-sim.yaml"));
    EXPECT_EQ(sim.matched_labels, sim.double_tap_labels) << "seed " << seed;
    EXPECT_EQ(sim.recognized, sim.double_tap_labels) << "seed " << seed;
    EXPECT_EQ(sim.rejections, (std::vector<std::string>{"moving", "moving", "timeout"})) << "seed " << seed;
    const Outcome paper = judge(sum.log, recognizer::load_params(kRoot / "calibration/paper-dcra.yaml"));
    EXPECT_FALSE(paper.false_recognition);
    paper_recognized += paper.matched_labels;
    total += paper.double_tap_labels;
  }
  std::printf("human-like taps, 3 seeds: a = 0.8 recognizes %d of %d, a = 0.99 recognizes %d of %d\n",
              total, total, paper_recognized, total);
  EXPECT_LT(paper_recognized, total);
}

// ------------------------------------------------------------------ playback (Figs. 13-15)

TEST(Scenario, PaperTable3PlaybackCollisionAndRestart) {
  // datasets/scenarios/paper-table3.yaml, Table 3: tracking -> collision -> e-stop -> compliant ->
  // pushed (yields) -> released (back) -> double tap -> tracking to the end.
  const Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-table3.yaml");
  const ScenarioSummary sum = sim::Simulate(sc);
  ASSERT_TRUE(sum.ok()) << sum.message;
  const log::JointLog& lg = sum.log;
  const auto row = [&](double t) { return static_cast<log::Index>(std::lround(t * 100)); };
  const auto state = [&](double t) { return static_cast<log::BehaviorState>(lg.samples.state[row(t)]); };
  ASSERT_EQ(sum.truth[2].labels.size(), 1u);  // the collision
  EXPECT_LT(sum.truth[2].t_start, 2.4);        // before the scripted e-stop
  EXPECT_EQ(state(2.0), log::BehaviorState::locked);
  EXPECT_EQ(state(2.41), log::BehaviorState::emergency_stop);
  EXPECT_EQ(state(2.9), log::BehaviorState::compliant);  // stopped and handed over within 0.5 s
  // Pushed 5.0-8.5 s: yields, then returns to where it stood before the push.
  const JointVector before = lg.q().row(row(4.9)).transpose();
  const double moved = (lg.q().row(row(7.5)).transpose() - before).cwiseAbs().maxCoeff();
  const double back = (lg.q().row(row(9.9)).transpose() - before).cwiseAbs().maxCoeff();
  std::printf("fig14: pushed %.4f rad, %.5f rad from the equilibrium 1.4 s after the release\n", moved, back);
  EXPECT_GT(moved, 0.01);
  EXPECT_LT(back, 0.05 * moved);
  // The double tap restarts: recognized once (the collision spike itself is rejected: moving).
  const recognizer::Result r = scoring::recognize(lg, recognizer::load_params(kRoot / "calibration/paper-dcra.yaml"));
  int recognized = 0;
  for (const auto& e : r.events) {
    if (e.recognized) {
      ++recognized;
      EXPECT_NEAR(e.t_decided, 10.25, 0.05);
    }
  }
  EXPECT_EQ(recognized, 1);
  EXPECT_EQ(state(16.9), log::BehaviorState::locked);
  JointVector target(7);
  target << 0.6, -0.485, 0.0, -2.656, 0.0, 1.571, 0.785;
  EXPECT_LT((lg.q().row(lg.size() - 1).transpose() - target).cwiseAbs().maxCoeff(), 5e-3);
}

// ------------------------------------------------------------------ collision

TEST(Scenario, CollisionWithAnObstacleIsLabelledAndStopped) {
  // Position mode: the set point moves the flange from z = 0.60 m down to 0.37 m in 2 s while a
  // plane at z = 0.45 m is there; the flange hits it and is pressed on it by the PD (penetration
  // ~ F / k), the e-stop is scripted at 1.8 s and hands over to compliant. Checks: a collision
  // label over the contact, a bounded penetration, the stop, the observer seeing the contact.
  const std::string yaml = R"(
name: collision
duration_s: 4
timeline:
  - {at: 0.0, mode: position}
  - {at: 0.5, move: {q: [0.0, -0.485, 0.0, -2.656, 0.0, 1.571, 0.785], duration_s: 2.0}}
  - at: 0.2
    obstacle: {shape: plane, origin: [0, 0, 0.45], normal: [0, 0, 1], stiffness: 20000, damping: 200,
               touch: [{link: panda_link7, point: [0, 0, 0.1]}]}
  - {at: 1.8, mode: emergency_stop}
)";
  const model::RobotModel m = model::RobotModel::panda();
  {
    model::Workspace ws(m);
    JointVector q(7);
    q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
    const double z0 = ws.position(q, 6, Eigen::Vector3d(0, 0, 0.1)).z();
    q << 0.0, -0.485, 0.0, -2.656, 0.0, 1.571, 0.785;
    const double z1 = ws.position(q, 6, Eigen::Vector3d(0, 0, 0.1)).z();
    ASSERT_GT(z0, 0.55) << "the flange must start above the plane";
    ASSERT_LT(z1, 0.40) << "and the move must end below it";
  }
  const ScenarioSummary sum = sim::Simulate(parse_scenario(yaml, "collision"), &m);
  ASSERT_TRUE(sum.ok()) << sum.message;
  const EntryTruth& hit = sum.truth[2];
  ASSERT_EQ(hit.labels.size(), 1u);
  EXPECT_EQ(hit.labels[0].kind, log::LabelKind::collision);
  EXPECT_GT(hit.contact_s, 0.1);
  EXPECT_GT(hit.t_start, 0.5);
  EXPECT_GT(hit.max_force_n, 5.0);
  // Penetration never beyond max force / k + a margin for the impact.
  double z_min = 1.0;
  for (log::Index i = 0; i < sum.log.size(); ++i) {
    model::Workspace ws(m);
    const JointVector q = sum.log.q().row(i).transpose();
    z_min = std::min(z_min, ws.position(q, 6, Eigen::Vector3d(0, 0, 0.1)).z());
  }
  std::printf("collision: contact %.2f s, max force %.1f N, deepest %.2f mm\n", hit.contact_s,
              hit.max_force_n, 1000 * (0.45 - z_min));
  EXPECT_LT(0.45 - z_min, 1.5 * hit.max_force_n / 2e4 + 1e-3);
  // The e-stop handed over to compliant and the arm stands still.
  EXPECT_EQ(sum.log.samples.state[sum.log.size() - 1], static_cast<int>(log::BehaviorState::compliant));
  EXPECT_LT(sum.log.dq().row(sum.log.size() - 1).norm(), 0.01);
  // The observer sees the collision: its estimate crosses 10 Nm within 30 ms of the first contact
  // (first-order lag 1/K = 20 ms) and reaches at least half the true peak.
  double true_peak = 0.0, est_peak = 0.0, t_seen = -1.0;
  for (log::Index i = 0; i < sum.log.size(); ++i) {
    const double t = sum.log.t()[i];
    if (t < hit.t_start - 1e-9 || t > hit.t_start + 0.5) continue;
    true_peak = std::max(true_peak, sum.log.samples[log::Channel::tau_ext_true].row(i).norm());
    est_peak = std::max(est_peak, sum.log.tau_ext().row(i).norm());
    if (t_seen < 0.0 && sum.log.tau_ext().row(i).norm() > 10.0) t_seen = t;
  }
  std::printf("collision seen by the observer %.0f ms after contact; peaks %.1f (estimate) / %.1f Nm (true)\n",
              1000 * (t_seen - hit.t_start), est_peak, true_peak);
  ASSERT_GE(t_seen, hit.t_start);
  EXPECT_LE(t_seen - hit.t_start, 0.03 + 1e-9);
  EXPECT_GE(est_peak, 0.5 * true_peak);
}

// ------------------------------------------------------------------ determinism

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Scenario, SameSeedSameBytes) {
  Scenario sc = load_scenario(kRoot / "datasets/scenarios/paper-section3c.yaml");
  sc.duration_s = 8.0;
  std::erase_if(sc.timeline, [](const Entry& e) { return e.at.hi >= 8.0; });  // refused otherwise
  for (Entry& e : sc.timeline) {
    if (e.kind == EntryKind::double_tap) e.interval_s = {0.12, 0.28};  // exercise the draws too
  }
  const auto dir = std::filesystem::temp_directory_path() / ("dteach_scn_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto write = [&](std::uint64_t seed, const char* name) {
    sc.seed = seed;
    const ScenarioSummary s = sim::Simulate(sc);
    log::write_hdf5(dir / name, std::span(&s.log, 1));
    return s;
  };
  const ScenarioSummary a = write(5, "a.h5");
  const ScenarioSummary b = write(5, "b.h5");
  const ScenarioSummary c = write(6, "c.h5");
  EXPECT_EQ(file_bytes(dir / "a.h5"), file_bytes(dir / "b.h5"));
  EXPECT_NE(file_bytes(dir / "a.h5"), file_bytes(dir / "c.h5"));
  EXPECT_EQ(a.truth[1].interval_s, b.truth[1].interval_s);
  EXPECT_NE(a.truth[1].interval_s, c.truth[1].interval_s);
  EXPECT_EQ(a.log.meta.extra.at("synth_seed"), "5");
  std::filesystem::remove_all(dir);
}

// The loader reads the scenario's controller file; the run reads nothing. Halved position gains
// make a 0.1 rad move of joint 1 lag differently, so the two logs differ exactly when the loaded
// gains are the ones run, and a run from the loaded Scenario equals one with the same gains set
// in code, after the files are gone.
TEST(Scenario, ControllerFileIsReadByTheLoaderNotByTheRun) {
  const auto dir = std::filesystem::temp_directory_path() / ("dteach_scc_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "cal");
  controller::Params soft = panda_sim_controller_params();
  soft.kp_position *= 0.5;
  {
    std::ofstream(dir / "cal" / "soft.yaml") << controller::to_yaml(soft);
    std::ofstream(dir / "s.yaml") << "duration_s: 1\ncontroller: cal/soft.yaml\n"
                                     "timeline:\n  - {at: 0.1, move: {q: [0.1, -0.785, 0, -2.356, "
                                     "0, 1.571, 0.785], duration_s: 0.5}}\n";
  }
  const Scenario sc = load_scenario(dir / "s.yaml");
  EXPECT_EQ(sc.controller_calibration, "cal/soft.yaml");
  EXPECT_EQ(sc.controller_path, dir / "cal" / "soft.yaml");
  EXPECT_EQ(controller_file(sc), sc.controller_path);
  ASSERT_TRUE(sc.controller_params.has_value());
  EXPECT_EQ(sc.controller_params->kp_position, soft.kp_position);
  std::filesystem::remove_all(dir);

  const ScenarioSummary loaded = sim::Simulate(sc);
  ASSERT_TRUE(loaded.ok()) << loaded.message;
  Scenario in_code = sc;
  in_code.controller_calibration.clear();
  in_code.controller_path.clear();
  in_code.controller_params = soft;
  Scenario stiff = in_code;
  stiff.controller_params.reset();
  const ScenarioSummary same = sim::Simulate(in_code);
  const ScenarioSummary other = sim::Simulate(stiff);
  EXPECT_TRUE(loaded.log.q() == same.log.q());
  EXPECT_FALSE(loaded.log.q() == other.log.q());

  // Parsed but not loaded: the run refuses rather than read a file relative to the cwd.
  EXPECT_EQ(error_of("controller: cal/soft.yaml"),
            "scenario t: controller = cal/soft.yaml: is not loaded (load_scenario() or "
            "load_references() reads it)");
  // A missing controller file fails at load time, naming it.
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "controller: gone.yaml\n";
  try {
    (void)load_scenario(dir / "s.yaml");
    ADD_FAILURE() << "no error for a missing controller file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "gone.yaml").string()), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// A profile given in place of the `realism:` key (a command line's --realism) wins without the
// key's file being looked up; with none given, the missing file is still the error it was.
TEST(Scenario, AGivenRealismReplacesTheKeyWithoutReadingItsFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("dteach_scr_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "duration_s: 1\nrealism: gone.yaml\n";
  try {
    (void)load_scenario(dir / "s.yaml");
    ADD_FAILURE() << "no error for a missing realism file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "gone.yaml").string()), std::string::npos) << e.what();
  }
  const Scenario sc = load_scenario(dir / "s.yaml", "panda", panda_realism());
  EXPECT_EQ(sc.realism, "panda");
  ASSERT_TRUE(sc.realism_profile.has_value());
  EXPECT_EQ(sc.realism_profile->name, panda_realism().name);
  EXPECT_TRUE(sc.realism_profile->enabled());
  EXPECT_EQ(sc.duration_s, 1.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dteach::sim
