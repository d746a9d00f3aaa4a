// Identification on a real-style log: a 20 s, 1 kHz, link-only excitation of the default Panda
// (friction on the link side, in tau_J), with jittery timestamps, extra torque noise and
// quantized encoders and torques, as a real arm's logger records it (docs/identification.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "dteach/core/random.hpp"
#include "dteach/identification/excitation.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/regressor.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {
namespace {

struct Real {
  model::RobotModel truth = model::RobotModel::panda();
  log::JointLog log;
  std::vector<log::JointLog> hold;
  model::Calibration init_cal;
};

const log::JointLog& link_log(const std::vector<log::JointLog>& logs) {
  for (const log::JointLog& l : logs) {
    if (!log::is_motor_log(l.meta)) return l;
  }
  throw std::runtime_error("no link log");
}

const Real& real() {
  static const Real d = [] {
    Real x;
    ExcitationOptions eo;
    eo.duration_s = 20.0;
    eo.seed = 3;
    eo.taps = 0;
    // The motor log is dropped: a real arm's recorder has the link side only.
    x.log = link_log(DesignExcitation(eo, x.truth).logs);
    Rng rng = Rng::stream(13, 0, 0);
    const double enc = 2.0 * 3.141592653589793 / 524288.0;  // 19-bit link encoder [rad]
    for (Eigen::Index r = 0; r < x.log.size(); ++r) {
      // The logger's clock: +-0.3 ms around the true 1 kHz instant (the first row stays).
      if (r > 0) x.log.samples.t(r) += rng.uniform(-3e-4, 3e-4);
      for (int j = 0; j < x.truth.dof(); ++j) {
        double& q = x.log.samples[log::Channel::q](r, j);
        q = enc * std::round(q / enc);
        double& tau = x.log.samples[log::Channel::tau_J](r, j);
        tau = 1e-3 * std::round((tau + 0.02 * rng.normal()) / 1e-3);  // + noise, 1 mNm steps
      }
    }
    eo.seed = 4;
    eo.name = "holdout";
    x.hold = DesignExcitation(eo, x.truth).logs;
    // Perturbed start: every mass and inertia x U(0.7, 1.3); the friction as the truth's.
    x.init_cal = x.truth.calibration();
    Rng p = Rng::stream(7, 0, 0);
    for (int i = 0; i < x.truth.dof(); ++i) {
      model::LinkInertial l = x.truth.link_inertial(i);
      l.mass *= p.uniform(0.7, 1.3);
      l.inertia *= p.uniform(0.7, 1.3);
      x.init_cal.links.push_back(l);
    }
    return x;
  }();
  return d;
}

double overall(const Eigen::VectorXd& v) {
  return std::sqrt(v.squaredNorm() / static_cast<double>(v.size()));
}

// Ceres converges (no iteration-limit stop), every parameter the logs cannot see keeps its
// initial value exactly, and the held-out prediction is as good as the true model's.
TEST(IdentifyReal, ConvergesAndHoldsTheUnidentifiableParameters) {
  const Real& d = real();
  ASSERT_GT(d.log.size(), 20000);
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  for (bool friction : {false, true}) {
    IdentifyOptions io;
    io.friction = friction;  // with it: the link-side sigmoid, phi1 .. phi3 (no motor log)
    const IdentifySummary s = Identify(io, init, std::span<const log::JointLog>(&d.log, 1));
    std::printf("%s\n", s.brief_report().c_str());
    std::printf("inertial: %d iterations, %s\n", s.inertial_iterations,
                s.inertial_termination.c_str());
    EXPECT_EQ(s.status, IdentifySummary::Status::converged) << s.full_report();
    EXPECT_LT(s.inertial_iterations, 50);
    EXPECT_EQ(s.friction_side, FrictionSide::link);
    EXPECT_EQ(s.base_rank, friction ? 50 : 43);  // + one phi1 column per joint
    ASSERT_EQ(s.calibration.links.size(), 7u);
    // Link 1 turns about the vertical: no torque depends on its mass.
    EXPECT_EQ(s.calibration.links[0].mass, d.init_cal.links[0].mass);
    // Every parameter no torque depends on keeps its initial value exactly.
    for (const ParameterEstimate& p : s.parameters) {
      const bool unseen = p.name.rfind("panda_link1.", 0) == 0 ? p.name != "panda_link1.Izz"
                          : p.name == "panda_link2.m" || p.name == "panda_link2.mcz";
      if (unseen) {
        EXPECT_EQ(p.value, p.initial) << p.name;
      }
    }
    EXPECT_EQ(static_cast<int>(s.base_parameters.size()), s.base_rank);
    const EvaluationReport rt = evaluate(io, d.truth, d.hold);
    const EvaluationReport rd = evaluate(io, d.truth.with_calibration(s.calibration), d.hold);
    const EvaluationReport ri = evaluate(io, init, d.hold);
    std::printf("held-out tau_J RMS [Nm]: true %.5f, initial %.5f, identified %.5f\n",
                overall(rt.tau_rms), overall(ri.tau_rms), overall(rd.tau_rms));
    // As good as the truth, with the friction known and with the plant's sigmoid fitted (the
    // link-side fit has the plant's friction model; docs/identification.md).
    EXPECT_LT(overall(rd.tau_rms), 1.05 * overall(rt.tau_rms));
  }
}

// With the friction known (the truth's link-side sigmoid), the identified base parameters are
// the plant's within what the torques can tell apart: each one's error, times the RMS torque a
// unit of it produces on these samples, stays below 5 reported standard deviations' worth or
// 1 mNm, a fifth of the 0.005 Nm of sensor noise left after the 15 Hz filter, so that no base
// parameter's error is visible in the predicted tau_J. (Their standard deviations alone are too
// small: the resampled jittery timestamps and the friction subtracted at the filtered velocity
// add errors that are not white; the worst error in standard deviations is printed.)
TEST(IdentifyReal, BaseParametersMatchThePlant) {
  const Real& d = real();
  const model::RobotModel init = d.truth.with_calibration(d.init_cal);
  IdentifyOptions io;
  io.friction = false;
  const IdentifySummary s = Identify(io, init, std::span<const log::JointLog>(&d.log, 1));
  ASSERT_EQ(s.base_map.cols(), 70);
  const Eigen::VectorXd beta_true = s.base_map * model_params(d.truth);
  const Eigen::VectorXd beta_init = s.base_map * model_params(init);
  double worst = 0.0, worst_sd = 0.0;
  for (int k = 0; k < s.base_rank; ++k) {
    const BaseParameterEstimate& b = s.base_parameters[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(b.initial, beta_init(k)) << b.combination;
    ASSERT_GT(b.torque_per_unit, 0.0) << b.combination;
    const double tol = 5.0 * b.stddev + 1e-3 / b.torque_per_unit;
    EXPECT_NEAR(b.value, beta_true(k), tol) << b.combination;
    worst = std::max(worst, std::abs(b.value - beta_true(k)) * b.torque_per_unit);
    worst_sd = std::max(worst_sd, std::abs(b.value - beta_true(k)) / b.stddev);
  }
  std::printf("base parameters: worst torque effect of an error %.2e Nm, worst %.1f stddev\n",
              worst, worst_sd);
}

}  // namespace
}  // namespace dteach::identification
