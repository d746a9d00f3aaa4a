// Workspace dynamics on the Panda, each checked against an independent computation.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>
#include <random>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "fixtures.hpp"

namespace dteach::model {
namespace {

constexpr double kG = 9.81;

// Gaz et al. 2019, Table VIII (inertial-friction-gaz2019.csv): link masses [kg] and centres of
// mass [m] in Craig link frames. Typed in here, not read from the model, so the potential-energy
// test also checks the URDF's <inertial> entries.
constexpr double kMass[7] = {4.970684, 0.646926, 3.228604,   3.587895,
                             1.225946, 1.666555, 7.35522e-01};
constexpr double kCom[7][3] = {{3.875e-03, 2.081e-03, 0},
                               {-3.141e-03, -2.872e-02, 3.495e-03},
                               {2.7518e-02, 3.9252e-02, -6.6502e-02},
                               {-5.317e-02, 1.04419e-01, 2.7454e-02},
                               {-1.1953e-02, 4.1065e-02, -3.8437e-02},
                               {6.0149e-02, -1.4117e-02, -1.0517e-02},
                               {1.0517e-02, -4.252e-03, 6.1597e-02}};

Eigen::Vector3d com(int i) { return {kCom[i][0], kCom[i][1], kCom[i][2]}; }

// Potential energy U(q) = sum m_i g z_i [J] with CoM heights from the DH table alone (no KDL).
double potential(const JointVector& q) {
  double u = 0.0;
  for (int i = 0; i < 7; ++i) u += kMass[i] * kG * (testing::panda_dh_frame(q, i + 1) * com(i)).z();
  return u;
}

class PandaDynamics : public ::testing::Test {
 protected:
  RobotModel model = RobotModel::panda();
  Workspace ws{model};
  std::mt19937_64 rng{42};

  JointVector q() { return testing::random_q(model.calibration(), rng); }
  JointVector dq() { return testing::random_vector(7, 2.0, rng); }
};

TEST_F(PandaDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  Eigen::MatrixXd m;
  double min_eig = 1e300;
  for (int k = 0; k < 100; ++k) {
    ws.mass_matrix(q(), m);
    ASSERT_EQ(m.rows(), 7);
    ASSERT_EQ(m.cols(), 7);
    EXPECT_LE((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(m).info(), Eigen::Success);
    min_eig = std::min(min_eig, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues()(0));
  }
  EXPECT_GT(min_eig, 1e-4);  // kg m^2; the smallest link inertia about its axis is ~5e-3
}

// M(q) ddq + h(q, dq) from the workspace (composite-rigid-body mass matrix + one RNE pass with
// ddq = 0) against KDL's inverse dynamics called directly on its own copy of the chain.
TEST_F(PandaDynamics, MassTimesAccelerationPlusBiasEqualsKdlInverseDynamics) {
  const KDL::Chain chain = model.chain();
  KDL::ChainIdSolver_RNE rne(chain, KDL::Vector(0, 0, -9.81));
  KDL::JntArray kq(7), kdq(7), kddq(7), ktau(7);
  const KDL::Wrenches f(chain.getNrOfSegments(), KDL::Wrench::Zero());
  Eigen::MatrixXd m;
  JointVector h, tau;
  for (int k = 0; k < 100; ++k) {
    const JointVector qk = q(), dqk = dq(), ddqk = testing::random_vector(7, 10.0, rng);
    kq.data = qk;
    kdq.data = dqk;
    kddq.data = ddqk;
    ASSERT_GE(rne.CartToJnt(kq, kdq, kddq, f, ktau), 0);
    ws.mass_matrix(qk, m);
    ws.bias(qk, dqk, h);
    EXPECT_LE((m * ddqk + h - ktau.data).cwiseAbs().maxCoeff(), 1e-9);
    ws.inverse_dynamics(qk, dqk, ddqk, tau);
    EXPECT_LE((tau - ktau.data).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST_F(PandaDynamics, CoriolisPlusGravityEqualsBias) {
  JointVector c, g, h;
  for (int k = 0; k < 100; ++k) {
    const JointVector qk = q(), dqk = dq();
    ws.coriolis(qk, dqk, c);
    ws.gravity(qk, g);
    ws.bias(qk, dqk, h);
    EXPECT_LE((c + g - h).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// Energy: d/dt (1/2 dq' M dq) = dq' M ddq + 1/2 dq' Mdot dq, and with M ddq = tau - C dq - g the
// Coriolis vector must satisfy dq' (C dq) = 1/2 dq' Mdot dq (skew symmetry of Mdot - 2C).
// Mdot along dq by central differences of M.
TEST_F(PandaDynamics, CoriolisPowerEqualsHalfMassMatrixRate) {
  Eigen::MatrixXd mp, mm;
  JointVector c;
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const JointVector qk = q(), dqk = dq();
    ws.mass_matrix(qk + h * dqk, mp);
    ws.mass_matrix(qk - h * dqk, mm);
    const Eigen::MatrixXd mdot = (mp - mm) / (2 * h);
    ws.coriolis(qk, dqk, c);
    EXPECT_NEAR(dqk.dot(c), 0.5 * dqk.dot(mdot * dqk), 1e-6);
  }
}

TEST_F(PandaDynamics, JointOneCarriesNoGravity) {
  // Axis 1 is the base z axis, parallel to gravity: gravity has no moment about it.
  JointVector g;
  for (int k = 0; k < 200; ++k) {
    ws.gravity(q(), g);
    EXPECT_NEAR(g(0), 0.0, 1e-12);
  }
}

// g(q) is the torque that holds the arm still: g = dU/dq (the generalized gravity force acting
// on the arm is -dU/dq). U from the DH table and Gaz's masses/CoMs, derivative by central
// differences: independent of KDL and of the URDF.
TEST_F(PandaDynamics, GravityEqualsPotentialEnergyGradient) {
  JointVector g;
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const JointVector qk = q();
    ws.gravity(qk, g);
    for (int i = 0; i < 7; ++i) {
      JointVector qp = qk, qm = qk;
      qp(i) += h;
      qm(i) -= h;
      EXPECT_NEAR(g(i), (potential(qp) - potential(qm)) / (2 * h), 1e-6) << "joint " << i + 1;
    }
  }
}

// The same g from the Jacobians of the CoMs: g = sum_i J_i(c_i)' (0, 0, m_i g).
TEST_F(PandaDynamics, GravityEqualsSumOfCoMJacobiansTimesWeights) {
  JointVector g;
  Eigen::MatrixXd j;
  for (int k = 0; k < 50; ++k) {
    const JointVector qk = q();
    ws.gravity(qk, g);
    JointVector sum = JointVector::Zero(7);
    for (int i = 0; i < 7; ++i) {
      ws.jacobian(qk, i, com(i), j);
      sum += j.topRows<3>().transpose() * Eigen::Vector3d(0, 0, kMass[i] * kG);
    }
    EXPECT_LE((g - sum).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Plausibility against the hardware: holding its own weight never needs more than the rated
// torques, and joint 2 (shoulder, carrying the whole arm) sees tens of Nm when the arm reaches out.
// Stretched horizontally (q2 = pi/2, q4 = -0.0698, q6 = pi/2) the arm points along +x0; by hand
// from the Gaz masses and CoMs, links 3-7 give sum m_i x_i ~ 3.23*0.25 + 3.59*0.42 + 1.23*0.66 +
// 1.67*0.70 + 0.74*0.78 ~ 4.9 kg m, i.e. ~48 Nm. Axis 2 is +y0, and the weight at +x0 pulls the
// arm down, a moment of +48 Nm about +y0 that the holding torque g2 cancels: g2 ~ -48 Nm.
TEST_F(PandaDynamics, GravityTorquesArePlausible) {
  JointVector g;
  double g2_max = 0.0;
  for (int k = 0; k < 2000; ++k) {
    ws.gravity(q(), g);
    for (int i = 0; i < 7; ++i) {
      EXPECT_LT(std::abs(g(i)), model.calibration().joints[static_cast<std::size_t>(i)].tau_max);
    }
    g2_max = std::max(g2_max, std::abs(g(1)));
  }
  EXPECT_GT(g2_max, 30.0);
  EXPECT_LT(g2_max, 70.0);
  JointVector stretched(7);
  stretched << 0, 1.5707963267948966, 0, -0.0698, 0, 1.5707963267948966, 0;
  ws.gravity(stretched, g);
  EXPECT_LT(g(1), -40.0);
  EXPECT_GT(g(1), -55.0);
}

// The Jacobian's linear rows are d position / dq (central differences of position()); the angular
// rows are omega with dR/dq = [omega]x R, recovered from three body-fixed unit offsets r_k as
// omega = 1/2 sum_k r_k x dr_k/dq.
TEST_F(PandaDynamics, JacobianEqualsFiniteDifferencesOfPosition) {
  Eigen::MatrixXd j;
  const double h = 1e-6;
  for (int k = 0; k < 20; ++k) {
    const JointVector qk = q();
    for (int link = 0; link < 7; ++link) {
      const Eigen::Vector3d p = testing::random_vector(3, 0.2, rng);
      ws.jacobian(qk, link, p, j);
      ASSERT_EQ(j.rows(), 6);
      ASSERT_EQ(j.cols(), 7);
      for (int i = 0; i < 7; ++i) {
        JointVector qp = qk, qm = qk;
        qp(i) += h;
        qm(i) -= h;
        const Eigen::Vector3d v = (ws.position(qp, link, p) - ws.position(qm, link, p)) / (2 * h);
        EXPECT_LE((j.col(i).head<3>() - v).norm(), 1e-8) << "link " << link << " joint " << i;
        Eigen::Vector3d omega = Eigen::Vector3d::Zero();
        for (int e = 0; e < 3; ++e) {
          const Eigen::Vector3d u = p + Eigen::Vector3d::Unit(e);
          const Eigen::Vector3d r = ws.position(qk, link, u) - ws.position(qk, link, p);
          const Eigen::Vector3d dr = (ws.position(qp, link, u) - ws.position(qp, link, p) -
                                      ws.position(qm, link, u) + ws.position(qm, link, p)) /
                                     (2 * h);
          omega += 0.5 * r.cross(dr);
        }
        EXPECT_LE((j.col(i).tail<3>() - omega).norm(), 1e-8) << "link " << link << " joint " << i;
        if (i > link) {
          EXPECT_EQ(j.col(i).norm(), 0.0);
        }
      }
    }
  }
}

TEST_F(PandaDynamics, WrongSizesAndLinksAreRefused) {
  JointVector g;
  try {
    ws.gravity(JointVector::Zero(6), g);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "Workspace::gravity: q has 6 entries, the model has 7 joints");
  }
  Eigen::MatrixXd j;
  try {
    ws.jacobian(JointVector::Zero(7), 7, Eigen::Vector3d::Zero(), j);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "Workspace::jacobian: link index 7 is outside 0..6");
  }
  EXPECT_THROW((void)ws.position(JointVector::Zero(7), -1, Eigen::Vector3d::Zero()), InputError);
  EXPECT_THROW(ws.bias(JointVector::Zero(7), JointVector::Zero(8), g), InputError);
}

TEST_F(PandaDynamics, MovedWorkspaceAndModelStillWork) {
  const JointVector qk = q();
  JointVector before, after;
  ws.gravity(qk, before);
  Workspace moved(std::move(ws));
  moved.gravity(qk, after);
  EXPECT_EQ(before, after);
  RobotModel other = std::move(model);  // the workspace copied the chain: independent of model_
  moved.gravity(qk, after);
  EXPECT_EQ(before, after);
  EXPECT_EQ(other.dof(), 7);
}

}  // namespace
}  // namespace dteach::model
