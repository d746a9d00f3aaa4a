// Tests of the flexible-joint arm against independent computations: energy bookkeeping with a
// potential from KDL forward kinematics, a modal analysis of the linearized model, the contact
// Jacobian by finite differences of point positions, the integrator's convergence order, the
// sensor-noise statistics, and "step() does not allocate".
#include "dteach/sim/arm.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <new>
#include <numbers>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/model/kdl_workspace.hpp"

#include "../common/alloc_counter.hpp"
#include "panda_fixture.hpp"

namespace dteach::sim {
namespace {

constexpr double kPi = std::numbers::pi;

using fixture::home;
using fixture::panda;

/// Gravitational potential energy V(q) = -sum_i m_i g . p_com_i [J], from KDL forward
/// kinematics of each segment's centre of mass (independent of the RNE the arm uses).
class Potential {
 public:
  explicit Potential(const model::RobotModel& m) : chain_(m.chain()), fk_(chain_), g_(m.gravity()) {}
  double operator()(const JointVector& q) {
    KDL::JntArray jq(chain_.getNrOfJoints());
    jq.data = q;
    double v = 0.0;
    for (unsigned int s = 0; s < chain_.getNrOfSegments(); ++s) {
      KDL::Frame f;
      fk_.JntToCart(jq, f, static_cast<int>(s + 1));
      const KDL::RigidBodyInertia& in = chain_.getSegment(s).getInertia();
      const KDL::Vector c = f * in.getCOG();
      v -= in.getMass() * (g_.x() * c.x() + g_.y() * c.y() + g_.z() * c.z());
    }
    return v;
  }

 private:
  KDL::Chain chain_;
  KDL::ChainFkSolverPos_recursive fk_;
  Eigen::Vector3d g_;
};

struct Energy {
  double link_kinetic = 0, motor_kinetic = 0, spring = 0, potential = 0;
  [[nodiscard]] double total() const { return link_kinetic + motor_kinetic + spring + potential; }
};

Energy energy(FlexibleJointArm& arm, Potential* pot) {
  Eigen::MatrixXd m;
  model::Workspace(arm.model()).mass_matrix(arm.q(), m);  // KDL, independent of the arm
  Energy e;
  e.link_kinetic = 0.5 * arm.dq().dot(m * arm.dq());
  e.motor_kinetic = 0.5 * arm.dtheta().dot(arm.motor_inertia().cwiseProduct(arm.dtheta()));
  const JointVector d = arm.theta() - arm.q();
  e.spring = 0.5 * d.dot(arm.stiffness().cwiseProduct(d));
  e.potential = pot != nullptr ? (*pot)(arm.q()) : 0.0;
  return e;
}

ArmOptions conservative() {
  ArmOptions o;
  o.friction = false;
  o.damping_scale = 0.0;
  o.noise_scale = 0.0;
  o.joint_limits = false;  // the free motions pass the end stops; they test the integrator
  return o;
}

/// A half-sine force pulse along a fixed world direction.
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

/// A spring-damper to a fixed anchor (a state-dependent law, for the allocation test).
class Spring final : public ForceLaw {
 public:
  explicit Spring(Eigen::Vector3d anchor) : anchor_(anchor) {}
  Eigen::Vector3d force(double, const Eigen::Vector3d& x, const Eigen::Vector3d& v) const noexcept override {
    return 300.0 * (anchor_ - x) - 20.0 * v;
  }

 private:
  Eigen::Vector3d anchor_;
};

// ------------------------------------------------------------------ tests

TEST(ArmOptions, ValidateNamesFieldValueAndConstraint) {
  ArmOptions o;
  EXPECT_NO_THROW(o.validate());
  o.dt = 0.0;
  try {
    o.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "arm option dt = 0: must be in (0, 0.01] s");
  }
  o = {};
  o.damping_scale = -1;
  EXPECT_THROW(o.validate(), ConfigError);
  o = {};
  o.max_contacts = 0;
  EXPECT_THROW(o.validate(), ConfigError);
  FlexibleJointArm arm(panda());
  EXPECT_THROW(arm.reset(JointVector::Zero(6)), ConfigError);
}

TEST(Arm, HeldByItsSpringsAtRest) {
  // reset() deflects each spring by g_i / K_i and sets tau_m = g: with noise off the discrete
  // equilibrium is exact (every term of the step's right-hand side cancels).
  ArmOptions o;
  o.noise_scale = 0.0;
  FlexibleJointArm arm(panda(), o);
  arm.reset(home());
  JointVector g;
  arm.gravity(g);
  EXPECT_LT((arm.tau_J() - g).cwiseAbs().maxCoeff(), 1e-10);  // rounding of K (g / K)
  for (int i = 0; i < 2000; ++i) arm.step();
  EXPECT_LT((arm.q() - home()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(arm.dq().cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(arm.time(), 2.0, 1e-12);
}

/// Relative energy error max |E - E0| / E0 over 5 s of undamped motion without gravity from q0
/// with link speeds dq0; the motors start at dtheta0.
double free_motion_energy_error(double dt, const JointVector& dtheta0) {
  ArmOptions o = conservative();
  o.gravity = false;
  o.dt = dt;
  FlexibleJointArm arm(panda(), o);
  ArmState s;
  s.q = home();
  s.dq.resize(7);
  s.dq << 1.0, -0.8, 1.2, 0.6, -1.5, 1.0, 0.5;
  s.theta = s.q;
  s.dtheta = dtheta0;
  arm.reset(s);
  const double e0 = energy(arm, nullptr).total();
  double worst = 0.0;
  const auto n = std::llround(5.0 / dt);
  for (long long i = 0; i < n; ++i) {
    arm.step();
    if (i % 10 == 9) worst = std::max(worst, std::abs(energy(arm, nullptr).total() - e0));
  }
  return worst / e0;
}

TEST(Arm, UndampedFreeMotionWithoutGravityConservesEnergy) {
  // D = 0, no friction, tau_m = 0, no gravity: E = 1/2 dq^T M dq + 1/2 dtheta^T B dtheta +
  // 1/2 (theta - q)^T K (theta - q) is a constant of the motion. Link speeds 0.5-1.5 rad/s,
  // the motors turning with the links (springs relaxed): at the default 1 ms step.
  JointVector dq0(7);
  dq0 << 1.0, -0.8, 1.2, 0.6, -1.5, 1.0, 0.5;
  const double e = free_motion_energy_error(1e-3, dq0);
  RecordProperty("relative_energy_error", std::to_string(e));
  std::printf("free motion, consistent start, h = 1 ms: max |E - E0| / E0 = %.2e\n", e);
  EXPECT_LT(e, 1e-3);
}

TEST(Arm, ImpulsiveStartConvergesAtSecondOrder) {
  // The same links but motors at rest: the springs take the whole velocity difference at once,
  // which rings every fast mode (up to ~134 Hz, omega h = 0.85 at 1 ms) at full amplitude, so
  // the O((omega h)^2) error of the frozen-M midpoint step shows. It must fall ~4x per halving
  // of h and is within 1e-3 from h = 0.25 ms (docs/simulator.md quotes the figures).
  const JointVector rest = JointVector::Zero(7);
  const double e1 = free_motion_energy_error(1e-3, rest);
  const double e2 = free_motion_energy_error(0.5e-3, rest);
  const double e4 = free_motion_energy_error(0.25e-3, rest);
  std::printf("free motion, impulsive start: max |E - E0| / E0 = %.2e (1 ms), %.2e (0.5 ms), "
              "%.2e (0.25 ms)\n", e1, e2, e4);
  EXPECT_GT(e1 / e2, 3.5);
  EXPECT_GT(e2 / e4, 3.5);
  EXPECT_LT(e4, 1e-3);
}

TEST(Arm, UndampedFallUnderGravityConservesEnergy) {
  // Gravity on, tau_m = 0 from the held pose: the arm and its motors fall freely for 5 s.
  // V(q) from KDL forward kinematics of the link centres of mass. The error is relative to the
  // largest kinetic energy reached (the energy that changed form), a stricter scale than |E|.
  FlexibleJointArm arm(panda(), conservative());
  arm.reset(home());
  arm.set_motor_torque(JointVector::Zero(7));
  Potential pot(panda());
  const double e0 = energy(arm, &pot).total();
  double worst = 0.0, kin_max = 0.0;
  for (int i = 0; i < 5000; ++i) {
    arm.step();
    if (i % 10 == 9) {
      const Energy e = energy(arm, &pot);
      worst = std::max(worst, std::abs(e.total() - e0));
      kin_max = std::max(kin_max, e.link_kinetic + e.motor_kinetic);
    }
  }
  RecordProperty("relative_energy_error", std::to_string(worst / kin_max));
  std::printf("fall under gravity, h = 1 ms: max kinetic %.1f J, max |E - E0| / max kinetic = %.2e\n",
              kin_max, worst / kin_max);
  ASSERT_GT(kin_max, 5.0) << "the arm should have fallen";
  EXPECT_LT(worst / kin_max, 1e-3) << "max kinetic " << kin_max << " J, worst |E - E0| " << worst;
}

TEST(Arm, PotentialGradientIsTheModelsGravityTorque) {
  // Sanity check of the test's own potential: dV/dq = g(q) (central differences).
  Potential pot(panda());
  model::Workspace ws(panda());
  JointVector g;
  ws.gravity(home(), g);
  for (int j = 0; j < 7; ++j) {
    JointVector a = home(), b = home();
    a[j] += 1e-6;
    b[j] -= 1e-6;
    EXPECT_NEAR((pot(a) - pot(b)) / 2e-6, g[j], 1e-6 * std::max(1.0, std::abs(g[j]))) << j;
  }
}

TEST(Arm, SecondOrderConvergence) {
  // 0.3 s of undamped fall with steps h, h/2, h/4 against h/32: the error of q must shrink by
  // ~4 per halving (second order); first order would give ~2.
  auto run = [](double dt) {
    ArmOptions o = conservative();
    o.dt = dt;
    FlexibleJointArm arm(panda(), o);
    arm.reset(home());
    arm.set_motor_torque(JointVector::Zero(7));
    const auto n = std::llround(0.3 / dt);
    for (long long i = 0; i < n; ++i) arm.step();
    return JointVector(arm.q());
  };
  const JointVector ref = run(1e-3 / 32);
  const double e1 = (run(1e-3) - ref).norm();
  const double e2 = (run(0.5e-3) - ref).norm();
  const double e4 = (run(0.25e-3) - ref).norm();
  RecordProperty("errors", std::to_string(e1) + " " + std::to_string(e2) + " " + std::to_string(e4));
  std::printf("fall 0.3 s: |q - q_ref| = %.2e (1 ms), %.2e (0.5 ms), %.2e (0.25 ms) rad\n", e1, e2,
              e4);
  EXPECT_GT(e1 / e2, 3.0) << e1 << " " << e2;
  EXPECT_GT(e2 / e4, 3.0) << e2 << " " << e4;
  EXPECT_LT(e1, 1e-3);
}

TEST(Arm, GravityAtEqualsTheModelsKdlGravity) {
  // gravity_at (model::RecursiveDynamics::gravity) against model::Workspace::gravity (KDL's
  // RNE with dq = ddq = 0) at 50 random poses: the same torque up to round-off.
  FlexibleJointArm arm(panda());
  model::Workspace ws(panda());
  Rng r(5);
  JointVector q(7), g_arm(7), g_kdl(7);
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    for (int j = 0; j < 7; ++j) q[j] = r.uniform(-2.5, 2.5);
    arm.gravity_at(q, g_arm);
    ws.gravity(q, g_kdl);
    worst = std::max(worst, (g_arm - g_kdl).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-11);
  ArmOptions o;
  o.gravity = false;
  FlexibleJointArm flat(panda(), o);
  flat.gravity_at(q, g_arm);
  EXPECT_EQ(g_arm.cwiseAbs().maxCoeff(), 0.0);
}

TEST(Arm, EndStopHoldsAJointDrivenPastItsLimit) {
  // Joint 4 at 0.05 rad inside its upper limit (-0.0698 rad), no gravity, its motor driving it
  // up with 20 Nm: it enters the stop and settles where the stop spring balances the torque,
  // q = q_max + 20 / k (1 mrad for k = 2e4 Nm/rad), without bouncing (damping ratio 1).
  // Without stops it runs on.
  auto run = [](bool limits) {
    ArmOptions o;
    o.gravity = false;
    o.friction = false;
    o.noise_scale = 0.0;
    o.joint_limits = limits;
    FlexibleJointArm arm(panda(), o);
    JointVector q(7);
    q << 0.0, -0.785, 0.0, -0.1198, 0.0, 1.571, 0.785;
    arm.reset(q);
    JointVector tau = JointVector::Zero(7);
    tau[3] = 20.0;
    arm.set_motor_torque(tau);
    double peak = -1e9;
    for (int i = 0; i < 3000; ++i) {
      arm.step();
      peak = std::max(peak, arm.q()[3]);
    }
    return std::pair<double, double>(arm.q()[3], peak);
  };
  const double q_max = panda().calibration().joints[3].q_max;
  const auto [q_end, peak] = run(true);
  std::printf("end stop: settles %.2e rad past the limit (prediction %.2e), peak %.2e\n", q_end - q_max,
              20.0 / 2e4, peak - q_max);
  EXPECT_NEAR(q_end - q_max, 20.0 / 2e4, 1e-4);
  EXPECT_LT(peak - q_max, 0.02);
  EXPECT_GT(run(false).first - q_max, 0.5);
}

TEST(Arm, EncodersQuantizeAndAddVelocityNoise) {
  // Measured q is q rounded to the resolution (so within half of it, and a multiple of it);
  // measured dq is dq plus white noise of the given standard deviation (sample estimate over
  // 7 x 2000 draws within 5 %); a separate stream, so the torque-sensor noise is unchanged.
  ArmOptions o;
  o.encoder_resolution = 1e-4;
  o.velocity_noise = 2e-3;
  o.seed = 9;
  FlexibleJointArm arm(panda(), o);
  ArmOptions plain;
  plain.seed = 9;
  FlexibleJointArm ref(panda(), plain);
  JointVector q(7);
  q << 0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.8;
  arm.reset(q);
  ref.reset(q);
  double sum2 = 0.0;
  long n = 0;
  for (int i = 0; i < 2000; ++i) {
    arm.step();
    ref.step();
    for (int j = 0; j < 7; ++j) {
      const double qm = arm.q_measured()[j];
      EXPECT_LE(std::abs(qm - arm.q()[j]), 0.5e-4 + 1e-15);
      EXPECT_NEAR(qm / 1e-4, std::round(qm / 1e-4), 1e-6);
      const double e = arm.dq_measured()[j] - arm.dq()[j];
      sum2 += e * e;
      ++n;
    }
    ASSERT_EQ(arm.tau_J_measured() - arm.tau_J(), ref.tau_J_measured() - ref.tau_J());
  }
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)), 2e-3, 0.05 * 2e-3);
  EXPECT_EQ(ref.q_measured(), ref.q());
  EXPECT_EQ(ref.dq_measured(), ref.dq());
}

TEST(Arm, ContactTorqueIsJacobianTransposeForce) {
  // J^T F from finite differences of the point's world position (independent of the
  // Workspace's Jacobian).
  FlexibleJointArm arm(panda(), conservative());
  arm.reset(home());
  const Eigen::Vector3d point(0.05, -0.02, 0.1), force(3.0, -7.0, 12.0);
  const int link = 5;
  const Contact c{link, point, force, nullptr};
  ASSERT_TRUE(arm.set_contacts({&c, 1}));
  JointVector tau(7);
  arm.contact_torque(0.0, tau);
  model::Workspace ws(panda());
  for (int j = 0; j < 7; ++j) {
    JointVector a = home(), b = home();
    a[j] += 1e-6;
    b[j] -= 1e-6;
    const Eigen::Vector3d col = (ws.position(a, link, point) - ws.position(b, link, point)) / 2e-6;
    EXPECT_NEAR(tau[j], col.dot(force), 1e-6) << j;
  }
  // Joint 7 (index 6) is after link 6 (index 5): it cannot feel the force.
  EXPECT_EQ(tau[6], 0.0);
}

TEST(Arm, PointJacobianAndPositionMatchTheModelsKdlWorkspace) {
  // point_jacobian (the arm's cached frames) against model::Workspace (KDL) at a moving state,
  // and refused without touching its outputs for a bad link or a j of the wrong size.
  FlexibleJointArm arm(panda(), conservative());
  JointVector dq(7);
  dq << 0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6;
  arm.reset(home(), dq);
  for (int k = 0; k < 20; ++k) arm.step();
  const Eigen::Vector3d point(0.03, -0.01, 0.08);
  Eigen::Vector3d x;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j(3, 7);
  ASSERT_TRUE(arm.point_jacobian(4, point, x, j));
  model::Workspace ws(panda());
  Eigen::MatrixXd jk;
  ws.jacobian(arm.q(), 4, point, jk);
  EXPECT_LE((j - jk.topRows<3>()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((x - ws.position(arm.q(), 4, point)).norm(), 1e-14);
  EXPECT_LE((arm.point_velocity(4, point) - jk.topRows<3>() * arm.dq()).norm(), 1e-14);
  const Eigen::Vector3d x_before = x;
  Eigen::Matrix<double, 3, Eigen::Dynamic> wrong(3, 6);
  wrong.setConstant(7.0);
  EXPECT_FALSE(arm.point_jacobian(4, point, x, wrong));
  EXPECT_EQ(wrong.cols(), 6);
  EXPECT_EQ(wrong(0, 0), 7.0);
  EXPECT_FALSE(arm.point_jacobian(7, point, x, j));
  EXPECT_EQ(x, x_before);
}

TEST(Arm, TapRingsAtTheModalFrequency) {
  // Open loop: motors held at tau_m = g(q0) (a free motor side), calibration damping. A 20 ms,
  // 30 N half-sine tap on link 4. Independent prediction: the linearized model about q0,
  //   [M 0; 0 B] x'' + [K + G, -K; -K, K] x = [J^T F(t); 0],  x = (dq, dtheta),
  // G = dg/dq (gravity stiffness, central differences of g), solved as a generalized symmetric
  // eigenproblem. The tau_J_j = K_j (dtheta_j - dq_j) response to the half-sine has modal
  // amplitudes A_k = K_j |phi_k[n+j] - phi_k[j]| |phi_k^T p| |F^(w_k)| / w_k, with
  // |F^(w)| = F0 2 pi T |cos(w T / 2)| / |pi^2 - (w T)^2|. The dominant mode's frequency must be
  // the spectral peak of the simulated tau_J_j within 10 %. (For comparison the one-joint
  // formula f = sqrt(K (1/M_jj + 1/B_j)) / 2 pi is printed: it ignores the coupling through M.)
  const model::RobotModel& m = panda();
  ArmOptions o;
  o.noise_scale = 0.0;
  o.friction = false;
  FlexibleJointArm arm(m, o);
  const JointVector q0 = home();
  arm.reset(q0);
  const int n = 7, link = 3;
  const Eigen::Vector3d point(0.0, 0.0, 0.0), dir = Eigen::Vector3d(0.0, 1.0, 0.3).normalized();
  const double F0 = 30.0, T = 0.02, t0 = 0.01;

  model::Workspace ws(m);
  Eigen::MatrixXd M, J;
  ws.mass_matrix(q0, M);
  ws.jacobian(q0, link, point, J);
  Eigen::MatrixXd G(n, n);
  for (int j = 0; j < n; ++j) {
    JointVector a = q0, b = q0, ga, gb;
    a[j] += 1e-6;
    b[j] -= 1e-6;
    ws.gravity(a, ga);
    ws.gravity(b, gb);
    G.col(j) = (ga - gb) / 2e-6;
  }
  G = 0.5 * (G + G.transpose()).eval();
  const JointVector K = arm.stiffness(), B = arm.motor_inertia();
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(2 * n, 2 * n), Mb = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  S.topLeftCorner(n, n) = G;
  S.topLeftCorner(n, n).diagonal() += K;
  S.bottomRightCorner(n, n).diagonal() = K;
  S.topRightCorner(n, n).diagonal() = -K;
  S.bottomLeftCorner(n, n).diagonal() = -K;
  Mb.topLeftCorner(n, n) = M;
  Mb.bottomRightCorner(n, n).diagonal() = B;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Mb);
  ASSERT_EQ(es.info(), Eigen::Success);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(2 * n);
  p.head(n) = J.topRows<3>().transpose() * dir;

  // Pick the joint with the largest predicted response, and its dominant mode.
  int joint = -1;
  double best = 0.0, f_pred = 0.0, second = 0.0;
  for (int j = 0; j < n; ++j) {
    std::vector<std::pair<double, double>> amp;  // (amplitude, frequency)
    for (int k = 0; k < 2 * n; ++k) {
      const double w2 = es.eigenvalues()[k];
      if (w2 < std::pow(2 * kPi * 2.0, 2)) continue;  // rigid-body / gravity modes
      const double w = std::sqrt(w2);
      const Eigen::VectorXd phi = es.eigenvectors().col(k);
      const double spec =
          F0 * 2 * kPi * T * std::abs(std::cos(w * T / 2)) / std::abs(kPi * kPi - w * w * T * T);
      amp.emplace_back(K[j] * std::abs(phi[n + j] - phi[j]) * std::abs(phi.dot(p)) * spec / w,
                       w / (2 * kPi));
    }
    std::sort(amp.rbegin(), amp.rend());
    if (amp[0].first > best) {
      best = amp[0].first;
      second = amp[1].first;
      f_pred = amp[0].second;
      joint = j;
    }
  }
  ASSERT_GE(joint, 0);
  ASSERT_GT(best, 2.0 * second) << "the test needs one clearly dominant mode";

  HalfSine tap(t0, T, F0 * dir);
  const Contact c{link, point, Eigen::Vector3d::Zero(), &tap};
  arm.set_contacts({&c, 1});
  std::vector<double> sig;
  const double t_from = t0 + T + 0.01, t_to = t_from + 0.6;
  while (arm.time() < t_to - 1e-9) {
    arm.step();
    if (arm.time() >= t_from) sig.push_back(arm.tau_J()[joint]);
  }
  // Spectrum: remove the linear trend (slow rigid-body drift of a free motor side), Hann
  // window, DFT scanned on a 0.1 Hz grid from 5 to 400 Hz.
  const auto N = static_cast<double>(sig.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < sig.size(); ++i) {
    const auto x = static_cast<double>(i);
    sx += x, sy += sig[i], sxx += x * x, sxy += x * sig[i];
  }
  const double slope = (N * sxy - sx * sy) / (N * sxx - sx * sx), icpt = (sy - slope * sx) / N;
  double f_peak = 0.0, p_peak = 0.0;
  for (double f = 5.0; f <= 400.0; f += 0.1) {
    std::complex<double> acc = 0.0;
    for (std::size_t i = 0; i < sig.size(); ++i) {
      const auto x = static_cast<double>(i);
      const double w = 0.5 - 0.5 * std::cos(2 * kPi * x / (N - 1));
      acc += w * (sig[i] - slope * x - icpt) * std::polar(1.0, -2 * kPi * f * x * arm.dt());
    }
    if (std::abs(acc) > p_peak) p_peak = std::abs(acc), f_peak = f;
  }
  const double f_one = std::sqrt(K[joint] * (1.0 / M(joint, joint) + 1.0 / B[joint])) / (2 * kPi);
  RecordProperty("joint", joint + 1);
  RecordProperty("f_modal_hz", std::to_string(f_pred));
  RecordProperty("f_simulated_hz", std::to_string(f_peak));
  RecordProperty("f_one_joint_hz", std::to_string(f_one));
  std::printf("tap ring: joint %d, modal %.2f Hz, simulated %.2f Hz, one-joint formula %.2f Hz\n",
              joint + 1, f_pred, f_peak, f_one);
  EXPECT_NEAR(f_peak, f_pred, 0.1 * f_pred);
}

TEST(Arm, SensorNoiseIsSeededGaussianWithTheCalibratedSigma) {
  ArmOptions o;
  o.seed = 7;
  auto run = [&](std::uint64_t seed) {
    ArmOptions oo = o;
    oo.seed = seed;
    FlexibleJointArm arm(panda(), oo);
    arm.reset(home());
    std::vector<double> e;
    for (int i = 0; i < 20000; ++i) {
      arm.step();
      e.push_back(arm.tau_J_measured()[2] - arm.tau_J()[2]);
    }
    return e;
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double mean = 0, var = 0;
  for (double x : a) mean += x;
  mean /= static_cast<double>(a.size());
  for (double x : a) var += (x - mean) * (x - mean);
  const double sd = std::sqrt(var / static_cast<double>(a.size() - 1));
  const double sigma = panda().calibration().joints[2].torque_noise;
  EXPECT_NEAR(sd, sigma, 0.03 * sigma);                     // std error of sd ~0.5 %
  EXPECT_NEAR(mean, 0.0, 5.0 * sigma / std::sqrt(20000.0));  // 5 standard errors
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(Arm, StepDoesNotAllocate) {
  FlexibleJointArm arm(panda());
  arm.reset(home());
  HalfSine tap(0.0, 0.05, Eigen::Vector3d(0, 10, 0));
  Spring hand(Eigen::Vector3d(0.4, 0.1, 0.5));
  const Contact cs[] = {{3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap},
                        {6, Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d::Zero(), &hand},
                        {5, Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 2, 3), nullptr}};
  JointVector tau(7), g(7);
  arm.step();  // warm-up
  const long allocs_before = test::allocations();
  for (int i = 0; i < 200; ++i) {
    arm.set_contacts(cs);
    arm.step();
    arm.contact_torque(arm.time(), tau);
    arm.gravity(g);
    (void)arm.point_velocity(6, Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(test::allocations() - allocs_before, 0);
}
#endif

}  // namespace
}  // namespace dteach::sim
