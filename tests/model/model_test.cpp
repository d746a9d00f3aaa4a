// RobotModel from URDF: chain structure, fixed-joint merging, closed-form 2-link arm, errors.
#include "dteach/model/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <kdl/chain.hpp>
#include <random>

#include "dteach/core/error.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "fixtures.hpp"

namespace dteach::model {
namespace {

using testing::TwoLink;
using testing::valid_calibration;

constexpr double kG = 9.81;

TEST(TwoLinkArm, StructureMergesFixedJoints) {
  const RobotModel m = TwoLink{}.model();
  EXPECT_EQ(m.dof(), 2);
  EXPECT_EQ(m.chain().getNrOfSegments(), 2u);  // mount and flange merged
  EXPECT_EQ(m.link_names(), (std::vector<std::string>{"link1", "link2"}));
  EXPECT_EQ(m.link_index("link2"), 1);
  EXPECT_EQ(m.gravity(), Eigen::Vector3d(0, 0, -9.81));
  try {
    (void)m.link_index("tool");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "link 'tool' is rigidly attached to 'link2' (fixed joints are merged): use that "
                 "link, with the point in its frame");
  }
  try {
    (void)m.link_index("nope");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "link 'nope' is not a moving link of the chain (known: link1, link2)");
  }
}

// Closed forms of the planar arm (fixtures.hpp): z heights of the CoMs are
// c1 s1, l1 s1 + c2 s12, l1 s1 + l2 s12 (tool), so g = dU/dq gives
//   g1 = g [(m1 c1 + (m2 + m3) l1) cos q1 + (m2 c2 + m3 l2) cos(q1 + q2)]
//   g2 = g (m2 c2 + m3 l2) cos(q1 + q2)
// The base link's 10 kg (fixed to the world) must not appear.
TEST(TwoLinkArm, GravityEqualsClosedForm) {
  const TwoLink a;
  const RobotModel m = a.model();
  Workspace w(m);
  std::mt19937_64 rng(1);
  for (int k = 0; k < 50; ++k) {
    const JointVector q = testing::random_vector(2, 3.0, rng);
    JointVector g;
    w.gravity(q, g);
    const double c1 = std::cos(q(0)), c12 = std::cos(q(0) + q(1));
    EXPECT_NEAR(
        g(0), kG * ((a.m1 * a.c1 + (a.m2 + a.m3) * a.l1) * c1 + (a.m2 * a.c2 + a.m3 * a.l2) * c12),
        1e-12);
    EXPECT_NEAR(g(1), kG * (a.m2 * a.c2 + a.m3 * a.l2) * c12, 1e-12);
  }
}

// Planar inertia about the joint axes (y): with I_y,k the moment about a y-parallel axis through
// CoM k, and M's entries from the textbook 2-link derivation (point mass m3 at distance l2):
//   M11 = I1 + m1 c1^2 + I2 + m2 (l1^2 + c2^2 + 2 l1 c2 cos q2) + m3 (l1^2 + l2^2 + 2 l1 l2 cos q2)
//   M12 = I2 + m2 (c2^2 + l1 c2 cos q2) + m3 (l2^2 + l1 l2 cos q2)
//   M22 = I2 + m2 c2^2 + m3 l2^2
// Link 1's inertia is diagonal in a frame rotated by rpy1, so I1 = e_y' R diag(i1) R' e_y (the test
// thereby checks that the inertial rpy is honoured).
TEST(TwoLinkArm, MassMatrixEqualsClosedForm) {
  const TwoLink a;
  const RobotModel m = a.model();
  Workspace w(m);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(a.rpy1[2], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(a.rpy1[1], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(a.rpy1[0], Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Matrix3d i1 =
      r * Eigen::Vector3d(a.i1[0], a.i1[1], a.i1[2]).asDiagonal() * r.transpose();
  const double iy1 = i1(1, 1), iy2 = a.i2[1];
  std::mt19937_64 rng(2);
  for (int k = 0; k < 50; ++k) {
    const JointVector q = testing::random_vector(2, 3.0, rng);
    Eigen::MatrixXd mm;
    w.mass_matrix(q, mm);
    const double c2 = std::cos(q(1));
    const double m11 = iy1 + a.m1 * a.c1 * a.c1 + iy2 +
                       a.m2 * (a.l1 * a.l1 + a.c2 * a.c2 + 2 * a.l1 * a.c2 * c2) +
                       a.m3 * (a.l1 * a.l1 + a.l2 * a.l2 + 2 * a.l1 * a.l2 * c2);
    const double m12 =
        iy2 + a.m2 * (a.c2 * a.c2 + a.l1 * a.c2 * c2) + a.m3 * (a.l2 * a.l2 + a.l1 * a.l2 * c2);
    const double m22 = iy2 + a.m2 * a.c2 * a.c2 + a.m3 * a.l2 * a.l2;
    EXPECT_NEAR(mm(0, 0), m11, 1e-12);
    EXPECT_NEAR(mm(0, 1), m12, 1e-12);
    EXPECT_NEAR(mm(1, 0), m12, 1e-12);
    EXPECT_NEAR(mm(1, 1), m22, 1e-12);
  }
}

// Tip p = base + (l1 c1 + l2 c12, 0, l1 s1 + l2 s12). A force F at the tip is statically balanced
// by joint torques tau_i = F . dp/dq_i (virtual work):
//   tau1 = Fx (-l1 s1 - l2 s12) + Fz (l1 c1 + l2 c12),  tau2 = Fx (-l2 s12) + Fz l2 c12
// and both joints rotate about -y, so the angular rows are (0, -1, 0) in both columns.
TEST(TwoLinkArm, PositionAndTransposeJacobianEqualVirtualWork) {
  const TwoLink a;
  const RobotModel m = a.model();
  Workspace w(m);
  std::mt19937_64 rng(3);
  const Eigen::Vector3d tip_in_link2(a.l2, 0.0, 0.0);
  for (int k = 0; k < 50; ++k) {
    const JointVector q = testing::random_vector(2, 3.0, rng);
    const double s1 = std::sin(q(0)), c1 = std::cos(q(0));
    const double s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
    const Eigen::Vector3d p = w.position(q, 1, tip_in_link2);
    EXPECT_NEAR(p.x(), a.base[0] + a.l1 * c1 + a.l2 * c12, 1e-12);
    EXPECT_NEAR(p.y(), a.base[1], 1e-12);
    EXPECT_NEAR(p.z(), a.base[2] + a.l1 * s1 + a.l2 * s12, 1e-12);
    const Eigen::Vector3d elbow = w.position(q, 0, Eigen::Vector3d(a.l1, 0, 0));
    EXPECT_NEAR(elbow.x(), a.base[0] + a.l1 * c1, 1e-12);
    EXPECT_NEAR(elbow.z(), a.base[2] + a.l1 * s1, 1e-12);

    Eigen::MatrixXd j;
    w.jacobian(q, 1, tip_in_link2, j);
    ASSERT_EQ(j.rows(), 6);
    ASSERT_EQ(j.cols(), 2);
    const Eigen::Vector3d f = testing::random_vector(3, 50.0, rng);
    const Eigen::Vector2d tau = j.topRows<3>().transpose() * f;
    EXPECT_NEAR(tau(0), f.x() * (-a.l1 * s1 - a.l2 * s12) + f.z() * (a.l1 * c1 + a.l2 * c12),
                1e-10);
    EXPECT_NEAR(tau(1), f.x() * (-a.l2 * s12) + f.z() * a.l2 * c12, 1e-10);
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(j(3, c), 0.0, 1e-15);
      EXPECT_NEAR(j(4, c), -1.0, 1e-15);
      EXPECT_NEAR(j(5, c), 0.0, 1e-15);
    }
    // A point on link 1 does not move with joint 2.
    w.jacobian(q, 0, Eigen::Vector3d(a.l1, 0, 0), j);
    EXPECT_EQ(j.col(1).norm(), 0.0);
    EXPECT_NEAR(j(0, 0), -a.l1 * s1, 1e-12);
    EXPECT_NEAR(j(2, 0), a.l1 * c1, 1e-12);
  }
}

// The tool's point mass contributes J_tool' (0, 0, m3 g) to the gravity torque (its weight seen as
// an external force): ties gravity, the merged fixed frame and the Jacobian together.
TEST(TwoLinkArm, ToolMassGravityEqualsJacobianTransposeOfItsWeight) {
  TwoLink with;
  TwoLink without;
  without.with_tool = false;
  const RobotModel mw = with.model(), mo = without.model();
  Workspace ww(mw), wo(mo);
  std::mt19937_64 rng(4);
  // The tool CoM in link2's frame: (l2, 0, 0) + Rx(pi/2) (0, 0, 0.05) = (l2, -0.05, 0).
  const Eigen::Vector3d tool_com(with.l2, -0.05, 0.0);
  for (int k = 0; k < 20; ++k) {
    const JointVector q = testing::random_vector(2, 3.0, rng);
    JointVector gw, go;
    ww.gravity(q, gw);
    wo.gravity(q, go);
    Eigen::MatrixXd j;
    ww.jacobian(q, 1, tool_com, j);
    const Eigen::Vector2d expected =
        j.topRows<3>().transpose() * Eigen::Vector3d(0, 0, with.m3 * kG);
    EXPECT_NEAR((gw - go - expected).norm(), 0.0, 1e-12);
  }
}

TEST(TwoLinkArm, ContinuousJointIsSupported) {
  TwoLink a;
  a.j2_type = "continuous";
  EXPECT_EQ(a.model().dof(), 2);
}

std::string urdf_error(const std::string& xml, const std::string& base = "world",
                       const std::string& tip = "tool",
                       const Calibration& c = valid_calibration({"j1", "j2"})) {
  try {
    (void)RobotModel::from_urdf(xml, base, tip, c, "file 'arm.urdf'");
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  return "<built>";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(UrdfErrors, NotXml) {
  const std::string e = urdf_error("this is not XML <robot");
  EXPECT_EQ(e.rfind("file 'arm.urdf': not a valid URDF", 0), 0u) << e;
}

TEST(UrdfErrors, NotARobot) {
  const std::string e = urdf_error("<?xml version=\"1.0\"?><model name=\"x\"/>");
  EXPECT_EQ(e.rfind("file 'arm.urdf': not a valid URDF", 0), 0u) << e;
}

TEST(UrdfErrors, MissingLinks) {
  EXPECT_EQ(
      urdf_error(TwoLink{}.urdf(), "world", "gripper"),
      "file 'arm.urdf': tip link 'gripper' not found (links: base, link1, link2, tool, world)");
  EXPECT_EQ(
      urdf_error(TwoLink{}.urdf(), "ground", "tool"),
      "file 'arm.urdf': base link 'ground' not found (links: base, link1, link2, tool, world)");
  EXPECT_EQ(urdf_error(TwoLink{}.urdf(), "link2", "link1"),
            "file 'arm.urdf': base link 'link2' is not an ancestor of tip link 'link1'");
  EXPECT_EQ(urdf_error(TwoLink{}.urdf(), "world", "base"),
            "file 'arm.urdf': the chain 'world' -> 'base' has no revolute or continuous joint");
}

TEST(UrdfErrors, PrismaticJoint) {
  TwoLink a;
  a.j2_type = "prismatic";
  EXPECT_EQ(urdf_error(a.urdf()),
            "file 'arm.urdf': joint 'j2' is prismatic: only revolute, continuous and fixed joints "
            "are supported");
}

TEST(UrdfErrors, InconsistentInertia) {
  // Principal moments 0.015625, 0.0625, 0.2: 0.2 > 0.015625 + 0.0625 violates the triangle
  // inequality of a rigid body.
  const std::string xml = replace(TwoLink{}.urdf(), "izz=\"0.0703125\"", "izz=\"0.2\"");
  const std::string e = urdf_error(xml);
  EXPECT_EQ(e.rfind("file 'arm.urdf': link 'link1' <inertial> inertia principal moments = (", 0),
            0u)
      << e;
  EXPECT_NE(e.find(") [kg m^2]: must be >= 0 and each <= the sum of the other two (physical "
                   "consistency)"),
            std::string::npos)
      << e;
  const std::string neg =
      urdf_error(replace(TwoLink{}.urdf(), "<mass value=\"3\"", "<mass value=\"-3\""));
  EXPECT_EQ(
      neg, "file 'arm.urdf': link 'link1' <inertial> mass = -3: must be a finite number >= 0 [kg]");
}

TEST(UrdfErrors, AnInertialUrdfdomCannotReadIsRefused) {
  // urdfdom logs the error and keeps the link without its <inertial>: the link was massless, the
  // model built, and every torque from it silently wrong.
  for (const char* mass : {"abc", "3.58kg", "nan", "1e400"}) {
    const std::string e = urdf_error(replace(TwoLink{}.urdf(), "<mass value=\"3\"",
                                             std::string("<mass value=\"") + mass + "\""));
    EXPECT_EQ(e.rfind("file 'arm.urdf': not a valid URDF: ", 0), 0u) << mass << ": " << e;
  }
}

TEST(UrdfErrors, CalibrationMustNameTheMovableJointsInOrder) {
  EXPECT_EQ(urdf_error(TwoLink{}.urdf(), "world", "tool", valid_calibration({"j2", "j1"})),
            "file 'arm.urdf': calibration joint 1 is 'j2' but movable joint 1 of the chain 'world' "
            "-> 'tool' is 'j1'");
  EXPECT_EQ(urdf_error(TwoLink{}.urdf(), "world", "tool", valid_calibration({"j1"})),
            "file 'arm.urdf': 1 calibration joints but the chain 'world' -> 'tool' has 2 movable "
            "joints");
  Calibration bad = valid_calibration({"j1", "j2"});
  bad.joints[0].stiffness = 0.0;
  try {
    (void)RobotModel::from_urdf(TwoLink{}.urdf(), "world", "tool", bad, "file 'arm.urdf'");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "file 'arm.urdf': calibration joint 1 'j1' stiffness = 0: must be a finite "
                 "number > 0 [Nm/rad]");
  }
}

TEST(FromFiles, MissingFilesAreNamed) {
  try {
    (void)RobotModel::from_files("/nonexistent/r.urdf", DTEACH_SOURCE_DIR "/calibration/panda.yaml",
                                 "panda_link0", "panda_link8");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "file '/nonexistent/r.urdf': cannot open URDF file");
  }
}

TEST(FromFiles, ShippedPandaFilesEqualTheEmbeddedModel) {
  const RobotModel f = RobotModel::from_files(DTEACH_SOURCE_DIR "/calibration/panda.urdf",
                                              DTEACH_SOURCE_DIR "/calibration/panda.yaml",
                                              "panda_link0", "panda_link8");
  const RobotModel e = RobotModel::panda();
  ASSERT_EQ(f.dof(), 7);
  EXPECT_EQ(f.link_names(), e.link_names());
  Workspace wf(f), we(e);
  std::mt19937_64 rng(5);
  const JointVector q = testing::random_q(e.calibration(), rng);
  JointVector gf, ge;
  wf.gravity(q, gf);
  we.gravity(q, ge);
  EXPECT_EQ(gf, ge);
}

// The URDF's link frames equal the manufacturer's Craig frames (README table), link by link.
TEST(Panda, LinkFramesEqualTheDhTable) {
  const RobotModel m = RobotModel::panda();
  ASSERT_EQ(m.dof(), 7);
  EXPECT_EQ(m.link_names(),
            (std::vector<std::string>{"panda_link1", "panda_link2", "panda_link3", "panda_link4",
                                      "panda_link5", "panda_link6", "panda_link7"}));
  Workspace w(m);
  std::mt19937_64 rng(6);
  for (int k = 0; k < 20; ++k) {
    const JointVector q = testing::random_q(m.calibration(), rng);
    for (int i = 0; i < 8; ++i) {
      const Eigen::Isometry3d t = testing::panda_dh_frame(q, i + 1);
      // The flange (frame 8) is merged into link 7: reach it as a point of panda_link7.
      const bool flange = i == 7;
      for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, -0.2, 0.3)}) {
        const Eigen::Vector3d expected = t * p;
        const Eigen::Vector3d got = w.position(
            q, flange ? 6 : i, flange ? Eigen::Vector3d(p + Eigen::Vector3d(0, 0, 0.107)) : p);
        EXPECT_NEAR((got - expected).norm(), 0.0, 1e-12) << "frame " << i + 1;
      }
    }
  }
}

TEST(Panda, FlangeIsMergedIntoLink7) {
  const RobotModel m = RobotModel::panda();
  EXPECT_EQ(m.chain().getNrOfSegments(), 7u);
  EXPECT_THROW((void)m.link_index("panda_link8"), ConfigError);
  EXPECT_EQ(m.link_index("panda_link7"), 6);
}

}  // namespace
}  // namespace dteach::model
