#pragma once
// Shared fixtures of the model tests: a hand-computable 2-link planar arm and valid calibrations.
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dteach/model/model.hpp"

namespace dteach::model::testing {

inline JointCalibration valid_joint(const std::string& name) {
  JointCalibration j;
  j.name = name;
  j.motor_inertia = 0.3;
  j.stiffness = 1e4;
  j.damping = 7.7;
  j.q_min = -2.0;
  j.q_max = 2.0;
  j.dq_max = 2.0;
  j.tau_max = 80.0;
  j.torque_noise = 0.03;
  return j;
}

inline Calibration valid_calibration(const std::vector<std::string>& names) {
  Calibration c;
  c.robot = "test";
  c.source = "tests/model";
  for (const auto& n : names) c.joints.push_back(valid_joint(n));
  return c;
}

/// Planar 2-link arm in the vertical x-z plane (gravity -z), both joints about -y so that
/// positive q lifts the arm: link k points along (cos, 0, sin) of the summed angles.
///   world --fixed (base offset)--> base --j1--> link1 --j2 (x = l1)--> link2 --fixed--> tool
/// link1: mass m1, CoM (c1, 0, 0), inertia diag(i1) in an inertial frame rotated by rpy1.
/// link2: mass m2, CoM (c2, 0, 0), inertia diag(i2), rpy 0.
/// tool : fixed at (l2, 0, 0) in link2 with rpy (pi/2, 0, 0); point mass m3 at (0, 0, 0.05) of the
///        tool frame, i.e. (l2, -0.05, 0) in link2 (an offset along the joint axis, which changes
///        neither gravity nor the planar inertia if the rotation is applied correctly).
struct TwoLink {
  double l1 = 0.7, l2 = 0.5, c1 = 0.3, c2 = 0.2;
  double m1 = 3.0, m2 = 2.0, m3 = 0.5;
  double i1[3] = {0.015625, 0.0625,
                  0.0703125};  // principal moments in the rotated inertial frame [kg m^2]
  double rpy1[3] = {0.3, -0.2, 0.4};
  double i2[3] = {0.005, 0.02, 0.024};
  double base[3] = {0.1, 0.2, 0.5};  // world -> base offset [m]
  bool with_tool = true;
  std::string j2_type = "revolute";

  [[nodiscard]] std::string urdf() const {
    std::ostringstream o;
    o.precision(17);
    o << "<?xml version=\"1.0\"?>\n<robot name=\"two_link\">\n"
      << "  <link name=\"world\"/>\n"
      << "  <joint name=\"mount\" type=\"fixed\"><parent link=\"world\"/><child link=\"base\"/>"
      << "<origin xyz=\"" << base[0] << " " << base[1] << " " << base[2] << "\" rpy=\"0 0 0\"/>"
      << "</joint>\n"
      << "  <link name=\"base\"><inertial><origin xyz=\"0 0 0.1\"/><mass value=\"10\"/>"
      << "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" "
         "izz=\"1\"/></inertial></link>\n"
      << "  <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"link1\"/>"
      << "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/><axis xyz=\"0 -1 0\"/>"
      << "<limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/></joint>\n"
      << "  <link name=\"link1\"><inertial><origin xyz=\"" << c1 << " 0 0\" rpy=\"" << rpy1[0]
      << " " << rpy1[1] << " " << rpy1[2] << "\"/><mass value=\"" << m1 << "\"/><inertia ixx=\""
      << i1[0] << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << i1[1] << "\" iyz=\"0\" izz=\"" << i1[2]
      << "\"/></inertial></link>\n"
      << "  <joint name=\"j2\" type=\"" << j2_type << "\"><parent link=\"link1\"/>"
      << "<child link=\"link2\"/><origin xyz=\"" << l1 << " 0 0\" rpy=\"0 0 0\"/>"
      << "<axis xyz=\"0 -1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/>"
      << "</joint>\n"
      << "  <link name=\"link2\"><inertial><origin xyz=\"" << c2 << " 0 0\" rpy=\"0 0 0\"/>"
      << "<mass value=\"" << m2 << "\"/><inertia ixx=\"" << i2[0] << "\" ixy=\"0\" ixz=\"0\" iyy=\""
      << i2[1] << "\" iyz=\"0\" izz=\"" << i2[2] << "\"/></inertial></link>\n";
    if (with_tool) {
      o << "  <joint name=\"flange\" type=\"fixed\"><parent link=\"link2\"/><child link=\"tool\"/>"
        << "<origin xyz=\"" << l2 << " 0 0\" rpy=\"1.5707963267948966 0 0\"/></joint>\n"
        << "  <link name=\"tool\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"" << m3
        << "\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/>"
        << "</inertial></link>\n";
    }
    o << "</robot>\n";
    return o.str();
  }

  [[nodiscard]] RobotModel model() const {
    return RobotModel::from_urdf(urdf(), "world", with_tool ? "tool" : "link2",
                                 valid_calibration({"j1", "j2"}), "two_link.urdf");
  }
};

/// Uniformly random joint positions inside the calibration limits [rad].
inline JointVector random_q(const Calibration& c, std::mt19937_64& rng) {
  JointVector q(static_cast<Eigen::Index>(c.joints.size()));
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const auto& j = c.joints[static_cast<std::size_t>(i)];
    q(i) = std::uniform_real_distribution<double>(j.q_min, j.q_max)(rng);
  }
  return q;
}

/// Modified (Craig) DH: frame i from frame i-1 by RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
inline Eigen::Isometry3d craig(double a, double alpha, double d, double theta) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(a, 0, 0));
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, d));
  return t;
}

/// The Panda's published modified-DH table (../shared/models/panda/README.md): a_{i-1} [m],
/// alpha_{i-1} [rad], d_i [m] for joints 1-7 and the flange (row 8).
inline constexpr double kPandaDh[8][3] = {{0, 0, 0.333},
                                          {0, -1.5707963267948966, 0},
                                          {0, 1.5707963267948966, 0.316},
                                          {0.0825, 1.5707963267948966, 0},
                                          {-0.0825, -1.5707963267948966, 0.384},
                                          {0, 1.5707963267948966, 0},
                                          {0.088, 1.5707963267948966, 0},
                                          {0, 0, 0.107}};

/// Pose of Craig frame `frame` (1..8) in the base at joint positions q, from the table alone.
inline Eigen::Isometry3d panda_dh_frame(const JointVector& q, int frame) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < frame; ++i) {
    t = t * craig(kPandaDh[i][0], kPandaDh[i][1], kPandaDh[i][2], i < 7 ? q(i) : 0.0);
  }
  return t;
}

inline JointVector random_vector(Eigen::Index n, double bound, std::mt19937_64& rng) {
  JointVector v(n);
  std::uniform_real_distribution<double> u(-bound, bound);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = u(rng);
  return v;
}

}  // namespace dteach::model::testing
