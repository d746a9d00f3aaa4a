// Closed-loop tests: arm + cascade controller + momentum observer + recorder, each outcome
// checked against an independent computation stated with the test.
#include "dteach/sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <new>
#include <unistd.h>
#include <numbers>
#include <thread>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/kdl_workspace.hpp"

#include "../common/alloc_counter.hpp"
#include "panda_fixture.hpp"

namespace dteach::sim {
namespace {

constexpr double kPi = std::numbers::pi;
using controller::Mode;

using fixture::home;
using fixture::panda;

ClosedLoopOptions noiseless() {
  ClosedLoopOptions o;
  o.arm.noise_scale = 0.0;
  return o;
}

/// A force F(t) along a fixed world direction: trapezoid (ramp up, hold, ramp down) or step.
class Trapezoid final : public ForceLaw {
 public:
  Trapezoid(double t0, double ramp, double hold, Eigen::Vector3d f) : t0_(t0), r_(ramp), h_(hold), f_(f) {}
  Eigen::Vector3d force(double t, const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept override {
    const double s = t - t0_;
    if (s <= 0.0 || s >= 2 * r_ + h_) return Eigen::Vector3d::Zero();
    if (r_ > 0.0 && s < r_) return f_ * (s / r_);
    if (r_ > 0.0 && s > r_ + h_) return f_ * ((2 * r_ + h_ - s) / r_);
    return f_;
  }

 private:
  double t0_, r_, h_;
  Eigen::Vector3d f_;
};

class HalfSine final : public ForceLaw {
 public:
  HalfSine(double t0, double duration, Eigen::Vector3d peak) : t0_(t0), T_(duration), f_(peak) {}
  Eigen::Vector3d force(double t, const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept override {
    if (t < t0_ || t > t0_ + T_) return Eigen::Vector3d::Zero();
    return f_ * std::sin(kPi * (t - t0_) / T_);
  }

 private:
  double t0_, T_;
  Eigen::Vector3d f_;
};

/// A hand: spring-damper to an anchor moving on a circle (state-dependent contact).
class CircleHand final : public ForceLaw {
 public:
  CircleHand(Eigen::Vector3d centre, double radius, double hz) : c_(centre), r_(radius), w_(2 * kPi * hz) {}
  Eigen::Vector3d force(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v) const noexcept override {
    const Eigen::Vector3d a = c_ + r_ * Eigen::Vector3d(std::cos(w_ * t), std::sin(w_ * t), 0.0);
    const Eigen::Vector3d va = r_ * w_ * Eigen::Vector3d(-std::sin(w_ * t), std::cos(w_ * t), 0.0);
    return 200.0 * (a - x) + 15.0 * (va - v);
  }

 private:
  Eigen::Vector3d c_;
  double r_, w_;
};

JointVector random_pose(Rng& r, const model::RobotModel& m) {
  JointVector q(m.dof());
  for (int j = 0; j < m.dof(); ++j) {
    const auto& c = m.calibration().joints[static_cast<std::size_t>(j)];
    const double margin = 0.25 * (c.q_max - c.q_min);
    q[j] = r.uniform(c.q_min + margin, c.q_max - margin);
  }
  return q;
}

// ------------------------------------------------------------------ options

// What a log records about its model: nothing for the embedded Panda (also when rebuilt with
// its own calibration), the calibration's source on one line otherwise.
TEST(ModelProvenance, EmptyForThePandaElseTheSourceOnOneLine) {
  const model::RobotModel panda = model::RobotModel::panda();
  EXPECT_EQ(model_provenance(panda), "");
  EXPECT_EQ(model_provenance(panda.with_calibration(panda.calibration())), "");
  model::Calibration c = panda.calibration();
  c.joints[1].stiffness *= 1.1;
  c.source = "bench\nrun 2\r\n";
  EXPECT_EQ(model_provenance(panda.with_calibration(c)), "bench run 2  ");
  c.source.clear();
  EXPECT_EQ(model_provenance(panda.with_calibration(c)),
            "calibration of robot '" + c.robot + "' without a source");
}

// Dataset workers ask this of their own clones at once. The embedded Panda it compares with is
// one shared object, whose chain's Segment::pose() caches in mutable members: it must be read
// only once, at its (thread-safe) initialisation. Four threads, each with its own clone of the
// Panda and of a changed model, must all get the single-thread answers (with the shared chain
// read by pose() from every thread, a torn cached frame made the Panda look changed).
TEST(ModelProvenance, SameAnswerFromManyThreadsAtOnce) {
  const model::RobotModel panda = model::RobotModel::panda();
  model::Calibration c = panda.calibration();
  c.joints[2].damping *= 1.2;
  c.source = "changed";
  const model::RobotModel changed = panda.with_calibration(c);
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&] {
      const model::RobotModel mine = panda.clone();
      const model::RobotModel other = changed.clone();
      for (int i = 0; i < 300; ++i) {
        if (!model_provenance(mine).empty()) ++wrong;
        if (model_provenance(other) != "changed") ++wrong;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(ClosedLoopOptions, ValidateNamesFieldValueAndConstraint) {
  ClosedLoopOptions o;
  EXPECT_NO_THROW(o.validate(7));
  EXPECT_EQ(o.log_decimation(), 10);
  o.log_rate_hz = 300.0;
  try {
    o.validate(7);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("closed-loop option log_rate_hz = 300"), std::string::npos)
        << e.what();
  }
  o = {};
  o.substeps = 0;
  EXPECT_THROW(o.validate(7), ConfigError);
  o = {};
  o.observer.method = estimator::Method::static_model;  // the static estimate is an option
  EXPECT_NO_THROW(o.validate(7));
  o.observer.inertia_scale = 0.0;
  EXPECT_THROW(o.validate(7), ConfigError);
  o = {};
  o.arm.dt = -1;
  EXPECT_THROW(o.validate(7), ConfigError);
  EXPECT_EQ(behavior_state(Mode::position), log::BehaviorState::locked);
  EXPECT_EQ(behavior_state(Mode::force_free), log::BehaviorState::force_free);
  EXPECT_EQ(behavior_state(Mode::compliant), log::BehaviorState::compliant);
  EXPECT_EQ(behavior_state(Mode::emergency_stop), log::BehaviorState::emergency_stop);
}

// ------------------------------------------------------------------ gravity compensation

TEST(ClosedLoop, GravityCompensationHoldsRandomPoses) {
  // Four random poses (seeded), 10 s each. Position mode with the calibrated sensor noise: the
  // drift (mean of q over the last second minus q0) must stay below 1e-4 rad on every joint;
  // the noise itself only jitters q by ~1e-5 rad. Force-free mode (Kp = Kd = 0: only gravity and
  // friction compensation hold the arm) with a noiseless sensor: max |q - q0| < 1e-4 rad.
  Rng rng = Rng::stream(42, 0, 0);
  for (int pose = 0; pose < 4; ++pose) {
    const JointVector q0 = random_pose(rng, panda());
    {
      ClosedLoop cl(panda(), ClosedLoopOptions{});
      cl.reset(q0);
      JointVector mean = JointVector::Zero(7);
      double jitter = 0.0;
      for (int i = 0; i < 10000; ++i) {
        cl.step();
        jitter = std::max(jitter, (cl.arm().q() - q0).cwiseAbs().maxCoeff());
        if (i >= 9000) mean += cl.arm().q() / 1000.0;
      }
      const double drift = (mean - q0).cwiseAbs().maxCoeff();
      std::printf("pose %d position mode: drift %.2e rad, max |q - q0| %.2e rad\n", pose, drift, jitter);
      EXPECT_LT(drift, 1e-4) << "pose " << pose;
    }
    {
      ClosedLoop cl(panda(), noiseless());
      cl.reset(q0);
      cl.set_mode(Mode::force_free);
      double worst = 0.0;
      for (int i = 0; i < 10000; ++i) {
        cl.step();
        worst = std::max(worst, (cl.arm().q() - q0).cwiseAbs().maxCoeff());
      }
      std::printf("pose %d force-free: max |q - q0| %.2e rad\n", pose, worst);
      EXPECT_LT(worst, 1e-4) << "pose " << pose;
      EXPECT_EQ(cl.applied_mode(), Mode::force_free);
    }
  }
}

// ------------------------------------------------------------------ locked-arm ring

/// Linearized closed loop about a rest pose q0 in position or compliant mode, discretized
/// exactly with the controller's zero-order hold h: x = (dq, dtheta, ddq, ddtheta) deviations,
///   link   M x'' = -G dq + K (dtheta - dq) + D (ddtheta - ddq) + J^T F
///   motor  B dtheta'' = tau_m - K (dtheta - dq) - D (ddtheta - ddq)
///   tau_m = (1 + k_t) (G dq - Kp dq - Kd ddq) - k_t tau_J - k_v ddtheta   (sampled, held)
/// (docs/controller.md's laws with g linearized as g0 + G dq, G = dg/dq by central differences;
/// the friction compensation cancels the friction to first order).
struct Linearized {
  Eigen::MatrixXd Ad;  ///< x_{k+1} = Ad x_k
  Eigen::MatrixXd Mi;  ///< M(q0)^-1
  JointVector K, D;
};

Linearized linearize(const JointVector& q0, const controller::Params& cp, Mode mode, double h) {
  const model::RobotModel& m = panda();
  const int n = m.dof(), N = 4 * n;
  model::Workspace ws(m);
  Eigen::MatrixXd M, G(n, n);
  ws.mass_matrix(q0, M);
  for (int j = 0; j < n; ++j) {
    JointVector a = q0, b = q0, ga, gb;
    a[j] += 1e-6;
    b[j] -= 1e-6;
    ws.gravity(a, ga);
    ws.gravity(b, gb);
    G.col(j) = (ga - gb) / 2e-6;
  }
  JointVector K(n), B(n), D(n);
  for (int j = 0; j < n; ++j) {
    const auto& c = m.calibration().joints[static_cast<std::size_t>(j)];
    K[j] = c.stiffness, B[j] = c.motor_inertia, D[j] = c.damping;
  }
  const JointVector kp = mode == Mode::position ? cp.kp_position : cp.kp_compliant;
  const Eigen::MatrixXd Mi = M.inverse();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N), Bu = Eigen::MatrixXd::Zero(N, n),
                  F = Eigen::MatrixXd::Zero(n, N);
  A.block(0, 2 * n, n, n).setIdentity();
  A.block(n, 3 * n, n, n).setIdentity();
  const Eigen::MatrixXd Kd = K.asDiagonal(), Dd = D.asDiagonal(), Bi = B.cwiseInverse().asDiagonal();
  A.block(2 * n, 0, n, n) = Mi * (-G - Kd);
  A.block(2 * n, n, n, n) = Mi * Kd;
  A.block(2 * n, 2 * n, n, n) = -Mi * Dd;
  A.block(2 * n, 3 * n, n, n) = Mi * Dd;
  A.block(3 * n, 0, n, n) = Bi * Kd;
  A.block(3 * n, n, n, n) = -Bi * Kd;
  A.block(3 * n, 2 * n, n, n) = Bi * Dd;
  A.block(3 * n, 3 * n, n, n) = -Bi * Dd;
  Bu.block(3 * n, 0, n, n) = Bi;
  for (int j = 0; j < n; ++j) {
    const double kt = cp.k_torque[j];
    F.block(j, 0, 1, n) = (1 + kt) * G.row(j);
    F(j, j) += -(1 + kt) * kp[j] + kt * K[j];
    F(j, n + j) -= kt * K[j];
    F(j, 2 * n + j) += -(1 + kt) * cp.kd[j] + kt * D[j];
    F(j, 3 * n + j) += -kt * D[j] - cp.k_velocity[j];
  }
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(N + n, N + n);
  E.topLeftCorner(N, N) = A * h;
  E.topRightCorner(N, n) = Bu * h;
  const Eigen::MatrixXd X = E.exp();
  return {X.topLeftCorner(N, N) + X.topRightCorner(N, n) * F, Mi, K, D};
}

double spectral_radius(const Eigen::MatrixXd& a) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(a, false).eigenvalues().cwiseAbs().maxCoeff();
}

TEST(ClosedLoop, ControllerGainsAreStableAtRandomPoses) {
  // The gains the simulator runs with (calibration/panda-sim.yaml) must give a spectral radius
  // < 1 for the linearized sampled loop at 100 random poses inside the joint limits (5 % margin),
  // in position and compliant mode. The shipped controller calibration is reported for
  // comparison (docs/simulator.md explains the difference).
  Rng rng = Rng::stream(7, 1, 2);
  double worst = 0.0, worst_shipped = 0.0;
  int unstable_shipped = 0;
  const controller::Params shipped = controller::panda_params();
  for (int i = 0; i < 100; ++i) {
    JointVector q(7);
    for (int j = 0; j < 7; ++j) {
      const auto& c = panda().calibration().joints[static_cast<std::size_t>(j)];
      const double margin = 0.05 * (c.q_max - c.q_min);
      q[j] = rng.uniform(c.q_min + margin, c.q_max - margin);
    }
    for (Mode mode : {Mode::position, Mode::compliant}) {
      worst = std::max(worst, spectral_radius(linearize(q, panda_sim_controller_params(), mode, 1e-3).Ad));
      const double r = spectral_radius(linearize(q, shipped, mode, 1e-3).Ad);
      worst_shipped = std::max(worst_shipped, r);
      unstable_shipped += r > 1.0;
    }
  }
  std::printf("sampled closed loop, 100 poses x 2 modes: simulator gains worst rho %.5f; "
              "calibration/panda-controller.yaml worst rho %.5f, %d unstable\n",
              worst, worst_shipped, unstable_shipped);
  EXPECT_LT(worst, 1.0);
}

/// The frequency [Hz] of the mode dominating tau_J of `joint` after a half-sine tap of duration
/// T through generalized force p = J^T dir in position mode, and the ratio of the two largest
/// modal amplitudes: modal decomposition Ad = V diag(z) V^-1 of the linearized loop, the tap as
/// its impulse into the link velocities, each mode weighted by the half-sine's spectrum.
std::pair<double, double> dominant_closed_loop_mode(const JointVector& q0, const Eigen::VectorXd& p,
                                                    double T, int joint, double h) {
  const int n = 7, N = 4 * n;
  const Linearized lin = linearize(q0, panda_sim_controller_params(), Mode::position, h);
  Eigen::EigenSolver<Eigen::MatrixXd> es(lin.Ad);
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::MatrixXcd Vi = V.inverse();
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(N);
  x0.segment(2 * n, n) = lin.Mi * p * (2 * T / kPi);  // impulse: the half-sine's area per unit peak
  Eigen::RowVectorXd C = Eigen::RowVectorXd::Zero(N);  // tau_J of `joint`
  C(joint) = -lin.K[joint], C(n + joint) = lin.K[joint], C(2 * n + joint) = -lin.D[joint],
  C(3 * n + joint) = lin.D[joint];
  const Eigen::VectorXcd modal = Vi * x0.cast<std::complex<double>>();
  std::vector<std::pair<double, double>> amp;
  for (int k = 0; k < N; ++k) {
    const std::complex<double> z = es.eigenvalues()[k];
    const double f = std::arg(z) / (2 * kPi * h);
    if (f < 5.0) continue;  // slow / real modes, and each conjugate pair once
    const double w = 2 * kPi * f;
    const double shape = kPi * kPi * std::abs(std::cos(w * T / 2)) / std::abs(kPi * kPi - w * w * T * T);
    amp.emplace_back(std::abs((C.cast<std::complex<double>>() * V.col(k))(0) * modal[k]) * shape, f);
  }
  std::sort(amp.rbegin(), amp.rend());
  return {amp[0].second, amp[0].first / amp[1].first};
}

TEST(ClosedLoop, TapOnLockedArmRingsAtTheClosedLoopModalFrequency) {
  // Position mode at home, noiseless, a 20 ms 30 N half-sine. The spectral peak of the simulated
  // tau_J must be within 10 % of the dominant mode of the independent linearized, ZOH-discretized
  // closed loop above.
  // The tap (link 2-4, one of six directions) and the joint whose predicted response is most
  // clearly dominated by one mode are chosen by the prediction alone, before simulating.
  const JointVector q0 = home();
  const Eigen::Vector3d point(0.0, 0.0, 0.0);
  const double F0 = 30.0, T = 0.02, t0 = 0.5;
  model::Workspace ws(panda());
  int link = -1, joint = -1;
  double f_pred = 0.0, dominance = 0.0;
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  const Eigen::Vector3d dirs[] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {0, 1, 1}, {1, 0, 1}};
  for (int l = 1; l <= 3; ++l) {
    Eigen::MatrixXd J;
    ws.jacobian(q0, l, point, J);
    for (const Eigen::Vector3d& d : dirs) {
      const Eigen::VectorXd p = J.topRows<3>().transpose() * d.normalized();
      for (int j = 0; j <= l; ++j) {
        const auto [f, dom] = dominant_closed_loop_mode(q0, p, T, j, 1e-3);
        if (dom > dominance) dominance = dom, f_pred = f, link = l, joint = j, dir = d.normalized();
      }
    }
  }
  ASSERT_GT(dominance, 2.0) << "the prediction needs one dominant mode";

  ClosedLoop cl(panda(), noiseless());
  cl.reset(q0);
  HalfSine tap(t0, T, F0 * dir);
  const Contact c{link, point, Eigen::Vector3d::Zero(), &tap};
  cl.set_contacts({&c, 1});
  std::vector<double> sig;
  while (cl.time() < t0 + T + 0.5) {
    cl.step();
    if (cl.time() > t0 + T + 0.005) sig.push_back(cl.arm().tau_J()[joint]);
  }
  const auto N = static_cast<double>(sig.size());
  double mean = 0.0;
  for (double x : sig) mean += x / N;
  double f_peak = 0.0, best = 0.0;
  for (double f = 5.0; f <= 300.0; f += 0.1) {
    std::complex<double> acc = 0.0;
    for (std::size_t i = 0; i < sig.size(); ++i) {
      const auto x = static_cast<double>(i);
      acc += (0.5 - 0.5 * std::cos(2 * kPi * x / (N - 1))) * (sig[i] - mean) *
             std::polar(1.0, -2 * kPi * f * x * 1e-3);
    }
    if (std::abs(acc) > best) best = std::abs(acc), f_peak = f;
  }
  std::printf("locked tap on link %d, tau_J of joint %d: closed-loop modal %.2f Hz (dominance %.1f), "
              "simulated %.2f Hz\n", link + 1, joint + 1, f_pred, dominance, f_peak);
  EXPECT_NEAR(f_peak, f_pred, 0.1 * f_pred);
}

// ------------------------------------------------------------------ compliance (Fig. 14, 3-4)

TEST(ClosedLoop, CompliantModeYieldsInProportionToAPushAndReturns) {
  // Compliant mode at home: a 6.3 N push on link 4 (0.2 s ramps, held 4 s). The controller is a
  // spring Kp_c (q_eq - q) with gravity compensated, so at rest Kp_c (q - q_eq) = J(q)^T F
  // exactly (checked to 2 %); to first order dq = J(q_eq)^T F / Kp_c joint by joint (diagonal
  // Kp_c), checked to 5 % of the largest displacement (the J(q) change is first order in dq:
  // 3 % at this 0.017 rad push, 6 % at twice it). After the release the arm must come back.
  ClosedLoop cl(panda(), ClosedLoopOptions{});
  const JointVector q0 = home();
  cl.reset(q0);
  cl.set_mode(Mode::compliant);
  for (int i = 0; i < 200; ++i) cl.step();
  const JointVector q_eq = cl.arm().q();
  const int link = 3;
  const Eigen::Vector3d point(0.0, 0.0, 0.0), F(0.0, 6.0, -2.0);
  const double t_push = cl.time();
  Trapezoid push(t_push, 0.2, 4.0, F);
  const Contact c{link, point, Eigen::Vector3d::Zero(), &push};
  cl.set_contacts({&c, 1});
  model::Workspace ws(panda());
  Eigen::MatrixXd J;
  ws.jacobian(q_eq, link, point, J);
  const JointVector kp = cl.controller().params().kp_compliant;
  const JointVector dq_lin = (J.topRows<3>().transpose() * F).cwiseQuotient(kp);
  JointVector q_settle;
  while (cl.time() < t_push + 4.2) {
    cl.step();
    if (std::abs(cl.time() - (t_push + 3.2)) < 5e-4) q_settle = cl.arm().q();  // 3 s after the ramp
  }
  const JointVector q_f = cl.arm().q();
  ws.jacobian(q_f, link, point, J);
  const JointVector tau_f = J.topRows<3>().transpose() * F;
  const JointVector spring = kp.cwiseProduct(q_f - q_eq);
  const double scale = dq_lin.cwiseAbs().maxCoeff();
  std::printf("compliant: max |dq| %.4f rad (linear prediction %.4f), equilibrium residual %.2e Nm "
              "of %.2f Nm, linear error %.1f %%\n",
              (q_f - q_eq).cwiseAbs().maxCoeff(), scale, (spring - tau_f).norm(), tau_f.norm(),
              100.0 * ((q_f - q_eq) - dq_lin).cwiseAbs().maxCoeff() / scale);
  EXPECT_GT(scale, 0.015);
  EXPECT_LT((spring - tau_f).norm(), 0.02 * tau_f.norm());
  EXPECT_LT(((q_f - q_eq) - dq_lin).cwiseAbs().maxCoeff(), 0.05 * scale);
  EXPECT_LT((q_settle - q_f).cwiseAbs().maxCoeff(), 0.03 * scale) << "not settled within 3 s";
  // Released (the ramp down ends at t_push + 4.4): back within 2 % of the excursion in 3 s.
  while (cl.time() < t_push + 4.4 + 3.0) cl.step();
  EXPECT_LT((cl.arm().q() - q_eq).cwiseAbs().maxCoeff(), 0.02 * scale);
  EXPECT_EQ(cl.applied_mode(), Mode::compliant);
}

// ------------------------------------------------------------------ emergency stop

TEST(ClosedLoop, EmergencyStopWithinTheTorqueLimitBound) {
  // Joint 1 tracks 1 rad/s at home, then e-stop. Bound, derived for joint 1 (vertical axis):
  // g_1 = 0 and M does not depend on q_1, so the joint's total momentum p_1 = (M dq)_1 +
  // B_1 dtheta_1 obeys dp_1/dt = tau_m1 - tau_f1 (no Coriolis term: (C^T dq)_1 =
  // 1/2 dq^T dM/dq_1 dq = 0). The e-stop applies -tau_max,1 against the motor velocity (friction
  // helps), so the motor and the link's mean motion stop within t_brake = |p_1(0)| / tau_max,1.
  // What is left is the link ringing on its elastic joint against the braked motor: energy
  // <= the initial link kinetic energy, so its speed amplitude is <= ||dq(0)||, decaying at least
  // at the transmission's rate sigma = D_1 / (2 M_11) (motor held). Hence
  //   t_stop <= t_brake + ln(||dq(0)|| / eps) / sigma,  eps = estop_speed.
  ClosedLoop cl(panda(), ClosedLoopOptions{});
  const JointVector q0 = home();
  cl.reset(q0);
  JointVector qs = q0, dqs = JointVector::Zero(7);
  const double w0 = 1.0;
  while (cl.time() < 1.5) {
    const double t = cl.time();
    dqs[0] = w0 * std::min(t / 0.5, 1.0);
    qs[0] = q0[0] + w0 * (t < 0.5 ? t * t : t - 0.25);
    cl.set_setpoint(qs, dqs);
    cl.step();
  }
  Eigen::MatrixXd M;
  model::Workspace(panda()).mass_matrix(cl.arm().q(), M);
  const double p1 = (M * cl.arm().dq())[0] + cl.arm().motor_inertia()[0] * cl.arm().dtheta()[0];
  const double v0 = cl.arm().dq().norm();
  const auto& cp = cl.controller().params();
  const double t_brake = std::abs(p1) / cp.tau_max[0];
  const double sigma = cl.arm().damping()[0] / (2.0 * M(0, 0));
  const double bound = t_brake + std::log(v0 / cp.estop_speed) / sigma;
  cl.set_mode(Mode::emergency_stop);
  const double t0 = cl.time();
  double t_stop = -1.0;
  while (cl.time() < t0 + 2.0 * bound) {
    cl.step();
    if (cl.applied_mode() == Mode::compliant) {
      t_stop = cl.time() - t0;
      break;
    }
  }
  std::printf("e-stop from %.2f rad/s: p_1 = %.3f Nm s, t_brake = %.4f s, bound %.3f s, t_stop = %.3f s\n",
              v0, p1, t_brake, bound, t_stop);
  ASSERT_GT(t_stop, 0.0) << "no hand-over to compliant";
  EXPECT_LE(t_stop, bound);
  EXPECT_GT(t_stop, t_brake);  // it cannot beat the torque limit
  EXPECT_LT(cl.arm().dq().norm(), cp.estop_speed);
  // Afterwards: compliant about where it stopped, and it stays there.
  const JointVector q_stop = cl.arm().q();
  for (int i = 0; i < 1000; ++i) cl.step();
  EXPECT_LT((cl.arm().q() - q_stop).cwiseAbs().maxCoeff(), 2e-3);
}

// ------------------------------------------------------------------ observer in the loop

/// First-order lag r' = K (u - r) applied sample by sample, as the observer's definition says
/// its estimate relates to the true contact torque.
TEST(ClosedLoop, MomentumObserverTracksTheContactTorque) {
  // (1) Locked arm, a step force (1 ms ramp) on link 6 at t0: r(t) = (1 - exp(-K (t - t0)))
  //     J^T F, K = 50 1/s, within 3 % of |J^T F| (1 ms timing, noise).
  // (2) Force-free arm guided by a hand moving on a circle (state-dependent force, the arm
  //     moving at ~0.3 m/s): the estimate equals the true torque through the same lag within
  //     3 % of its peak.
  {
    ClosedLoop cl(panda(), ClosedLoopOptions{});
    cl.reset(home());
    const double t0 = 0.3;
    Trapezoid step(t0, 1e-3, 10.0, Eigen::Vector3d(4.0, -8.0, 5.0));
    const Contact c{5, Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Vector3d::Zero(), &step};
    cl.set_contacts({&c, 1});
    JointVector truth(7);
    for (double t_check : {0.02, 0.05, 0.2}) {
      while (cl.time() < t0 + t_check - 1e-9) cl.step();
      cl.arm().contact_torque(cl.time(), truth);
      cl.step();  // the estimate at this time
      const double expect = 1.0 - std::exp(-50.0 * t_check);
      const double err = (cl.tau_ext() - expect * truth).norm() / truth.norm();
      std::printf("observer step response at +%.2f s: relative error %.3f\n", t_check, err);
      EXPECT_LT(err, 0.03) << t_check;
    }
  }
  {
    ClosedLoop cl(panda(), ClosedLoopOptions{});
    cl.reset(home());
    cl.set_mode(Mode::force_free);
    const Eigen::Vector3d point(0.0, 0.0, 0.1);
    cl.step();
    const Eigen::Vector3d x0 = cl.arm().point_position(6, point);
    CircleHand hand(x0 - Eigen::Vector3d(0.05, 0.0, 0.0), 0.05, 0.5);
    const Contact c{6, point, Eigen::Vector3d::Zero(), &hand};
    cl.set_contacts({&c, 1});
    JointVector truth(7), lag = JointVector::Zero(7);
    double worst = 0.0, peak = 0.0, speed = 0.0;
    const double a = std::exp(-50.0 * 1e-3);
    for (int i = 0; i < 3000; ++i) {
      cl.arm().contact_torque(cl.time(), truth);
      cl.step();
      if (i > 0) lag = a * lag + (1.0 - a) * truth;
      if (i > 500) {
        worst = std::max(worst, (cl.tau_ext() - lag).norm());
        peak = std::max(peak, truth.norm());
        speed = std::max(speed, cl.arm().point_velocity(6, point).norm());
      }
    }
    std::printf("observer while guided: |r - lag(truth)| max %.3f Nm of peak %.2f Nm, hand speed %.2f m/s\n",
                worst, peak, speed);
    EXPECT_GT(speed, 0.1);
    EXPECT_LT(worst, 0.03 * peak);
  }
}

TEST(ClosedLoop, SharedTermsObserverMatchesTheStandaloneObserver) {
  // The in-loop observer reuses the arm's midpoint M and C dq + g (docs/simulator.md, "Shared
  // dynamics"). The independent reference is libs/estimator's MomentumObserver, which evaluates
  // M(q_n) and C^T dq exactly (central difference of M along dq) at every sample, run on the same
  // sensed (t, q, dq, tau_J). Force-free arm guided by the circling hand (0.2 m/s), then a 40 N
  // tap on the locked arm (ringing at ~50 Hz): both are quadratures of the same integral, so
  // they differ by the O(h^2) quadrature error only.
  ClosedLoop cl(panda(), noiseless());
  cl.reset(home());
  estimator::MomentumObserver ref(panda(), default_observer_options());
  cl.set_mode(Mode::force_free);
  const Eigen::Vector3d point(0.0, 0.0, 0.1);
  cl.step();
  const Eigen::Vector3d x0 = cl.arm().point_position(6, point);
  CircleHand hand(x0 - Eigen::Vector3d(0.05, 0.0, 0.0), 0.05, 0.5);
  HalfSine tap(2.5, 0.03, Eigen::Vector3d(0.0, 40.0, 0.0));
  const Contact c{6, point, Eigen::Vector3d::Zero(), &hand};
  const Contact ct{4, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap};
  cl.set_contacts({&c, 1});
  double worst_guided = 0.0, worst_tap = 0.0, peak = 0.0;
  bool started = false;
  for (int i = 0; i < 3500; ++i) {
    if (i == 2000) {
      cl.set_mode(Mode::position);
      cl.set_contacts({&ct, 1});
    }
    const double t = cl.time();
    const JointVector q = cl.arm().q_measured(), dq = cl.arm().dq_measured();
    const JointVector tau = cl.arm().tau_J_measured();
    cl.step();
    const JointVector r = ref.step({.t = t, .q = q, .dq = dq, .tau_J = tau});
    if (!started) {
      started = true;
      continue;
    }
    const double d = (cl.tau_ext() - r).cwiseAbs().maxCoeff();
    peak = std::max(peak, r.cwiseAbs().maxCoeff());
    if (i < 2000 && i > 200) worst_guided = std::max(worst_guided, d);
    if (i >= 2000) worst_tap = std::max(worst_tap, d);
  }
  std::printf("shared-terms observer vs standalone: max %.2e Nm guided, %.2e Nm tap (peak %.2f Nm)\n",
              worst_guided, worst_tap, peak);
  EXPECT_GT(peak, 2.0);
  EXPECT_LT(worst_guided, 1e-4);
  EXPECT_LT(worst_tap, 1e-3);
}

TEST(ClosedLoop, StaticEstimateAndInertiaMismatchShowTheRinging) {
  // A 40 N, 20 ms tap on link 4 of the locked arm. After the pulse the contact torque is 0, so
  // whatever the estimate shows then is the estimator's: the exact observer stays near 0 (first-
  // order decay of the pulse's own response), the static estimate g - tau_J shows the joints'
  // ringing in full (the inertial torque M ddq it ignores), and an observer whose M is 0.7 x the
  // true one shows 30 % of it: r -> tau_ext + (s - 1) M ddq.
  auto ring = [](const estimator::Options& est) {
    ClosedLoopOptions o = noiseless();
    o.observer = est;
    ClosedLoop cl(panda(), o);
    cl.reset(home());
    HalfSine tap(0.2, 0.02, Eigen::Vector3d(0.0, 40.0, 0.0));
    const Contact c{3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap};
    cl.set_contacts({&c, 1});
    // Oscillation after the pulse, 10..110 ms after it: the largest second difference
    // |r_k - 2 r_k-1 + r_k-2| of any joint. The exact observer's first-order decay r0 e^(-K t)
    // has (K h)^2 r0 = 0.0025 r0; a ringing of amplitude A at ~50 Hz has (2 pi 50 h)^2 A = 0.1 A.
    JointVector r1 = JointVector::Zero(7), r2 = JointVector::Zero(7);
    double worst = 0.0;
    int k = 0;
    while (cl.time() < 0.33) {
      cl.step();
      if (cl.time() > 0.23) {
        if (k++ >= 2) worst = std::max(worst, (cl.tau_ext() - 2.0 * r1 + r2).cwiseAbs().maxCoeff());
        r2 = r1;
        r1 = cl.tau_ext();
      }
    }
    return worst;
  };
  estimator::Options exact = default_observer_options();
  estimator::Options scaled = exact;
  scaled.inertia_scale = 0.7;
  estimator::Options stat = exact;
  stat.method = estimator::Method::static_model;
  estimator::Options fast = scaled;
  fast.gain = JointVector::Constant(7, 200.0);
  const double r_exact = ring(exact), r_scaled = ring(scaled), r_fast = ring(fast);
  const double r_static = ring(stat);
  std::printf("ringing after a tap (max second difference): exact %.4f, inertia x0.7 %.4f "
              "(K = 200: %.4f), static %.4f Nm\n", r_exact, r_scaled, r_fast, r_static);
  EXPECT_GT(r_static, 0.1);
  // The scaled observer passes (1 - s) = 30 % of the inertial torque through its first-order
  // lag, |1 / (1 + i w / K)| at w = 2 pi 50 Hz: 0.16 for K = 50, 0.54 for K = 200, i.e. 4.6 % and
  // 16 % of the static estimate's ringing.
  EXPECT_GT(r_scaled, 2.0 * r_exact);
  EXPECT_GT(r_scaled, 0.025 * r_static);
  EXPECT_LT(r_scaled, 0.08 * r_static);
  EXPECT_GT(r_fast, 0.1 * r_static);
  EXPECT_LT(r_fast, 0.25 * r_static);
}

// ------------------------------------------------------------------ log and determinism

log::JointLog scripted_run(std::uint64_t seed, double log_rate = 100.0) {
  ClosedLoopOptions o;
  o.arm.seed = seed;
  o.log_rate_hz = log_rate;
  ClosedLoop cl(panda(), o);
  cl.reset(home());
  HalfSine tap(0.5, 0.03, Eigen::Vector3d(0.0, 25.0, 0.0));
  const Contact c{3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap};
  cl.set_contacts({&c, 1});
  cl.start_log(2.0);
  while (cl.time() < 2.0 - 1e-9) {
    if (std::abs(cl.time() - 1.0) < 5e-4) cl.set_mode(Mode::force_free);
    cl.step();
  }
  cl.step();  // the sample at t = 2.0
  log::Metadata meta;
  meta.name = "run";
  meta.robot = "panda";
  meta.nominal_rate_hz = log_rate;
  meta.source = "closed_loop_test seed " + std::to_string(seed);
  return cl.finish_log(meta, {{log::LabelKind::single_tap, 0.5, 0.8, 2}});
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ClosedLoop, LogSamplesTheSimulationAndIsByteReproducible) {
  const log::JointLog a = scripted_run(3), b = scripted_run(3), c = scripted_run(4);
  ASSERT_EQ(a.size(), 201);
  EXPECT_NO_THROW(log::validate(a, {}, {}));
  for (log::Index i = 0; i < a.size(); ++i) EXPECT_DOUBLE_EQ(a.t()[i], 0.01 * static_cast<double>(i));
  EXPECT_EQ(a.samples.state[0], static_cast<int>(log::BehaviorState::locked));
  EXPECT_EQ(a.samples.state[150], static_cast<int>(log::BehaviorState::force_free));
  // Sampling, not a coarser run: the 1 kHz log's every 10th row is the 100 Hz log.
  const log::JointLog fine = scripted_run(3, 1000.0);
  ASSERT_EQ(fine.size(), 2001);
  for (log::Index i = 0; i < a.size(); ++i) {
    for (log::Channel ch : log::kAllChannels) {
      EXPECT_EQ(a.samples[ch].row(i), fine.samples[ch].row(10 * i)) << i;
    }
  }
  // The tap shows in tau_ext_true (J^T F at the sample) and, lagged, in the estimate.
  EXPECT_GT(a.samples[log::Channel::tau_ext_true].cwiseAbs().maxCoeff(), 2.0);
  EXPECT_GT(a.tau_ext().cwiseAbs().maxCoeff(), 1.0);
  const auto dir = std::filesystem::temp_directory_path() / ("dteach_cl_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  log::write_hdf5(dir / "a.h5", std::span(&a, 1));
  log::write_hdf5(dir / "b.h5", std::span(&b, 1));
  log::write_hdf5(dir / "c.h5", std::span(&c, 1));
  EXPECT_EQ(file_bytes(dir / "a.h5"), file_bytes(dir / "b.h5"));
  EXPECT_NE(file_bytes(dir / "a.h5"), file_bytes(dir / "c.h5"));
  std::filesystem::remove_all(dir);
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(ClosedLoop, StepDoesNotAllocate) {
  ClosedLoop cl(panda(), ClosedLoopOptions{});
  cl.reset(home());
  HalfSine tap(0.0, 0.05, Eigen::Vector3d(0, 10, 0));
  const Contact c{3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap};
  cl.set_contacts({&c, 1});
  cl.start_log(1.0);
  cl.step();
  const long allocs_before = test::allocations();
  for (int i = 0; i < 300; ++i) {
    if (i == 100) cl.set_mode(Mode::compliant);
    if (i == 200) cl.set_mode(Mode::emergency_stop);
    cl.step();
  }
  EXPECT_EQ(test::allocations() - allocs_before, 0);
}
#endif

}  // namespace
}  // namespace dteach::sim
