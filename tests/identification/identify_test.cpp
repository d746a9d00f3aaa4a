// End-to-end identification on simulated, noisy logs of the Panda model with motor-side friction
// (the simulator is the truth), and the bad-input paths.
#include "dteach/identification/identify.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <thread>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/identification/excitation.hpp"

namespace dteach::identification {
namespace {

// The default Panda with its friction moved behind the torque sensor (friction link_share 0):
// these tests identify friction and motor inertia from the motor side, which sees all of it. The
// link-side case (the default share 1) on a link-only log: identify_real_test.cpp.
model::RobotModel motor_side_panda() {
  const model::RobotModel p = model::RobotModel::panda();
  model::Calibration c = p.calibration();
  for (auto& j : c.joints) j.friction_link_share = 0.0;
  return p.with_calibration(c);
}

struct Data {
  model::RobotModel truth = motor_side_panda();
  std::vector<log::JointLog> train, hold;
  model::Calibration init_cal;
};

// One training excitation (30 s, seed 1, with 6 taps) and one held-out excitation (20 s, seed 2)
// of the default model with its sensor noise, shared by the tests of this binary.
const Data& data() {
  static const Data d = [] {
    Data x;
    ExcitationOptions eo;
    eo.duration_s = 30.0;
    eo.seed = 1;
    x.train = identification::DesignExcitation(eo, x.truth).logs;
    eo.seed = 2;
    eo.duration_s = 20.0;
    eo.taps = 0;
    eo.name = "holdout";
    x.hold = identification::DesignExcitation(eo, x.truth).logs;
    // The perturbed start: masses and inertias each x U(0.7, 1.3), friction x 2, and the
    // motor inertia x 1.3.
    x.init_cal = x.truth.calibration();
    Rng rng = Rng::stream(7, 0, 0);
    for (int i = 0; i < x.truth.dof(); ++i) {
      model::LinkInertial l = x.truth.link_inertial(i);
      l.mass *= rng.uniform(0.7, 1.3);
      l.inertia *= rng.uniform(0.7, 1.3);
      x.init_cal.links.push_back(l);
    }
    for (auto& j : x.init_cal.joints) {
      j.phi1 *= 2.0;
      j.phi2 *= 2.0;
      j.phi3 *= 2.0;
      j.motor_inertia *= 1.3;
      j.stiffness *= 0.7;
      j.damping *= 1.5;
    }
    return x;
  }();
  return d;
}

double overall(const Eigen::VectorXd& v) {
  return std::sqrt(v.squaredNorm() / static_cast<double>(v.size()));
}

TEST(IdentifyOptions, DefaultsAreValidAndViolationsAreNamed) {
  EXPECT_NO_THROW(IdentifyOptions{}.validate());
  IdentifyOptions o;
  o.loss_scale = 0.0;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "identify option loss_scale = 0: must be a finite number > 0 [Nm]");
  }
  o = IdentifyOptions{};
  o.recognizer_a = 1.0;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "identify option recognizer_a = 1: must be a finite number < 1 (<= 0: Table 2's "
                 "0.99)");
  }
  o = IdentifyOptions{};
  o.inertial = o.friction = o.elasticity = false;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "identify option inertial, friction, elasticity: all off, so there is nothing "
                 "to identify");
  }
}

TEST(Identify, RecoversTheSimulatedModelFromAPerturbedStart) {
  const Data& d = data();
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  IdentifyOptions io;
  io.elasticity = true;
  const IdentifySummary s = identification::Identify(io, init, d.train);
  std::printf("%s\n", s.full_report().c_str());
  EXPECT_EQ(s.status, IdentifySummary::Status::converged) << s.full_report();
  EXPECT_EQ(s.base_rank, 43);
  EXPECT_LT(s.condition_number, 50.0);
  const model::RobotModel ident = d.truth.with_calibration(s.calibration);

  // Held-out torques: the identified model's prediction error within 1 % of the true model's
  // (overall RMS; each joint within 2 %), and far below the initial model's.
  const EvaluationReport rt = evaluate(io, d.truth, d.hold);
  const EvaluationReport ri = evaluate(io, init, d.hold);
  const EvaluationReport rd = evaluate(io, ident, d.hold);
  std::printf("held-out tau_J RMS [Nm]: true %.5f, initial %.5f, identified %.5f\n",
              overall(rt.tau_rms), overall(ri.tau_rms), overall(rd.tau_rms));
  std::printf("held-out tau_ext RMS [Nm]: true %.5f, initial %.5f, identified %.5f\n",
              overall(rt.tau_ext_rms), overall(ri.tau_ext_rms), overall(rd.tau_ext_rms));
  EXPECT_LT(overall(rd.tau_rms), 1.01 * overall(rt.tau_rms));
  EXPECT_LT(overall(rd.motor_rms), 1.01 * overall(rt.motor_rms));
  for (int j = 0; j < d.truth.dof(); ++j) {
    EXPECT_LT(rd.tau_rms(j), 1.02 * rt.tau_rms(j)) << "joint " << j + 1;
    EXPECT_LT(rd.tau_ext_rms(j), 1.05 * rt.tau_ext_rms(j) + 1e-4) << "joint " << j + 1;
  }
  EXPECT_GT(overall(ri.tau_ext_rms), 10.0 * overall(rd.tau_ext_rms));

  // Friction (motor side, the simulator's), motor inertia and elasticity against the truth.
  for (int j = 0; j < d.truth.dof(); ++j) {
    const auto& t = d.truth.calibration().joints[static_cast<std::size_t>(j)];
    const auto& e = s.calibration.joints[static_cast<std::size_t>(j)];
    EXPECT_NEAR(e.phi1, t.phi1, 0.05 * t.phi1) << t.name;
    EXPECT_NEAR(e.phi2, t.phi2, 0.05 * t.phi2) << t.name;
    // phi3 shifts the curve by a few 0.01 rad/s (joint 7: 0.0036): within 5 % or 1e-3 rad/s.
    EXPECT_NEAR(e.phi3, t.phi3, std::max(0.05 * std::abs(t.phi3), 1e-3)) << t.name;
    EXPECT_NEAR(e.motor_inertia, t.motor_inertia, 0.05 * t.motor_inertia) << t.name;
    EXPECT_NEAR(e.stiffness, t.stiffness, 0.05 * t.stiffness) << t.name;
    EXPECT_NEAR(e.damping, t.damping, 0.15 * t.damping) << t.name;
  }
  // The recognizer's default a = 0.99 exceeds the ringing ratio of this closed loop.
  EXPECT_TRUE(s.a_safe);
  int measured = 0;
  for (const auto& e : s.elasticity) {
    if (std::isfinite(e.attenuation)) {
      ++measured;
      EXPECT_GT(e.attenuation, 0.0);
      EXPECT_LT(e.attenuation, 0.99);
    }
  }
  EXPECT_GE(measured, 3);

  // Deterministic: the same inputs give the same calibration, bit for bit.
  const IdentifySummary again = identification::Identify(io, init, d.train);
  EXPECT_EQ(model::to_yaml(again.calibration), model::to_yaml(s.calibration));
}

// Progress counts Ceres solves. With the Huber loss the motor side runs 4 IRLS passes for each
// of the 7 moving joints, then the elasticity one solve per joint: 4 x 7 + 7 = 35 units, reported
// as (0, 35) first and then once per solve, on the calling thread. Reporting changes nothing.
TEST(Identify, ProgressCountsTheSolvesOnTheCallingThread) {
  const Data& d = data();
  IdentifyOptions io;
  io.inertial = false;
  io.elasticity = true;
  io.loss = RobustLoss::huber;
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  std::vector<std::pair<std::int64_t, std::int64_t>> calls;
  bool same_thread = true;
  const std::thread::id caller = std::this_thread::get_id();
  const IdentifySummary s =
      identification::Identify(io, init, d.train, [&](std::int64_t done, std::int64_t total) {
        calls.emplace_back(done, total);
        same_thread = same_thread && std::this_thread::get_id() == caller;
      });
  ASSERT_EQ(calls.size(), 36u);
  EXPECT_EQ(calls.front(), std::make_pair(std::int64_t{0}, std::int64_t{35}));
  EXPECT_EQ(calls.back(), std::make_pair(std::int64_t{35}, std::int64_t{35}));
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].second, 35) << "call " << i;
    EXPECT_LE(calls[i].first, calls[i].second) << "call " << i;
    if (i > 0) {
      EXPECT_GE(calls[i].first, calls[i - 1].first) << "call " << i;
    }
  }
  EXPECT_TRUE(same_thread);
  EXPECT_EQ(model::to_yaml(identification::Identify(io, init, d.train).calibration),
            model::to_yaml(s.calibration));
}

TEST(Identify, StaticLogIsRefused) {
  const Data& d = data();
  log::JointLog still = d.train[0];
  for (Eigen::Index r = 0; r < still.size(); ++r) {
    still.samples[log::Channel::q].row(r) = still.q().row(0);
    still.samples[log::Channel::dq].row(r).setZero();
  }
  still.labels.clear();
  IdentifyOptions io;
  io.friction_side = FrictionSide::link;
  try {
    (void)identification::Identify(io, d.truth, std::span<const log::JointLog>(&still, 1));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no joint moves in the logs"), std::string::npos)
        << e.what();
  }
}

TEST(Identify, JointThatNeverMovesIsNamedAndKeptAndNanRowsAreDropped) {
  const Data& d = data();
  std::vector<log::JointLog> logs = d.train;
  // Joint 7 frozen (link and motor side), and 3 NaN rows in the middle of the link log.
  for (auto& l : logs) {
    for (Eigen::Index r = 0; r < l.size(); ++r) {
      l.samples[log::Channel::q](r, 6) = 0.3;
      l.samples[log::Channel::dq](r, 6) = 0.0;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index r = 10000; r < 10003; ++r) logs[0].samples[log::Channel::tau_J](r, 2) = nan;
  IdentifyOptions io;
  io.inertial = false;
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  const IdentifySummary s = identification::Identify(io, init, logs);
  bool named = false, nan_named = false;
  for (const auto& w : s.warnings) {
    named = named || w.find("joint 7 'panda_joint7' never moves") != std::string::npos;
    nan_named = nan_named ||
                w.find("log 'excitation': 3 row(s) with NaN/Inf dropped (first at row 10000)") !=
                    std::string::npos;
  }
  EXPECT_TRUE(named);
  EXPECT_TRUE(nan_named);
  EXPECT_EQ(s.calibration.joints[6].phi1, d.init_cal.joints[6].phi1);
  const auto& t = d.truth.calibration().joints[2];
  EXPECT_NEAR(s.calibration.joints[2].phi1, t.phi1, 0.05 * t.phi1);
}

TEST(Identify, ElasticityWithoutMotorLogIsRefused) {
  const Data& d = data();
  IdentifyOptions io;
  io.elasticity = true;
  try {
    (void)identification::Identify(io, d.truth, std::span<const log::JointLog>(&d.train[0], 1));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("log 'excitation': no motor log 'excitation_motor'"),
              std::string::npos)
        << e.what();
  }
}

// A log with jittery timestamps (steps of 0.7 to 9 ms, as a real 1 kHz arm's) is resampled to a
// uniform grid: the link-side identification still predicts the held-out torques nearly as well.
TEST(Identify, JitteryTimestampsAreResampled) {
  const Data& d = data();
  const log::JointLog& src = d.train[0];
  log::JointLog j = src;
  Rng rng = Rng::stream(11, 0, 0);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index r = 0; r < src.size();) {
    keep.push_back(r);
    r += rng.uniform() < 0.9 ? 1 : 1 + static_cast<Eigen::Index>(rng.below(8));
  }
  j.samples.resize(j.layout, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    // The timestamp itself jitters by +-0.3 ms around the true sampling instant.
    j.samples.t(r) =
        src.t()(keep[i]) + (i > 0 && i + 1 < keep.size() ? rng.uniform(-3e-4, 3e-4) : 0.0);
    for (auto c : {log::Channel::q, log::Channel::dq, log::Channel::tau_J})
      j.samples[c].row(r) = src.samples[c].row(keep[i]);
    j.samples[log::Channel::tau_ext].row(r) = src.samples[log::Channel::tau_ext].row(keep[i]);
    j.samples[log::Channel::tau_ext_true].row(r) =
        src.samples[log::Channel::tau_ext_true].row(keep[i]);
    j.samples.state(r) = src.samples.state(keep[i]);
  }
  IdentifyOptions io;
  io.friction = false;
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  const IdentifySummary s = identification::Identify(io, init, std::span<const log::JointLog>(&j, 1));
  const EvaluationReport rt = evaluate(io, d.truth, d.hold);
  const EvaluationReport rd = evaluate(io, d.truth.with_calibration(s.calibration), d.hold);
  for (const auto& w : s.warnings) std::printf("warning: %s\n", w.c_str());
  std::printf("jittery: held-out tau_J RMS true %.5f identified %.5f\n", overall(rt.tau_rms),
              overall(rd.tau_rms));
  EXPECT_LT(overall(rd.tau_rms), 1.1 * overall(rt.tau_rms));
}

// The unconstrained base-parameter fit reaches at most the physical fit's training residual (it
// is the minimum of the same cost without the consistency constraint). On these logs, with the
// dependent parameters held at the perturbed start, it gives some links an inconsistent inertia,
// which are named, and the calibration keeps the initial links.
TEST(Identify, BaseParameterizationIsTheUnconstrainedOptimum) {
  const Data& d = data();
  IdentifyOptions base;
  base.friction = false;
  base.inertial_mode = InertialMode::base;
  IdentifyOptions phys = base;
  phys.inertial_mode = InertialMode::physical;
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  const IdentifySummary sb = identification::Identify(base, init, d.train);
  const IdentifySummary sp = identification::Identify(phys, init, d.train);
  EXPECT_EQ(sb.base_rank, 43);
  EXPECT_LE(overall(sb.tau_rms_final), overall(sp.tau_rms_final) * (1.0 + 1e-9));
  EXPECT_EQ(sb.parameters.size(), 70u);
  bool named = false;
  for (const auto& w : sb.warnings)
    named = named || w.find("not physically consistent for panda_link") != std::string::npos;
  EXPECT_TRUE(named);
  if (named) {
    ASSERT_EQ(sb.calibration.links.size(), d.init_cal.links.size());
    for (std::size_t i = 0; i < d.init_cal.links.size(); ++i)
      EXPECT_EQ(sb.calibration.links[i].mass, d.init_cal.links[i].mass);
  }
}

// Sensor glitches (+2 Nm on every joint in one sample out of 100) bias the least-squares fit; the
// Huber loss (IRLS on the filtered residuals) down-weights them.
TEST(Identify, RobustLossResistsGlitches) {
  const Data& d = data();
  std::vector<log::JointLog> logs = d.train;
  for (Eigen::Index r = 0; r < logs[0].size(); r += 100)
    logs[0].samples[log::Channel::tau_J].row(r).array() += 2.0;
  IdentifyOptions plain;
  plain.friction = false;
  IdentifyOptions robust = plain;
  robust.loss = RobustLoss::huber;
  robust.loss_scale = 0.01;
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  const EvaluationReport rp =
      evaluate(plain, d.truth.with_calibration(identification::Identify(plain, init, logs).calibration), d.hold);
  const EvaluationReport rr = evaluate(
      robust, d.truth.with_calibration(identification::Identify(robust, init, logs).calibration), d.hold);
  const EvaluationReport rt = evaluate(plain, d.truth, d.hold);
  std::printf("glitches: held-out tau_J RMS true %.5f, least squares %.5f, Huber %.5f\n",
              overall(rt.tau_rms), overall(rp.tau_rms), overall(rr.tau_rms));
  EXPECT_LT(overall(rr.tau_rms), overall(rp.tau_rms));
}

}  // namespace
}  // namespace dteach::identification
