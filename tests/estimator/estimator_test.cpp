// Contact-torque estimation on the built-in Panda model: the static estimate against J^T F, the
// momentum observer against a known contact-torque step on a synthetic trajectory whose joint
// torques come from inverse dynamics, non-uniform sampling, inertia_scale, allocation.
// The estimator evaluates its dynamics with model::RecursiveDynamics; every reference here
// (J, g, M, C dq, inverse dynamics) comes from KDL through model::Workspace, and the observer is
// also held to its own algorithm written out on KDL (KdlObserver).
#include "dteach/estimator/estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include "fixtures.hpp"

// ---- allocation counter: malloc interposed in this test binary (glibc), counting only while
// armed, so step() can be shown not to allocate (Eigen and operator new both go through malloc).
// Off under AddressSanitizer, which owns malloc and free itself.
#include "../common/alloc_counter.hpp"

namespace dteach::estimator {
namespace {

using namespace testing;

// ---------------------------------------------------------------- static estimate

TEST(StaticEstimate, RecoversJacobianTransposeForceAtRest) {
  const auto& m = panda();
  model::Workspace ws(m);  // KDL: the reference J and g
  model::RecursiveDynamics rd(m);
  const int link7 = m.link_index("panda_link7");
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);  // [m] in link 7's frame
  const Eigen::Vector3d F(10.0, -5.0, 20.0);      // [N] applied to the arm at the flange
  Eigen::MatrixXd J;
  ws.jacobian(kPose, link7, flange, J);
  const JointVector jtf = J.topRows<3>().transpose() * F;
  JointVector g;
  ws.gravity(kPose, g);
  // At rest the links balance: g(q) = tau_J + J^T F.
  const JointVector dq = JointVector::Zero(7);
  const JointVector tau_J = g - jtf;
  JointVector est;
  static_estimate(rd, m, {.q = kPose, .dq = dq, .tau_J = tau_J}, est);
  EXPECT_LT((est - jtf).cwiseAbs().maxCoeff(), 1e-9) << est.transpose() << "\n" << jtf.transpose();
  // Hand check of joint 1 (axis = base z through the origin): tau_1 = (p x F)_z = px Fy - py Fx.
  const Eigen::Vector3d p = ws.position(kPose, link7, flange);
  EXPECT_NEAR(est[0], p.x() * F.y() - p.y() * F.x(), 1e-9);
  // A vertical force has no moment about the vertical joint-1 axis.
  const JointVector vertical = J.topRows<3>().transpose() * Eigen::Vector3d(0, 0, 30.0);
  static_estimate(rd, m, {.q = kPose, .dq = dq, .tau_J = g - vertical}, est);
  EXPECT_NEAR(est[0], 0.0, 1e-9);
  EXPECT_GT(std::abs(est[1]), 1.0);  // ... but it does load the shoulder
}

TEST(StaticEstimate, SubtractsFrictionAtTheLinkVelocity) {
  const auto& m = panda();
  model::Workspace ws(m);  // KDL: the reference g
  model::RecursiveDynamics rd(m);
  const JointVector dq = JointVector::Constant(7, 0.05);  // slow: static model still valid
  const JointVector f = friction_at(dq);
  // Gaz et al. joint 1 at 0.05 rad/s: 0.54615 (1/(1+exp(-5.1181*0.089533)) - 1/(1+exp(-5.1181*
  // 0.039533))) = 0.54615 (0.61260 - 0.55041) = 0.03396 Nm: friction is in the model.
  EXPECT_NEAR(f[0], 0.03396, 1e-5);
  JointVector g;
  ws.gravity(kPose, g);
  const JointVector contact = vec({1, -2, 3, -4, 0.5, -0.5, 0.25});
  JointVector est;
  static_estimate(rd, m, {.q = kPose, .dq = dq, .tau_J = g + f - contact}, est);
  EXPECT_LT((est - contact).cwiseAbs().maxCoeff(), 1e-9);
  static_estimate(rd, m, {.q = kPose, .dq = dq, .tau_J = g + f - contact}, est,
                  /*friction=*/false);
  EXPECT_LT((est - (contact - f)).cwiseAbs().maxCoeff(), 1e-9);
}

// ---------------------------------------------------------------- C^T dq

TEST(CoriolisTranspose, MatchesHalfQuadraticFormOfMassMatrixDerivative) {
  // Independent check of the Mdot dq - C dq construction: (C^T dq)_i = 1/2 dq^T (dM/dq_i) dq
  // for Christoffel C, with dM/dq_i here by central differences of KDL's M along each joint axis.
  const auto& m = panda();
  model::Workspace ws(m);
  model::RecursiveDynamics rd(m);
  const JointVector dq = vec({0.8, -1.1, 0.6, 1.3, -0.9, 1.5, -2.0});
  JointVector ct;
  coriolis_transpose_times_dq(rd, kPose, dq, ct);
  Eigen::MatrixXd mp, mm;
  const double h = 1e-5;
  JointVector expected(7);
  for (int i = 0; i < 7; ++i) {
    JointVector q = kPose;
    q[i] += h;
    ws.mass_matrix(q, mp);
    q[i] -= 2 * h;
    ws.mass_matrix(q, mm);
    expected[i] = 0.5 * dq.dot((mp - mm) * dq) / (2 * h);
  }
  EXPECT_LT((ct - expected).cwiseAbs().maxCoeff(), 1e-6) << ct.transpose() << "\n"
                                                         << expected.transpose();
  EXPECT_GT(ct.cwiseAbs().maxCoeff(), 0.5);  // large enough that a wrong term would show
  // Quadratic in dq.
  JointVector ct2;
  coriolis_transpose_times_dq(rd, kPose, 2.0 * dq, ct2);
  EXPECT_LT((ct2 - 4.0 * ct).cwiseAbs().maxCoeff(), 1e-6);
  coriolis_transpose_times_dq(rd, kPose, JointVector::Zero(7), ct2);
  EXPECT_EQ(ct2.cwiseAbs().maxCoeff(), 0.0);
}

TEST(CoriolisTranspose, EqualsTheSameConstructionOnKdlToRoundOff) {
  // The construction of E5 with every number from KDL (JntToMass at q +- e dq, an RNE pass for
  // C dq), as the estimator computed it before it moved to RecursiveDynamics: the same difference
  // quotient, so they differ by the round-off of M amplified by 1/(2e) (e ~ 3e-6 here), at 200
  // random states with joint speeds up to 3 rad/s: measured 8e-10 Nm against values up to 20 Nm.
  const auto& m = panda();
  model::Workspace ws(m);
  model::RecursiveDynamics rd(m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), vel(-3.0, 3.0);
  double worst = 0.0, largest = 0.0;
  for (int k = 0; k < 200; ++k) {
    JointVector q(7), dq(7);
    for (int i = 0; i < 7; ++i) {
      q[i] = pos(rng);
      dq[i] = vel(rng);
    }
    const double e = 1e-5 / dq.cwiseAbs().maxCoeff();  // estimator.cpp's kDiffStep
    Eigen::MatrixXd mp, mm;
    JointVector c;
    ws.mass_matrix(q + e * dq, mp);
    ws.mass_matrix(q - e * dq, mm);
    ws.coriolis(q, dq, c);
    const JointVector expected = (mp * dq - mm * dq) / (2.0 * e) - c;
    JointVector ct;
    coriolis_transpose_times_dq(rd, q, dq, ct);
    worst = std::max(worst, (ct - expected).cwiseAbs().maxCoeff());
    largest = std::max(largest, expected.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 5.0);  // tens of Nm: a missing or doubled term would show
  EXPECT_LT(worst, 1e-8) << "largest " << largest;
}

// ---------------------------------------------------------------- momentum observer


// Runs the observer over the given times; returns the estimate at every sample.
std::vector<JointVector> run(MomentumObserver& obs, const std::vector<double>& times) {
  model::Workspace ws(panda());
  const Trajectory traj;
  std::vector<JointVector> out;
  for (double t : times) {
    const Sample s = make_sample(ws, traj, t);
    out.push_back(obs.step(s));
  }
  return out;
}

size_t index_at(const std::vector<double>& times, double t) {
  return static_cast<size_t>(std::lower_bound(times.begin(), times.end(), t - 1e-12) -
                             times.begin());
}

void expect_first_order_step(const std::vector<double>& times, const std::vector<JointVector>& r,
                             double gain, double pre_step_tol) {
  // Before the step: the contact-free motion (up to 3.6 rad/s, Coriolis terms of several Nm)
  // leaves the estimate at zero, up to the integration error of the sampled model terms.
  for (size_t k = 0; k < times.size() && times[k] < kStepTime; ++k) {
    ASSERT_LT(r[k].cwiseAbs().maxCoeff(), pre_step_tol) << "t = " << times[k];
  }
  // dr/dt = K (tau_c - r): 1 - e^-1 = 0.632 of the step after 1/K, 1 - e^-5 = 0.99326 after 5/K.
  const JointVector r1 = r[index_at(times, kStepTime + 1.0 / gain)];
  const JointVector r5 = r[index_at(times, kStepTime + 5.0 / gain)];
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(r1[i], (1.0 - std::exp(-1.0)) * kContact[i], 0.02 * std::abs(kContact[i]))
        << "joint " << i + 1;
    EXPECT_NEAR(r5[i], (1.0 - std::exp(-5.0)) * kContact[i], 0.02 * std::abs(kContact[i]))
        << "joint " << i + 1;
  }
  // And it settles on the contact torque.
  EXPECT_LT((r.back() - kContact).cwiseAbs().maxCoeff(), 0.02);
}

TEST(MomentumObserver, TracksContactStepAsFirstOrderLagUniform1kHz) {
  std::vector<double> times;
  for (int k = 0; k <= 1000; ++k) times.push_back(k * 1e-3);
  MomentumObserver obs(panda(), {});  // default K = 50 1/s
  const auto r = run(obs, times);
  // At 1 kHz the trapezoid rule on beta = tau_J + C^T dq - g - tau_f is good to ~1e-5 Nm here
  // (measured 3e-5): the model terms are consistent with inverse dynamics to that level.
  expect_first_order_step(times, r, 50.0, 1e-3);
}

TEST(MomentumObserver, PerJointGainsAndNonUniformSampling) {
  // dt uniformly random in [0.2, 3] ms plus a 40 ms gap before the step (K dt = 3.2 there: an
  // explicit-Euler observer would diverge).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> dt(0.2e-3, 3e-3);
  std::vector<double> times{0.0};
  while (times.back() < 1.2) {
    double next = times.back() + dt(rng);
    if (times.back() < 0.3 && next >= 0.3) next = times.back() + 0.040;
    times.push_back(next);
  }
  Options o;
  o.gain = JointVector::Constant(7, 80.0);
  MomentumObserver obs(panda(), o);
  const auto r = run(obs, times);
  // Over the 40 ms gap the trapezoid rule misses ~ gap^2 / 12 * d2(beta)/dt2 ~ 1.3e-4 s^2 *
  // (6 rad/s)^2 * ~10 Nm ~ 0.05 Nm of mean torque, which the observer passes at (1 - e^-3.2):
  // a transient of ~0.03 Nm (measured 0.026), decaying with 1/K. Sampling-limited, not a fault.
  expect_first_order_step(times, r, 80.0, 0.05);
  size_t after_gap = index_at(times, 0.34 + 5.0 / 80.0);
  EXPECT_LT(r[after_gap].cwiseAbs().maxCoeff(), 2e-3);
}

// inertia_scale, checked physically rather than against its own formula: a robot whose inertia
// is s times the model's (every link's mass and inertia x s in a KDL model: M_s = s M,
// C_s = s C) but whose gravity is the model's, so its joint torques are
//   tau_J = ID_s(q, dq, ddq) - g_s(q) + g(q) - tau_ext.
// The observer with inertia_scale = s must recover tau_ext; with scale 1 it must not.
model::RobotModel inertia_scaled(double s) {
  model::Calibration c = panda().calibration();
  c.links.clear();
  for (int i = 0; i < panda().dof(); ++i) {
    model::LinkInertial l = panda().link_inertial(i);
    l.mass *= s;
    l.inertia *= s;
    c.links.push_back(l);
  }
  return panda().with_calibration(c, "inertia x s");
}

TEST(MomentumObserver, InertiaScaleRecoversTheContactOfAScaledRobot) {
  for (double s : {0.7, 1.3}) {
    const model::RobotModel scaled = inertia_scaled(s);
    model::Workspace ws(panda()), ws_scaled(scaled);
    Options o;
    o.inertia_scale = s;
    o.friction = false;
    MomentumObserver obs(panda(), o);
    Options unscaled = o;
    unscaled.inertia_scale = 1.0;
    MomentumObserver wrong(panda(), unscaled);
    const Trajectory traj;
    JointVector q, dq, ddq, id, g, g_scaled;
    double worst = 0.0, worst_wrong = 0.0;
    for (int k = 0; k <= 2000; ++k) {
      const double t = k * 1e-3;
      traj.at(t, q, dq, ddq);
      ws_scaled.inverse_dynamics(q, dq, ddq, id);
      ws_scaled.gravity(q, g_scaled);
      ws.gravity(q, g);
      const JointVector ext = t >= 0.5 ? kContact : JointVector::Zero(7);
      const JointVector tau = id - g_scaled + g - ext;
      const Input in{.t = t, .q = q, .dq = dq, .tau_J = tau};
      const JointVector r = obs.step(in);
      const JointVector r_wrong = wrong.step(in);
      if (t > 0.7) {  // 10 time constants after the step at 0.5 s (K = 50 1/s)
        worst = std::max(worst, (r - ext).cwiseAbs().maxCoeff());
        worst_wrong = std::max(worst_wrong, (r_wrong - ext).cwiseAbs().maxCoeff());
      }
    }
    EXPECT_LT(worst, 0.05) << "s = " << s;  // measured ~2e-4 Nm
    EXPECT_GT(worst_wrong, 1.0) << "s = " << s;  // ~5 Nm: the scale matters
  }
}

TEST(MomentumObserver, ResetAndNonAdvancingTime) {
  std::vector<double> times;
  for (int k = 0; k <= 800; ++k) times.push_back(k * 1e-3);
  MomentumObserver obs(panda(), {});
  auto r = run(obs, times);
  const JointVector settled = r.back();
  EXPECT_LT((settled - kContact).cwiseAbs().maxCoeff(), 0.05);
  // A repeated timestamp keeps the estimate (and re-bases the integration there).
  model::Workspace ws(panda());
  const Sample s = make_sample(ws, Trajectory{}, 0.8);
  EXPECT_EQ(obs.step(s), settled);
  // After reset the next sample is the observer's t = 0: estimate 0, then the lag again.
  obs.reset();
  EXPECT_EQ(obs.estimate().cwiseAbs().maxCoeff(), 0.0);
  const Sample s2 = make_sample(ws, Trajectory{}, 0.801);
  EXPECT_EQ(obs.step(s2).cwiseAbs().maxCoeff(), 0.0);
  const Sample s3 = make_sample(ws, Trajectory{}, 0.802);
  // One 1 ms step of the lag: r = (1 - e^-0.05) tau_c = 0.04877 tau_c.
  const JointVector r3 = obs.step(s3);
  EXPECT_NEAR(r3[0], (1.0 - std::exp(-0.05)) * kContact[0], 0.01);
}

// The observer of E4-E6 written out on KDL (model::Workspace: JntToMass, RNE passes), as
// libs/estimator computed it before it moved to RecursiveDynamics: p = s M dq, beta = tau_J +
// s (Mdot dq - C dq) - g - tau_f with Mdot dq by the central difference of E5, r <- a r + (1 - a)
// (dp / dt - mean(beta)).
class KdlObserver {
 public:
  KdlObserver(double gain, double scale) : ws_(panda()), gain_(gain), scale_(scale) {}
  JointVector step(const Input& in) {
    const double t = in.t;
    const JointVector &q = in.q, &dq = in.dq, &tau_J = in.tau_J;
    Eigen::MatrixXd mass, mp, mm;
    JointVector c, g;
    ws_.mass_matrix(q, mass);
    ws_.coriolis(q, dq, c);
    ws_.gravity(q, g);
    const double e = 1e-5 / dq.cwiseAbs().maxCoeff();
    ws_.mass_matrix(q + e * dq, mp);
    ws_.mass_matrix(q - e * dq, mm);
    const JointVector ct = (mp * dq - mm * dq) / (2.0 * e) - c;
    const JointVector p = scale_ * mass * dq;
    const JointVector beta = tau_J + scale_ * ct - g - friction_at(dq);
    if (started_ && t > t_prev_) {
      const double dt = t - t_prev_, a = std::exp(-gain_ * dt);
      r_ = a * r_ + (1.0 - a) * ((p - p_prev_) / dt - 0.5 * (beta + beta_prev_));
    }
    started_ = true;
    t_prev_ = t;
    p_prev_ = p;
    beta_prev_ = beta;
    return r_;
  }

 private:
  model::Workspace ws_;
  double gain_, scale_;
  JointVector r_ = JointVector::Zero(7), p_prev_, beta_prev_;
  double t_prev_ = 0.0;
  bool started_ = false;
};

TEST(MomentumObserver, EqualsTheObserverOnKdlToRoundOff) {
  // Random dt in [0.2, 3] ms over the synthetic motion (up to 3.6 rad/s) and its contact step,
  // with the model's inertia and with inertia_scale 1.3 (where g enters separately). The
  // estimates differ by the round-off of the two dynamics implementations through dp / dt and the
  // Mdot difference quotient: measured 5e-11 / 7e-11 Nm (scale 1 / 1.3) against 5 / 6.5 Nm.
  for (double scale : {1.0, 1.3}) {
    Options o;
    o.inertia_scale = scale;
    MomentumObserver obs(panda(), o);
    KdlObserver ref(kDefaultGain, scale);
    model::Workspace ws(panda());
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> dt(0.2e-3, 3e-3);
    double worst = 0.0, largest = 0.0;
    for (double t = 0.0; t < 1.0; t += dt(rng)) {
      const Sample s = make_sample(ws, Trajectory{}, t);
      const JointVector expected = ref.step(s);
      worst = std::max(worst, (obs.step(s) - expected).cwiseAbs().maxCoeff());
      largest = std::max(largest, expected.cwiseAbs().maxCoeff());
    }
    EXPECT_GT(largest, 4.0) << "scale " << scale;  // the 5 Nm contact step was seen
    EXPECT_LT(worst, 1e-8) << "scale " << scale << ", largest " << largest;
  }
}

// The midpoint form (the simulator's observer) on the same motion, whose tau_J carries the link
// friction (up to ~1 Nm at these speeds): fed the interval's midpoint M, C dq + g and g from KDL,
// it tracks the contact step as the first-order lag and shows nothing before it. Its friction
// term adds tau_f,link (tau_ext = M ddq + C dq + g + tau_f - tau_J): with the opposite sign the
// estimate before the step would be -2 tau_f (~1 Nm), and without the term the lagged -tau_f.
TEST(MidpointMomentumObserver, AddsTheLinkFrictionAndTracksTheContactStep) {
  model::Workspace ws(panda());
  const Trajectory traj;
  for (bool friction : {true, false}) {
    ObserverOptions o;
    o.friction = friction;
    MidpointMomentumObserver obs(panda(), o);
    std::vector<double> times;
    std::vector<JointVector> r;
    double before_step = 0.0;  // max |r| once the start-up lag has passed, before the step
    for (int k = 0; k <= 1000; ++k) {
      const double t = k * 1e-3;
      const Sample s = make_sample(ws, traj, t);
      JointVector q, dq, ddq, b, g;
      traj.at(t - 0.5e-3, q, dq, ddq);  // the interval's midpoint
      Eigen::MatrixXd m;
      ws.mass_matrix(q, m);
      ws.bias(q, dq, b);
      ws.gravity(q, g);
      times.push_back(t);
      r.push_back(obs.step(t, s.dq, s.tau_J, m, b, g));
      if (t > 0.2 && t < kStepTime) before_step = std::max(before_step, r.back().cwiseAbs().maxCoeff());
    }
    if (friction) {
      expect_first_order_step(times, r, 50.0, 1e-3);
    } else {
      // Without the term the estimate is the lagged -tau_f: the friction is material here, so a
      // reversed sign (twice it) could not pass the 1e-3 Nm above.
      EXPECT_GT(before_step, 0.3);
    }
  }
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(MomentumObserver, StepDoesNotAllocate) {
  model::Workspace ws(panda());
  std::vector<Sample> samples;
  for (int k = 0; k < 50; ++k) samples.push_back(make_sample(ws, Trajectory{}, k * 1e-3));
  MomentumObserver obs(panda(), {});
  long allocs_before = test::allocations();
  JointVector probe = JointVector::Random(64);  // the counter must see Eigen's allocations
  ASSERT_GT(test::allocations() - allocs_before, 0) << probe.sum();
  allocs_before = test::allocations();
  double sum = 0.0;
  for (const auto& s : samples) sum += obs.step(s).sum();
  EXPECT_EQ(test::allocations() - allocs_before, 0);
  EXPECT_TRUE(std::isfinite(sum));
  // The inertia-scaled path evaluates g apart from C dq: no allocation there either.
  Options scaled;
  scaled.inertia_scale = 1.3;
  MomentumObserver obs_scaled(panda(), scaled);
  allocs_before = test::allocations();
  for (const auto& s : samples) sum += obs_scaled.step(s).sum();
  EXPECT_EQ(test::allocations() - allocs_before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}
#endif

}  // namespace
}  // namespace dteach::estimator
