// Base parameters (QR with column pivoting of the column-scaled regressor) against the closed
// form of a planar two-link arm.
#include "dteach/identification/base_parameters.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "dteach/identification/regressor.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {
namespace {

constexpr double kA1 = 0.7;  // link 1 length: joint 2 sits at (a1, 0, 0) in link frame 1 [m]

// Two revolute joints with parallel horizontal axes (z of both link frames), moving in the
// vertical plane: joint 1 turns the world about -y (rpy pi/2 about x), joint 2 sits at (a1, 0, 0).
model::RobotModel planar_two_link() {
  std::ostringstream o;
  o.precision(17);
  auto link = [&](const char* name, double m, double cx, double cy) {
    o << "<link name=\"" << name << "\"><inertial><origin xyz=\"" << cx << " " << cy
      << " 0.05\"/><mass value=\"" << m << "\"/><inertia ixx=\"0.02\" ixy=\"0.001\" ixz=\"0.002\" "
      << "iyy=\"0.03\" iyz=\"0.003\" izz=\"0.04\"/></inertial></link>\n";
  };
  o << "<?xml version=\"1.0\"?>\n<robot name=\"planar\">\n<link name=\"world\"/>\n";
  o << "<joint name=\"j1\" type=\"revolute\"><parent link=\"world\"/><child link=\"l1\"/>"
    << "<origin xyz=\"0 0 0.3\" rpy=\"" << std::numbers::pi / 2 << " 0 0\"/><axis xyz=\"0 0 1\"/>"
    << "<limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/></joint>\n";
  link("l1", 3.0, 0.3, 0.02);
  o << "<joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/>"
    << "<origin xyz=\"" << kA1 << " 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>"
    << "<limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/></joint>\n";
  link("l2", 2.0, 0.2, -0.01);
  o << "</robot>\n";
  model::Calibration c;
  c.robot = "planar";
  for (const char* name : {"j1", "j2"}) {
    model::JointCalibration j;
    j.name = name;
    j.motor_inertia = 0.1;
    j.stiffness = 1e4;
    j.q_min = -3;
    j.q_max = 3;
    j.dq_max = 2;
    j.tau_max = 100;
    c.joints.push_back(j);
  }
  return model::RobotModel::from_urdf(o.str(), "world", "l2", c, "planar.urdf");
}

// The stacked regressor at random states: 2 rows per state, 20 columns (10 per link).
Eigen::MatrixXd stacked(const model::RobotModel& m, int states) {
  Regressor reg(m);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd a(2 * states, 20);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> y(2, 20);
  for (int k = 0; k < states; ++k) {
    double q[2] = {u(rng), u(rng)}, dq[2] = {u(rng), u(rng)}, ddq[2] = {u(rng), u(rng)};
    reg.compute(q, dq, ddq, y);
    a.middleRows(2 * k, 2) = y;
  }
  return a;
}

// Distance of row vector v from the row space of m (least-squares residual norm).
double off_row_space(const Eigen::MatrixXd& m, const Eigen::RowVectorXd& v) {
  const Eigen::VectorXd x = m.transpose().colPivHouseholderQr().solve(v.transpose());
  return (m.transpose() * x - v.transpose()).norm();
}

// Parameter order per link: [m, mcx, mcy, mcz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz], inertia about the
// link origin; link 2's columns start at 10. For motion about parallel z axes with joint 2 at
// (a1, 0, 0), the joint torques depend on the standard parameters only through (Khalil & Dombre,
// "Modeling, Identification and Control of Robots", planar 2R with gravity in the plane)
//   ZZ1 + a1^2 m2,  MX1 + a1 m2,  MY1,  ZZ2,  MX2,  MY2:
// rank 6. M11 = ZZ1 + ZZ2 + m2 a1^2 + 2 a1 (MX2 c2 - MY2 s2), M22 = ZZ2, and gravity is
// g ((MX1 + a1 m2) c1 - MY1 s1 + MX2 c12 - MY2 s12); nothing else enters.
TEST(BaseParameters, PlanarTwoLinkMatchesTheClosedForm) {
  const model::RobotModel m = planar_two_link();
  const BaseParameters b = base_parameters(stacked(m, 60));
  ASSERT_EQ(b.rank, 6);
  Eigen::MatrixXd closed = Eigen::MatrixXd::Zero(6, 20);
  closed(0, 9) = 1.0;
  closed(0, 10) = kA1 * kA1;
  closed(1, 1) = 1.0;
  closed(1, 10) = kA1;
  closed(2, 2) = 1.0;
  closed(3, 19) = 1.0;
  closed(4, 11) = 1.0;
  closed(5, 12) = 1.0;
  // The same row space: every closed-form combination is one of the computed ones and back.
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT(off_row_space(b.map, closed.row(k)), 1e-9) << "closed-form row " << k;
    EXPECT_LT(off_row_space(closed, b.map.row(k)), 1e-9) << "computed row " << k;
  }
  // Each base parameter leads with its own independent parameter, coefficient exactly 1.
  ASSERT_EQ(b.independent.size(), 6u);
  EXPECT_EQ(b.dependent.size(), 14u);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(b.map(k, b.independent[static_cast<std::size_t>(k)]), 1.0);
  // Parameters no torque depends on (m1, MZ1, XX1 .. YZ1 and link 2's likewise) are dependent
  // with coefficient exactly 0: an identification holding them keeps them untouched.
  for (int c : {0, 3, 4, 5, 6, 7, 8, 13, 14, 15, 16, 17, 18}) {
    EXPECT_EQ(b.map.col(c).cwiseAbs().maxCoeff(), 0.0) << "column " << c;
  }
  // Written out: l1.Izz leads a row; whichever of MX1 and m2 the pivoting made dependent, the
  // row is ZZ1R minus a1 MX1R (= ZZ1 - a1 MX1) or ZZ1R itself.
  std::vector<std::string> names;
  for (const char* l : {"l1", "l2"}) {
    for (const char* p : link_param_names()) names.push_back(std::string(l) + "." + p);
  }
  for (int k = 0; k < 6; ++k) {
    const std::string t = base_parameter_text(b, k, names);
    if (b.independent[static_cast<std::size_t>(k)] == 9) {
      EXPECT_TRUE(t == "l1.Izz - 0.7 l1.mcx" || t == "l1.Izz + 0.49 l2.m") << t;
    }
  }
}

TEST(BaseParameters, FullRankAndZeroMatrices) {
  Eigen::MatrixXd a(4, 3);
  a << 1, 0, 2, 0, 3, 0, 1, 1, 1, 0, 0, 5;
  const BaseParameters b = base_parameters(a);
  EXPECT_EQ(b.rank, 3);
  EXPECT_TRUE(b.dependent.empty());
  // Every column its own base parameter: a permutation matrix.
  EXPECT_EQ((b.map.array() == 1.0).count(), 3);
  EXPECT_EQ(b.map.cwiseAbs().sum(), 3.0);
  const BaseParameters z = base_parameters(Eigen::MatrixXd::Zero(5, 4));
  EXPECT_EQ(z.rank, 0);
  EXPECT_EQ(z.dependent.size(), 4u);
}

}  // namespace
}  // namespace dteach::identification
