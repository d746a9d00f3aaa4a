// RecursiveDynamics (own Newton-Euler, composite-rigid-body and forward kinematics) against the
// KDL Workspace at random states: every golden value is a KDL solver call on the same model.
#include "dteach/model/recursive.hpp"

#include <gtest/gtest.h>

#include <random>

#include "../common/alloc_counter.hpp"
#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "fixtures.hpp"

namespace dteach::model {
namespace {

// A Panda whose link inertias are not the URDF's (an identified calibration's override): CoMs
// moved and inertias with products, so that no term of the recursions can hide behind a zero.
RobotModel overridden_panda() {
  const RobotModel base = RobotModel::panda();
  Calibration c = base.calibration();
  for (int i = 0; i < base.dof(); ++i) {
    LinkInertial l = base.link_inertial(i);
    l.mass *= 1.0 + 0.05 * i;
    l.com += Eigen::Vector3d(0.01, -0.02, 0.015) * (i % 3 - 1);
    Eigen::Matrix3d p;
    p << 0.02, 0.003, -0.002, 0.003, 0.025, 0.001, -0.002, 0.001, 0.03;
    l.inertia = p * (1.0 + 0.1 * i);
    c.links.push_back(l);
  }
  return base.with_calibration(c, "overridden");
}

// Four joints with oblique, non-unit and negative axes (Rodrigues' path, gyroscopic coupling out
// of any plane), rpy on every joint origin, a fixed joint between two moving ones (its link's
// mass merged into the parent), a massless moving link and a link without <inertial>.
RobotModel oblique_arm() {
  const char* urdf = R"(<?xml version="1.0"?>
<robot name="oblique">
  <link name="world"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.05 -0.1 0.3" rpy="0.1 0.2 -0.3"/></joint>
  <link name="base"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.3 -0.2 0.5"/><axis xyz="0.3 -0.7 2.5"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="l1"><inertial><origin xyz="0.02 0.1 -0.03" rpy="0.4 0.1 -0.2"/><mass value="2.5"/>
    <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.025" iyz="0.003" izz="0.02"/></inertial></link>
  <joint name="b" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0.3 0.02" rpy="-0.6 0.25 0.1"/><axis xyz="0 2 0"/></joint>
  <link name="l2"><inertial><origin xyz="0.15 0 0.01"/><mass value="1.8"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
  <joint name="bracket" type="fixed"><parent link="l2"/><child link="l2b"/>
    <origin xyz="0.3 0 0" rpy="0 1.2 0"/></joint>
  <link name="l2b"><inertial><origin xyz="0 0.05 0"/><mass value="0.7"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
  <joint name="c" type="revolute"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0 0 0.1" rpy="0.7 0 -0.4"/><axis xyz="-1 0 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="l3"/>
  <joint name="d" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.02 -0.04 0.2" rpy="0 0 0.9"/><axis xyz="1 1 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="l4"><inertial><origin xyz="0.01 0.02 0.08" rpy="0.2 0.3 0.4"/><mass value="0.9"/>
    <inertia ixx="0.004" ixy="0.0005" ixz="0" iyy="0.005" iyz="-0.0004" izz="0.003"/></inertial></link>
</robot>
)";
  return RobotModel::from_urdf(urdf, "world", "l4",
                               testing::valid_calibration({"a", "b", "c", "d"}), "oblique.urdf");
}

struct Case {
  const char* name;
  RobotModel (*make)();
};

RobotModel panda() { return RobotModel::panda(); }
RobotModel two_link() { return testing::TwoLink{}.model(); }

class AgainstKdl : public ::testing::TestWithParam<Case> {
 protected:
  RobotModel model = GetParam().make();
  Workspace ws{model};
  RecursiveDynamics rd{model};
  std::mt19937_64 rng{11};
  Eigen::Index n = model.dof();

  JointVector q() { return testing::random_q(model.calibration(), rng); }
  JointVector v(double bound) { return testing::random_vector(n, bound, rng); }
};

// Tolerances: both sides are exact algorithms in double precision; differences are round-off of
// torques of O(100 Nm) and inertias of O(1 kg m^2) (measured: ~2e-15 kg m^2, ~2e-14 Nm, so a
// real error term would show orders of magnitude above the bounds). dq up to 2.5 rad/s makes
// |C dq| reach ~20 Nm on the Panda.
TEST_P(AgainstKdl, MassMatrixAndBias) {
  Eigen::MatrixXd m, m_kdl;
  JointVector h, h_kdl, c, c_kdl;
  double worst_m = 0.0, worst_h = 0.0;
  for (int k = 0; k < 200; ++k) {
    const JointVector qk = q(), dqk = v(2.5);
    rd.mass_and_bias(qk, dqk, m, h);
    ws.mass_matrix(qk, m_kdl);
    ws.bias(qk, dqk, h_kdl);
    worst_m = std::max(worst_m, (m - m_kdl).cwiseAbs().maxCoeff());
    worst_h = std::max(worst_h, (h - h_kdl).cwiseAbs().maxCoeff());
    Eigen::MatrixXd m_only;
    rd.mass_matrix(qk, m_only);
    EXPECT_EQ(m_only, m);  // the same composite-body pass
    rd.mass_and_bias(qk, dqk, m, c, false);
    ws.coriolis(qk, dqk, c_kdl);
    worst_h = std::max(worst_h, (c - c_kdl).cwiseAbs().maxCoeff());
    EXPECT_EQ(m, m.transpose());
    // The one-question calls are the same passes as mass_and_bias's.
    JointVector c_only, h_only;
    rd.coriolis(qk, dqk, c_only);
    EXPECT_EQ(c_only, c);
    rd.bias(qk, dqk, h_only);
    EXPECT_EQ(h_only, h);
  }
  EXPECT_LE(worst_m, 1e-12);
  EXPECT_LE(worst_h, 1e-11);
}

TEST_P(AgainstKdl, InverseDynamicsAndGravity) {
  JointVector tau, tau_kdl, g, g_kdl;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const JointVector qk = q(), dqk = v(2.5), ddqk = v(15.0);
    rd.inverse_dynamics(qk, dqk, ddqk, tau);
    ws.inverse_dynamics(qk, dqk, ddqk, tau_kdl);
    worst = std::max(worst, (tau - tau_kdl).cwiseAbs().maxCoeff());
    rd.gravity(qk, g);
    ws.gravity(qk, g_kdl);
    worst = std::max(worst, (g - g_kdl).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-11);
}

TEST_P(AgainstKdl, PointPositionAndJacobian) {
  Eigen::Matrix<double, 3, Eigen::Dynamic> j;
  Eigen::MatrixXd j_kdl;
  double worst_x = 0.0, worst_j = 0.0;
  for (int k = 0; k < 200; ++k) {
    const JointVector qk = q();
    const int link = static_cast<int>(k % n);
    const Eigen::Vector3d point = testing::random_vector(3, 0.2, rng);
    rd.kinematics(qk);
    worst_x = std::max(
        worst_x,
        (rd.point_position(link, point) - ws.position(qk, link, point)).cwiseAbs().maxCoeff());
    rd.point_jacobian(link, point, j);
    ws.jacobian(qk, link, point, j_kdl);
    worst_j = std::max(worst_j, (j - j_kdl.topRows<3>()).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst_x, 1e-14);
  EXPECT_LE(worst_j, 1e-14);
}

// The one-call forms (what the dataset planner, the replay statistics and the excitation design
// ask): position and the full 6 x dof Jacobian at a given q, against KDL's position and
// JntToJac with the reference point moved. Bounds as above: positions of O(1 m) and unit axes,
// so round-off is ~1e-16; 1e-14 leaves room for the oblique chain's longer products.
TEST_P(AgainstKdl, PositionAndFullJacobianAtAState) {
  Eigen::MatrixXd j, j_kdl;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j3;
  double worst_x = 0.0, worst_lin = 0.0, worst_ang = 0.0;
  for (int k = 0; k < 200; ++k) {
    const JointVector qk = q();
    const int link = static_cast<int>(k % n);
    const Eigen::Vector3d point = testing::random_vector(3, 0.2, rng);
    worst_x = std::max(
        worst_x,
        (rd.position(qk, link, point) - ws.position(qk, link, point)).cwiseAbs().maxCoeff());
    rd.jacobian(qk, link, point, j);
    ws.jacobian(qk, link, point, j_kdl);
    ASSERT_EQ(j.rows(), 6);
    ASSERT_EQ(j.cols(), n);
    worst_lin = std::max(worst_lin, (j.topRows<3>() - j_kdl.topRows<3>()).cwiseAbs().maxCoeff());
    worst_ang =
        std::max(worst_ang, (j.bottomRows<3>() - j_kdl.bottomRows<3>()).cwiseAbs().maxCoeff());
    // jacobian() leaves the frames at qk: the cached-frame query gives the same linear rows.
    rd.point_jacobian(link, point, j3);
    EXPECT_EQ(j3, j.topRows<3>());
    for (Eigen::Index col = link + 1; col < n; ++col) EXPECT_EQ(j.col(col).norm(), 0.0);
  }
  EXPECT_LE(worst_x, 1e-14);
  EXPECT_LE(worst_lin, 1e-14);
  EXPECT_LE(worst_ang, 1e-14);
}

// The frames the point queries use are those of the last kinematics / mass_and_bias, not of a
// gravity() call in between (the simulator evaluates the controller's g(q) at another state).
TEST_P(AgainstKdl, GravityLeavesTheFramesAlone) {
  const JointVector qa = q(), qb = q();
  const Eigen::Vector3d point(0.01, 0.02, 0.03);
  rd.kinematics(qa);
  JointVector g;
  rd.gravity(qb, g);
  EXPECT_LE((rd.point_position(static_cast<int>(n - 1), point) -
             ws.position(qa, static_cast<int>(n - 1), point))
                .norm(),
            1e-14);
}

INSTANTIATE_TEST_SUITE_P(Models, AgainstKdl,
                         ::testing::Values(Case{"panda", &panda}, Case{"two_link", &two_link},
                                           Case{"overridden_panda", &overridden_panda},
                                           Case{"oblique_arm", &oblique_arm}),
                         [](const auto& p) { return std::string(p.param.name); });

// Before any pose pass the point queries answer for q = 0 (not uninitialized memory).
TEST(RecursiveDynamics, PointQueriesBeforeAnyPosePassAreAtZero) {
  const RobotModel model = RobotModel::panda();
  RecursiveDynamics rd(model);
  Workspace ws(model);
  const Eigen::Vector3d point(0.0, 0.0, 0.107);
  EXPECT_LE((rd.point_position(6, point) - ws.position(JointVector::Zero(7), 6, point)).norm(),
            1e-14);
}

TEST(RecursiveDynamics, RefusesWrongSizesAndLinksWithOneLine) {
  const RobotModel model = RobotModel::panda();
  RecursiveDynamics rd(model);
  Eigen::MatrixXd m;
  JointVector h;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j;
  try {
    rd.mass_and_bias(JointVector::Zero(6), JointVector::Zero(7), m, h);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "RecursiveDynamics::mass_and_bias: q has 6 entries, the model has 7 joints");
  }
  EXPECT_THROW(
      rd.inverse_dynamics(JointVector::Zero(7), JointVector::Zero(7), JointVector::Zero(8), h),
      InputError);
  rd.kinematics(JointVector::Zero(7));
  try {
    rd.point_jacobian(7, Eigen::Vector3d::Zero(), j);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "RecursiveDynamics::point_jacobian: link index 7 is outside 0..6");
  }
  EXPECT_THROW((void)rd.point_position(-1, Eigen::Vector3d::Zero()), InputError);
  try {
    rd.jacobian(JointVector::Zero(7), 7, Eigen::Vector3d::Zero(), m);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "RecursiveDynamics::jacobian: link index 7 is outside 0..6");
  }
  try {
    (void)rd.position(JointVector::Zero(8), 0, Eigen::Vector3d::Zero());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "RecursiveDynamics::position: q has 8 entries, the model has 7 joints");
  }
  EXPECT_THROW(rd.coriolis(JointVector::Zero(7), JointVector::Zero(6), h), InputError);
  EXPECT_THROW(rd.bias(JointVector::Zero(6), JointVector::Zero(7), h), InputError);
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(RecursiveDynamics, CallsDoNotAllocate) {
  const RobotModel model = RobotModel::panda();
  RecursiveDynamics rd(model);
  std::mt19937_64 rng(3);
  const JointVector q = testing::random_q(model.calibration(), rng);
  const JointVector dq = testing::random_vector(7, 2.0, rng);
  Eigen::MatrixXd m;
  JointVector h, g, tau, c;
  Eigen::Matrix<double, 3, Eigen::Dynamic> j;
  Eigen::MatrixXd j6;
  Eigen::Vector3d x;
  auto all = [&] {
    rd.mass_and_bias(q, dq, m, h);
    rd.mass_matrix(q, m);
    rd.inverse_dynamics(q, dq, dq, tau);
    rd.gravity(q, g);
    rd.coriolis(q, dq, c);
    rd.bias(q, dq, h);
    rd.kinematics(q);
    x = rd.point_position(6, Eigen::Vector3d(0, 0, 0.1));
    rd.point_jacobian(6, Eigen::Vector3d(0, 0, 0.1), j);
    x += rd.position(q, 4, Eigen::Vector3d(0, 0.1, 0));
    rd.jacobian(q, 6, Eigen::Vector3d(0, 0, 0.1), j6);
    rd.jacobian(q, 2, Eigen::Vector3d(0, 0, 0.1), j6);
  };
  all();
  const long before = test::allocations();
  for (int k = 0; k < 100; ++k) all();
  EXPECT_EQ(test::allocations() - before, 0);
  EXPECT_EQ(j.cols(), 7);
  EXPECT_EQ(j6.rows(), 6);
}
#endif

}  // namespace
}  // namespace dteach::model
