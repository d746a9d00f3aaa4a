// Regressor against KDL's inverse dynamics, and the signal conditioning against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "dteach/sim/signals.hpp"
#include "dteach/identification/filter.hpp"
#include "dteach/identification/regressor.hpp"

namespace dteach::identification {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Y(q, dq, ddq) pi must equal KDL's recursive Newton-Euler M ddq + C dq + g (an independent
// implementation) at random states, for the shipped model and for one with overridden links.
void expect_regressor_matches_kdl(const model::RobotModel& m) {
  Regressor reg(m);
  model::Workspace ws(m);
  const Eigen::VectorXd pi = model_params(m);
  Rng rng = Rng::stream(3, 1, 4);
  RowMatrix y(m.dof(), reg.params());
  JointVector q(m.dof()), dq(m.dof()), ddq(m.dof()), tau;
  for (int k = 0; k < 50; ++k) {
    for (int j = 0; j < m.dof(); ++j) {
      q(j) = rng.uniform(-2.5, 2.5);
      dq(j) = rng.uniform(-2.0, 2.0);
      ddq(j) = rng.uniform(-5.0, 5.0);
    }
    reg.compute(q.data(), dq.data(), ddq.data(), y);
    ws.inverse_dynamics(q, dq, ddq, tau);
    const JointVector mine = y * pi;
    for (int j = 0; j < m.dof(); ++j)
      EXPECT_NEAR(mine(j), tau(j), 1e-9) << "joint " << j << " sample " << k;
  }
}

TEST(Regressor, MatchesKdlInverseDynamicsOnThePanda) {
  expect_regressor_matches_kdl(model::RobotModel::panda());
}

TEST(Regressor, MatchesKdlWithOverriddenLinks) {
  const model::RobotModel panda = model::RobotModel::panda();
  model::Calibration c = panda.calibration();
  for (int i = 0; i < panda.dof(); ++i) {
    model::LinkInertial l = panda.link_inertial(i);
    l.mass *= 1.0 + 0.1 * i;
    l.com.x() += 0.01;
    l.inertia *= 1.2;
    c.links.push_back(l);
  }
  expect_regressor_matches_kdl(panda.with_calibration(c));
}

TEST(Regressor, ParamsRoundTrip) {
  const model::LinkInertial l = model::RobotModel::panda().link_inertial(3);
  const model::LinkInertial back = from_params(to_params(l), l.name);
  EXPECT_NEAR(back.mass, l.mass, 1e-15);
  EXPECT_LT((back.com - l.com).norm(), 1e-15);
  EXPECT_LT((back.inertia - l.inertia).norm(), 1e-14);
}

TEST(Filter, DefaultsAreValidAndBadCutoffIsNamed) {
  EXPECT_NO_THROW(FilterOptions{}.validate(1000.0));
  FilterOptions f;
  f.cutoff_hz = 600.0;
  try {
    f.validate(1000.0);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "filter option cutoff_hz = 600: must be < 0.45 x the sample rate 1000 Hz");
  }
}

// Forward-backward 2nd-order Butterworth: |H(f)| = 1 / (1 + (f / fc)^4) (the square of the
// single pass 1 / sqrt(1 + (f / fc)^4)), with zero phase. The bilinear transform's pre-warping
// makes this exact at fc; elsewhere it holds to within the warping (small for f << fs).
TEST(Filter, ZeroPhaseButterworthGainAndPhase) {
  const double fs = 1000.0, fc = 15.0;
  for (const double f : {2.0, 15.0, 30.0}) {
    const int n = 6000;
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x(i) = std::sin(2.0 * std::numbers::pi * f * i / fs);
    Eigen::VectorXd y = x;
    zero_phase_lowpass(y, fs, fc);
    // Steady-state gain and phase from the middle: project on sin and cos.
    double s = 0.0, c = 0.0;
    for (int i = 2000; i < 4000; ++i) {
      s += y(i) * std::sin(2.0 * std::numbers::pi * f * i / fs);
      c += y(i) * std::cos(2.0 * std::numbers::pi * f * i / fs);
    }
    const double gain = 2.0 * std::hypot(s, c) / 2000.0;
    const double phase = std::atan2(c, s);
    const double expected = 1.0 / (1.0 + std::pow(f / fc, 4.0));
    EXPECT_NEAR(gain, expected, 0.01 * expected + 2e-4) << f << " Hz";
    EXPECT_NEAR(phase, 0.0, 1e-6) << f << " Hz";
  }
}

TEST(Filter, KeepsLinesAndDifferencesSines) {
  // A straight line survives the odd-reflection padding (ends included): only the start-up
  // transient of the steady-state initial condition (a constant, not a ramp) is left after the
  // 3 / fc pad, ~1e-7 of the line's span of 4.
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(500, -1.0, 3.0);
  Eigen::VectorXd y = x;
  zero_phase_lowpass(y, 1000.0, 15.0);
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 1e-6);
  // Central difference of sin(w t): cos(w t) w sin(w h) / (w h) (closed form).
  const double h = 1e-3, w = 2.0 * std::numbers::pi * 3.0;
  Eigen::VectorXd s(100), d(100);
  for (int i = 0; i < 100; ++i) s(i) = std::sin(w * i * h);
  central_difference(s, h, d);
  for (int i = 1; i < 99; ++i) EXPECT_NEAR(d(i), std::cos(w * i * h) * std::sin(w * h) / h, 1e-9);
}

TEST(Filter, ZohCellAverageAndInterpolation) {
  // Held values 1 from t = 0, 3 from t = 1, 5 from t = 3; cell [0.5, 1.5] averages (0.5 * 1 +
  // 0.5 * 3) = 2, cell [2, 4] (h = 2, centre 3) averages (1 * 3 + 1 * 5) / 2 = 4 (by hand).
  const std::vector<double> t = {0.0, 1.0, 3.0}, x = {1.0, 3.0, 5.0};
  std::vector<double> out(1);
  zoh_cell_average(t, x, std::vector<double>{1.0}, 1.0, out);
  EXPECT_DOUBLE_EQ(out[0], 2.0);
  zoh_cell_average(t, x, std::vector<double>{3.0}, 2.0, out);
  EXPECT_DOUBLE_EQ(out[0], 4.0);
  interpolate_linear(t, x, std::vector<double>{2.0}, out);
  EXPECT_DOUBLE_EQ(out[0], 4.0);
}

}  // namespace
}  // namespace dteach::identification
