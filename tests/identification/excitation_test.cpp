// Excitation design: rest at both ends, limits, derivatives, determinism, the design lowers the
// condition number.
#include "dteach/identification/excitation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "dteach/identification/identify.hpp"

namespace dteach::identification {
namespace {

ExcitationOptions quick(std::uint64_t seed) {
  ExcitationOptions o;
  o.seed = seed;
  o.duration_s = 10.0;
  o.candidates = 4;
  o.refinements = 10;
  o.taps = 1;
  return o;
}

TEST(Excitation, DefaultsAreValidAndViolationsAreNamed) {
  EXPECT_NO_THROW(ExcitationOptions{}.validate());
  ExcitationOptions o;
  o.log_rate_hz = 300.0;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "excitation option log_rate_hz = 300: must divide the 1000 Hz control rate");
  }
  o = ExcitationOptions{};
  o.ramp_s = 30.0;  // half of the default 60 s
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "excitation option ramp_s = 30: must be in [0, 30) [s] (below duration_s / 2, "
                 "as the motion ramps up and down: this ramp needs duration_s > 60 s, it is 60 s)");
  }
  o = ExcitationOptions{};
  o.harmonics = 21;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "excitation option harmonics = 21: must be in [1, 20]");
  }
}

TEST(Excitation, StartsAndEndsAtRestInsideTheLimits) {
  const model::RobotModel m = model::RobotModel::panda();
  const ExcitationOptions o = quick(3);
  const ExcitationSummary s = identification::DesignExcitation(o, m);
  const FourierTrajectory& tr = s.trajectory;
  JointVector q, dq, ddq, qa, dqa, ddqa, tau;
  tr.evaluate(0.0, q, dq, ddq);
  EXPECT_LT((q - tr.q0).norm(), 1e-12);
  EXPECT_LT(dq.norm(), 1e-12);
  tr.evaluate(tr.duration_s, q, dq, ddq);
  EXPECT_LT(dq.norm(), 1e-9);
  // Independent check at 1 kHz (the design checks at 20 Hz): positions, velocities and the
  // rigid-body torque (KDL) within the limits, and dq, ddq equal to finite differences of q, dq.
  model::Workspace ws(m);
  const double h = 1e-6;
  for (double t = 0.0; t <= tr.duration_s; t += 1e-3) {
    tr.evaluate(t, q, dq, ddq);
    tr.evaluate(t + h, qa, dqa, ddqa);
    ws.inverse_dynamics(q, dq, ddq, tau);
    for (int j = 0; j < m.dof(); ++j) {
      const auto& jc = m.calibration().joints[static_cast<std::size_t>(j)];
      ASSERT_GE(q(j), jc.q_min);
      ASSERT_LE(q(j), jc.q_max);
      ASSERT_LE(std::abs(dq(j)), jc.dq_max);
      ASSERT_LE(std::abs(tau(j)), jc.tau_max);
      ASSERT_NEAR((qa(j) - q(j)) / h, dq(j), 1e-4);
      ASSERT_NEAR((dqa(j) - dq(j)) / h, ddq(j), 1e-3);
    }
  }
  // The log and its motor log: same times, the motor log marked.
  ASSERT_EQ(s.logs.size(), 2u);
  EXPECT_EQ(s.logs[1].meta.name, "excitation_motor");
  EXPECT_EQ(s.logs[1].meta.extra.at(kLogKindKey), kLogKindMotor);
  EXPECT_TRUE((s.logs[0].t().array() == s.logs[1].t().array()).all());
  EXPECT_EQ(s.logs[0].labels.size(), 1u);
  EXPECT_EQ(s.base_rank, 43);  // 7 revolute joints, vertical first axis (the regressor's rank)
}

// Both logs say which model produced them when it is not the embedded Panda (sim::kModelMetaKey
// from the calibration's source), and neither does for the Panda.
TEST(Excitation, BothLogsRecordANonDefaultModel) {
  const model::RobotModel panda = model::RobotModel::panda();
  model::Calibration c = panda.calibration();
  c.joints[2].stiffness *= 0.9;
  c.source = "excitation test: joint 3 at 0.9 K";
  const model::RobotModel other = panda.with_calibration(c, "test");
  ExcitationOptions o = quick(4);
  o.taps = 0;
  const ExcitationSummary s = identification::DesignExcitation(o, other);
  ASSERT_EQ(s.logs.size(), 2u);
  for (const auto& l : s.logs) {
    ASSERT_TRUE(l.meta.extra.count("sim_model")) << l.meta.name;
    EXPECT_EQ(l.meta.extra.at("sim_model"), "excitation test: joint 3 at 0.9 K") << l.meta.name;
  }
  const ExcitationSummary d = identification::DesignExcitation(o, panda);
  for (const auto& l : d.logs) EXPECT_EQ(l.meta.extra.count("sim_model"), 0u) << l.meta.name;
}

TEST(Excitation, DesignLowersTheConditionNumber) {
  const model::RobotModel m = model::RobotModel::panda();
  ExcitationOptions one = quick(5);
  one.candidates = 1;
  one.refinements = 0;
  one.taps = 0;
  ExcitationOptions many = one;
  many.candidates = 12;
  many.refinements = 40;
  EXPECT_LT(identification::DesignExcitation(many, m).condition_number, identification::DesignExcitation(one, m).condition_number);
}

TEST(Excitation, SameSeedSameLogs) {
  const model::RobotModel m = model::RobotModel::panda();
  ExcitationOptions o = quick(9);
  o.duration_s = 5.0;
  o.ramp_s = 1.0;
  const ExcitationSummary a = identification::DesignExcitation(o, m), b = identification::DesignExcitation(o, m);
  EXPECT_TRUE((a.logs[0].tau_J().array() == b.logs[0].tau_J().array()).all());
  EXPECT_TRUE((a.logs[1].tau_J().array() == b.logs[1].tau_J().array()).all());
  o.seed = 10;
  const ExcitationSummary c = identification::DesignExcitation(o, m);
  EXPECT_FALSE((a.logs[0].q().array() == c.logs[0].q().array()).all());
}

}  // namespace
}  // namespace dteach::identification
