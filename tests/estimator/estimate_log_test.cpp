// The estimator that Options::method selects (Estimator), estimate_log / estimate_logs over logs
// and their motor companions, and the options' validation. References: the static estimate and
// the MomentumObserver themselves (tests/estimator/estimator_test.cpp holds those to KDL), and
// KDL's gravity (model::Workspace) for the exact static case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "../common/alloc_counter.hpp"
#include "dteach/core/error.hpp"
#include "dteach/estimator/estimator.hpp"
#include "fixtures.hpp"

namespace dteach::estimator {
namespace {

using namespace testing;

// ---------------------------------------------------------------- the selected method

// Samples of the synthetic motion with random dt in [0.2, 3] ms across the contact step.
std::vector<Sample> motion(unsigned seed) {
  model::Workspace ws(panda());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dt(0.2e-3, 3e-3);
  std::vector<Sample> out;
  for (double t = 0.0; t < 0.8; t += dt(rng)) out.push_back(make_sample(ws, Trajectory{}, t));
  return out;
}

TEST(Estimator, MomentumIsTheMomentumObserver) {
  // Options::method = momentum (the default) runs a MomentumObserver with the same parameters:
  // the same arithmetic, so the same bits, sample by sample.
  Options o;
  o.gain = vec({20, 30, 40, 50, 60, 70, 80});
  o.inertia_scale = 1.2;
  Estimator est(panda(), o);
  MomentumObserver ref(panda(), o);
  EXPECT_EQ(est.method(), Method::momentum);
  EXPECT_EQ(est.estimate(), JointVector::Zero(7));
  double largest = 0.0;
  for (const Sample& s : motion(4)) {
    const JointVector expected = ref.step(s);
    ASSERT_EQ(est.step(s), expected) << "t = " << s.t;
    EXPECT_EQ(est.estimate(), expected);
    largest = std::max(largest, expected.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 4.0);  // the 5 Nm contact step was seen
  // reset() is the observer's: the next sample is t = 0 again (estimate 0).
  est.reset();
  EXPECT_EQ(est.estimate(), JointVector::Zero(7));
  EXPECT_EQ(est.step(motion(4).back()), JointVector::Zero(7));
}

TEST(Estimator, StaticIsTheStaticEstimateOfEachSample) {
  // Options::method = static_model: each sample's g(q) + tau_f(dq) - tau_J (static_estimate on
  // its own RecursiveDynamics), with and without friction; the observer parameters do not enter.
  for (bool friction : {true, false}) {
    Options o;
    o.method = Method::static_model;
    o.friction = friction;
    o.gain = JointVector::Constant(7, 5.0);
    o.inertia_scale = 2.0;
    Estimator est(panda(), o);
    EXPECT_EQ(est.method(), Method::static_model);
    EXPECT_EQ(est.estimate(), JointVector::Zero(7));
    model::RecursiveDynamics rd(panda());
    JointVector expected;
    for (const Sample& s : motion(6)) {
      static_estimate(rd, panda(), s, expected, friction);
      ASSERT_EQ(est.step(s), expected) << "t = " << s.t;
    }
    // No state: reset keeps the last estimate, and a sample gives its own estimate again.
    est.reset();
    EXPECT_EQ(est.estimate(), expected);
    const Sample first = motion(6).front();
    static_estimate(rd, panda(), first, expected, friction);
    EXPECT_EQ(est.step(first), expected);
  }
  // The two methods differ on this motion (M ddq + C dq are tens of Nm): the field matters.
  Options stat;
  stat.method = Method::static_model;
  Estimator s(panda(), stat), m(panda(), Options{});
  double worst = 0.0;
  for (const Sample& x : motion(6)) worst = std::max(worst, (s.step(x) - m.step(x)).norm());
  EXPECT_GT(worst, 1.0);
}

TEST(Estimator, RefusesAnUnknownMethod) {
  Options o;
  o.method = static_cast<Method>(7);
  try {
    Estimator e(panda(), o);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "estimator option method = 7: must be static or momentum");
  }
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(Estimator, StepDoesNotAllocate) {
  const std::vector<Sample> samples = motion(8);
  Options stat;
  stat.method = Method::static_model;
  Estimator s(panda(), stat), m(panda(), Options{});
  long before = test::allocations();
  JointVector probe = JointVector::Random(64);  // the counter must see Eigen's allocations
  ASSERT_GT(test::allocations() - before, 0) << probe.sum();
  double sum = 0.0;
  before = test::allocations();
  for (const Sample& x : samples) sum += s.step(x).sum() + m.step(x).sum();
  EXPECT_EQ(test::allocations() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}
#endif

// ---------------------------------------------------------------- logs

TEST(EstimateLog, MomentumFillsTauExtLikeTheObserver) {
  log::JointLog lg = synthetic_log(700, 1e-3);
  estimate_log(panda(), {}, lg);
  ASSERT_TRUE(lg.layout.has_channel(log::Channel::tau_ext));
  ASSERT_EQ(lg.tau_ext().rows(), 700);
  ASSERT_EQ(lg.tau_ext().cols(), 7);
  EXPECT_NO_THROW(log::validate(lg, {}, {}));
  // 0.2 s = 10/K after the step: settled on the contact torque.
  const JointVector last = lg.tau_ext().row(699).transpose();
  EXPECT_LT((last - kContact).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_EQ(lg.meta.extra.at("tau_ext_estimator"),
            "momentum K=[50,50,50,50,50,50,50] 1/s, friction, model panda");
}

TEST(EstimateLog, StaticMethodIsExactAtRestButNotInMotion) {
  log::JointLog lg = synthetic_log(700, 1e-3);
  Options o;
  o.method = Method::static_model;
  estimate_log(panda(), o, lg);
  // In motion the static model misses M ddq + C dq (here tens of Nm): the estimate is far off.
  const JointVector last = lg.tau_ext().row(699).transpose();
  EXPECT_GT((last - kContact).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EQ(lg.meta.extra.at("tau_ext_estimator"), "static, friction, model panda");
  // At rest it is exact: one sample with dq = ddq = 0.
  model::Workspace ws(panda());
  JointVector g;
  ws.gravity(kPose, g);
  log::JointLog still = synthetic_log(1, 1e-3);
  still.samples[log::Channel::q].row(0) = kPose.transpose();
  still.samples[log::Channel::dq].row(0).setZero();
  still.samples[log::Channel::tau_J].row(0) = (g - kContact).transpose();
  estimate_log(panda(), o, still);
  EXPECT_LT((still.tau_ext().row(0).transpose() - kContact).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(EstimateLog, RefusesLogsWithoutTauJOrOfAnotherDof) {
  log::JointLog lg = synthetic_log(5, 1e-3);
  lg.layout.set_channel(log::Channel::tau_J, false);
  lg.layout.set_channel(log::Channel::tau_ext, true);
  lg.samples[log::Channel::tau_ext] = lg.samples[log::Channel::tau_J];
  lg.samples[log::Channel::tau_J].resize(0, 7);
  try {
    estimate_log(panda(), {}, lg);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "log 'synthetic': has no tau_J channel; estimating tau_ext needs measured joint "
                 "torques");
  }
  log::JointLog six;
  six.meta.name = "six";
  six.layout.dof = 6;
  six.meta.dof = 6;
  six.layout.set_channel(log::Channel::tau_J, true);
  six.samples.resize(six.layout, 3);
  try {
    estimate_log(panda(), {}, six);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "log 'six': has 6 joints but the robot model has 7");
  }
}

// ---------------------------------------------------------------- motor companion logs

// A motor log as `dteach synth excitation` writes it beside its link log (docs/identification.md).
log::JointLog motor_log_of(const log::JointLog& link) {
  log::JointLog motor = link;
  motor.meta.name = link.meta.name + "_motor";
  motor.meta.extra["dteach_log_kind"] = "motor";
  motor.samples[log::Channel::q] *= 100.0;  // theta through a gear: nothing like the link's q
  return motor;
}

TEST(MotorLogs, TheTagDecidesNotTheName) {
  log::JointLog a = synthetic_log(3, 1e-3);
  a.meta.name = "a";
  const log::JointLog a_motor = motor_log_of(a);
  log::JointLog b_motor = motor_log_of(a);  // named so, but not tagged as a motor log
  b_motor.meta.extra.erase("dteach_log_kind");
  log::JointLog d = motor_log_of(a);  // tagged, without the suffix
  d.meta.name = "d";
  log::JointLog wrong = motor_log_of(a);  // tagged with another kind
  wrong.meta.extra["dteach_log_kind"] = "link";
  EXPECT_TRUE(log::is_motor_log(a_motor.meta));
  EXPECT_TRUE(log::is_motor_log(d.meta));
  EXPECT_FALSE(log::is_motor_log(a.meta));
  EXPECT_FALSE(log::is_motor_log(b_motor.meta));
  EXPECT_FALSE(log::is_motor_log(wrong.meta));
  EXPECT_EQ(log::motor_log_name("a"), a_motor.meta.name);
}

TEST(EstimateLogs, CopiesMotorLogsUnchangedAndEstimatesTheRest) {
  log::JointLog link = synthetic_log(700, 1e-3);
  const log::JointLog motor = motor_log_of(link);
  log::JointLog lone = motor_log_of(link);  // tagged, its link log not in this input: still motor
  lone.meta.name = "other_motor";
  std::vector<log::JointLog> logs{motor, link, lone};
  const LogsSummary s = estimate_logs(panda(), {}, logs);
  // The companion is bit for bit what it was: no tau_ext, no estimator key.
  EXPECT_EQ(logs[0].meta.extra, motor.meta.extra);
  EXPECT_FALSE(logs[0].layout.has_channel(log::Channel::tau_ext));
  EXPECT_EQ(logs[0].q(), motor.q());
  EXPECT_EQ(logs[0].tau_J(), motor.tau_J());
  // The link log is estimated as estimate_log does on its own.
  log::JointLog alone = link;
  estimate_log(panda(), {}, alone);
  EXPECT_EQ(logs[1].tau_ext(), alone.tau_ext());
  EXPECT_FALSE(logs[2].layout.has_channel(log::Channel::tau_ext));
  EXPECT_EQ(logs[2].q(), lone.q());
  EXPECT_EQ(s.estimated, std::vector<std::string>{"synthetic"});
  EXPECT_EQ(s.copied, (std::vector<std::string>{"synthetic_motor", "other_motor"}));
  EXPECT_EQ(s.samples, 700);
  EXPECT_EQ(s.brief_report(),
            "1 log(s), 700 samples, tau_ext by momentum K=[50,50,50,50,50,50,50] 1/s, friction, "
            "model panda; 2 motor log(s) copied unchanged (synthetic_motor, other_motor)");
  std::vector<log::JointLog> plain{link};
  EXPECT_EQ(estimate_logs(panda(), {}, plain).brief_report(),
            "1 log(s), 700 samples, tau_ext by momentum K=[50,50,50,50,50,50,50] 1/s, friction, "
            "model panda");
}

// ---------------------------------------------------------------- options

std::string config_error(const Options& o, int dof) {
  try {
    o.validate(dof);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(Options, ValidationNamesFieldJointValueAndRule) {
  Options o;
  EXPECT_EQ(config_error(o, 7), "<valid>");
  EXPECT_EQ(o.gains(7), JointVector::Constant(7, 50.0));
  o.gain = JointVector::Constant(6, 10.0);
  EXPECT_EQ(config_error(o, 7),
            "estimator option gain: has 6 entries but the robot has 7 joints (give one per "
            "joint, or none for 50 1/s)");
  o.gain = vec({10, 20, 0, 40, 50, 60, 70});
  EXPECT_EQ(config_error(o, 7), "estimator option gain[3] = 0: must be a finite number > 0 [1/s]");
  o.gain[2] = std::nan("");
  EXPECT_EQ(config_error(o, 7),
            "estimator option gain[3] = nan: must be a finite number > 0 [1/s]");
  o.gain[2] = -1.0;
  EXPECT_THROW(MomentumObserver(panda(), o), ConfigError);
  o.gain[2] = 30.0;
  EXPECT_EQ(config_error(o, 7), "<valid>");
  EXPECT_EQ(o.gains(7), o.gain);
  EXPECT_EQ(config_error(Options{}, 0), "estimator dof = 0: must be in [1, 16]");
  EXPECT_EQ(to_string(Method::static_model), "static");
  EXPECT_EQ(to_string(Method::momentum), "momentum");
}

TEST(Options, ObserverOptionsAreCheckedWithTheSameRules) {
  // The observers take the momentum parameters alone (ObserverOptions, which Options extends
  // with the method): the same checks and messages, every constructor refusing.
  ObserverOptions o;
  o.inertia_scale = 0.0;
  try {
    o.validate(7);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "estimator option inertia_scale = 0: must be a finite number > 0 [-]");
  }
  EXPECT_THROW(MomentumObserver(panda(), o), ConfigError);
  EXPECT_THROW(MidpointMomentumObserver(panda(), o), ConfigError);
  Options full;
  full.inertia_scale = 0.0;
  EXPECT_EQ(config_error(full, 7),
            "estimator option inertia_scale = 0: must be a finite number > 0 [-]");
  EXPECT_THROW(Estimator(panda(), full), ConfigError);
  o.inertia_scale = 1.0;
  EXPECT_NO_THROW(o.validate(7));
  EXPECT_THROW(o.validate(0), ConfigError);
}

}  // namespace
}  // namespace dteach::estimator
