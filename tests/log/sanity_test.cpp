// Sanity checks on logs made here with a known unit mistake each; the limits are round numbers
// chosen for the test (not a robot's), so the expected findings follow by hand.
#include "dteach/log/sanity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace dteach::log {
namespace {

/// 2 joints, 1 kHz for 2 s, q oscillating inside [-1, 1] rad, dq <= 1 rad/s, tau_ext noisy.
JointLog make_log() {
  JointLog g;
  g.meta.name = "run";
  g.meta.robot = "testbot";
  g.meta.dof = 2;
  g.layout.dof = 2;
  g.layout.set_channel(Channel::tau_ext, true);
  const Index n = 2000;
  g.samples.resize(g.layout, n);
  for (Index r = 0; r < n; ++r) {
    const double t = 0.001 * static_cast<double>(r);
    g.samples.t[r] = t;
    for (int j = 0; j < 2; ++j) {
      g.samples[Channel::q](r, j) = 0.5 * std::sin(t + j);
      g.samples[Channel::dq](r, j) = 0.5 * std::cos(t + j);
      g.samples[Channel::tau_ext](r, j) = 0.01 * std::sin(37.0 * t + j);
    }
  }
  return g;
}

RobotLimits limits() {
  return {"testbot", {-2.0, -2.0}, {2.0, 2.0}, {1.0, 1.0}, {10.0, 10.0}};
}

std::vector<SanityFinding> check(const JointLog& g, const RobotLimits* lim = nullptr) {
  const auto reader = open_memory_log(g);
  return check_sanity(*reader, lim);
}

TEST(Sanity, DefaultsAreValid) { EXPECT_NO_THROW(SanityOptions{}.validate()); }

TEST(Sanity, APlausibleLogHasNoFindings) {
  const RobotLimits lim = limits();
  EXPECT_TRUE(check(make_log(), &lim).empty());
}

TEST(Sanity, MillisecondsReadAsSecondsAreRefused) {
  JointLog g = make_log();
  g.samples.t *= 1000.0;  // a 1 kHz log whose t is in ms: median step 1 "s"
  const auto f = check(g);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].severity, Severity::error);
  EXPECT_NE(f[0].message.find("log 'run', column 't': median time step 1 s (1 Hz): the "
                              "timestamps look like ms, not s"),
            std::string::npos)
      << f[0].message;
  g.samples.t *= 1e6;  // ns
  EXPECT_NE(check(g)[0].message.find("look like ns"), std::string::npos);
}

TEST(Sanity, TheUnitHintUndoesTheUnitAColumnMapApplied) {
  // ns timestamps of a 1 kHz log read as ms (a map's `unit: ms`): a median step of 1000 s. The hint
  // named the unit relative to the applied one ("look like us"), and under `unit: us` "ms".
  JointLog g = make_log();
  g.samples.t *= 1e9 * 1e-3;  // in ns (1e6 a step), times the 1e-3 s per ms the map applied
  const auto reader = open_memory_log(g);
  SanityOptions o;
  o.time_unit = TimeUnit::ms;
  const auto f = check_sanity(*reader, nullptr, o);
  ASSERT_FALSE(f.empty());
  EXPECT_NE(f[0].message.find("the timestamps look like ns, not ms; give the time unit in a column "
                              "map (time: {unit: ns})"),
            std::string::npos)
      << f[0].message;
}

TEST(Sanity, DegreesReadAsRadiansAreRefused) {
  JointLog g = make_log();
  g.samples[Channel::q] *= 180.0 / std::numbers::pi;  // q now up to 28.6 "rad"
  const RobotLimits lim = limits();
  const auto f = check(g, &lim);
  ASSERT_GE(f.size(), 1u);
  // Joint 1: 0.5 sin(t) over 2 s peaks at t = pi/2: 0.5 rad = 28.65 deg.
  EXPECT_EQ(f[0].severity, Severity::error);
  EXPECT_NE(f[0].message.find("column 'q1': q1 = 28.65 rad at t = 1.571 s is outside the "
                              "testbot's joint range [-2, 2] rad by more than 10 % of the range: "
                              "the angles look like degrees"),
            std::string::npos)
      << f[0].message;
  // Without a model, nothing to compare q with.
  EXPECT_TRUE(check(g).empty());
}

TEST(Sanity, VelocitiesAndTorquesBeyondThreeTimesTheLimit) {
  JointLog g = make_log();
  g.samples[Channel::dq](100, 1) = 3.5;   // > 3 x 1 rad/s
  g.samples[Channel::tau_ext](7, 0) = 31.0;  // > 3 x 10 Nm
  const RobotLimits lim = limits();
  const auto f = check(g, &lim);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_NE(f[0].message.find("|tau_ext1| = 31 Nm at t = 0.007 s is above 3x the testbot's limit 10 Nm"),
            std::string::npos) << f[0].message;
  EXPECT_NE(f[1].message.find("|dq2| = 3.5 rad/s at t = 0.1 s is above 3x the testbot's limit 1 rad/s"),
            std::string::npos) << f[1].message;
}

TEST(Sanity, ZeroOrConstantExternalTorqueIsAWarning) {
  JointLog g = make_log();
  g.samples[Channel::tau_ext].col(0).setZero();
  g.samples[Channel::tau_ext].col(1).setConstant(0.4);
  const auto f = check(g);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].severity, Severity::warning);
  EXPECT_NE(f[0].message.find("tau_ext is exactly 0 on joint 1 in the first 2000 samples"),
            std::string::npos) << f[0].message;
  EXPECT_NE(f[1].message.find("tau_ext is constant on joint 2 in the first 2000 samples"),
            std::string::npos) << f[1].message;
}

TEST(Sanity, AnotherRobotsLogIsAWarning) {
  JointLog g = make_log();
  g.meta.robot = "ur5";
  const RobotLimits lim = limits();
  const auto f = check(g, &lim);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].severity, Severity::warning);
  EXPECT_NE(f[0].message.find("the log names robot 'ur5' but the model is 'testbot'"),
            std::string::npos) << f[0].message;
}

}  // namespace
}  // namespace dteach::log
