// Link inertial overrides in the calibration (model.links): YAML, validation, RobotModel.
#include <gtest/gtest.h>

#include <algorithm>

#include <string>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"

namespace dteach::model {
namespace {

Calibration with_all_links(const RobotModel& m, double scale) {
  Calibration c = m.calibration();
  for (int i = 0; i < m.dof(); ++i) {
    LinkInertial l = m.link_inertial(i);
    l.mass *= scale;
    l.inertia *= scale;
    c.links.push_back(l);
  }
  return c;
}

TEST(Links, YamlRoundTripIsBitExact) {
  const RobotModel panda = RobotModel::panda();
  Calibration c = with_all_links(panda, 1.1);
  const Calibration back = parse_calibration(to_yaml(c), "round trip");
  ASSERT_EQ(back.links.size(), c.links.size());
  for (std::size_t i = 0; i < c.links.size(); ++i) {
    EXPECT_EQ(back.links[i].name, c.links[i].name);
    EXPECT_EQ(back.links[i].mass, c.links[i].mass);
    EXPECT_EQ(back.links[i].com, c.links[i].com);
    EXPECT_EQ(back.links[i].inertia, c.links[i].inertia);
  }
  EXPECT_EQ(to_yaml(back), to_yaml(c));
}

// tau = Y(q, dq, ddq) pi is linear in the inertial parameters: scaling every mass and every
// inertia about the CoM by 2 (CoMs kept) scales pi, hence g(q) and M(q), by exactly 2. The same
// values as the URDF's reproduce the URDF model; an empty links list restores it.
TEST(Links, OverridesReachTheDynamics) {
  const RobotModel panda = RobotModel::panda();
  const RobotModel same = panda.with_calibration(with_all_links(panda, 1.0));
  const RobotModel twice = panda.with_calibration(with_all_links(panda, 2.0));
  const RobotModel back = twice.with_calibration(panda.calibration());
  Workspace w0(panda), w1(same), w2(twice), w3(back);
  JointVector q(7);
  q << 0.1, -0.7, 0.3, -2.0, 0.4, 1.7, 0.2;
  JointVector g0, g1, g2, g3;
  Eigen::MatrixXd m0, m2;
  w0.gravity(q, g0);
  w1.gravity(q, g1);
  w2.gravity(q, g2);
  w3.gravity(q, g3);
  w0.mass_matrix(q, m0);
  w2.mass_matrix(q, m2);
  EXPECT_LT((g1 - g0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((g2 - 2.0 * g0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((m2 - 2.0 * m0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(g3, g0);
  EXPECT_NEAR(twice.link_inertial(3).mass, 2.0 * panda.link_inertial(3).mass, 1e-14);
}

std::string config_error(const Calibration& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(Links, ValidationNamesLinkFieldAndRule) {
  const RobotModel panda = RobotModel::panda();
  Calibration c = with_all_links(panda, 1.0);
  EXPECT_EQ(config_error(c), "<valid>");
  Calibration bad_mass = c;
  bad_mass.links[2].mass = -1.0;
  EXPECT_EQ(config_error(bad_mass),
            "calibration link 3 'panda_link3' mass = -1: must be a finite number > 0 [kg]");
  Calibration triangle = c;
  triangle.links[1].inertia = Eigen::Vector3d(0.01, 0.01, 0.05).asDiagonal();
  // diag(0.01, 0.01, 0.05): 0.05 > 0.01 + 0.01, a triangle inequality no rigid body breaks.
  EXPECT_EQ(config_error(triangle),
            "calibration link 2 'panda_link2' inertia principal moments = (0.01, 0.01, 0.05) "
            "[kg m^2]: must be >= 0 and each <= the sum of the other two (physical consistency)");
  Calibration lopsided = c;
  lopsided.links[0].inertia(0, 1) = 1e-3;  // ixy without its mirror iyx
  EXPECT_EQ(config_error(lopsided),
            "calibration link 1 'panda_link1' inertia.ixy = 0.001: the inertia must be symmetric");
  Calibration twice = c;
  twice.links[1].name = "panda_link1";
  EXPECT_EQ(
      config_error(twice),
      "calibration link 2 name = 'panda_link1': is used by an earlier link (each link at most "
      "once)");
  Calibration unknown = c;
  unknown.links[0].name = "panda_link8";
  try {
    (void)panda.with_calibration(unknown, "file 'x.yaml'");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "file 'x.yaml': calibration link 1 'panda_link8' is not a moving link"),
              std::string::npos)
        << e.what();
  }
}

TEST(Links, YamlErrorsNameTheKey) {
  const std::string base = to_yaml(RobotModel::panda().calibration());
  const std::string text = base +
                           "  links:\n    - name: panda_link1\n      mass: 1\n      com: [0, 0]\n"
                           "      inertia: {ixx: 1, ixy: 0, ixz: 0, iyy: 1, iyz: 0, izz: 1}\n";
  try {
    (void)parse_calibration(text, "file 'c.yaml'");
    FAIL();
  } catch (const InputError& e) {
    // The com list is on the 4th line after the base document, after "      com: ".
    const auto line = std::count(base.begin(), base.end(), '\n') + 4;
    EXPECT_EQ(std::string(e.what()),
              "file 'c.yaml', line " + std::to_string(line) +
                  ", column 12: model.links[1].com: expected [x, y, z] [m], found 2 numbers");
  }
}

}  // namespace
}  // namespace dteach::model
