// The payload on the flange (model.payload, Payload, the franka-hand preset): YAML, validation,
// and its dynamics against an independent computation (Orocos KDL with the payload as one more,
// fixed, segment at the flange).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>
#include <random>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/recursive.hpp"
#include "fixtures.hpp"

namespace dteach::model {
namespace {

using testing::random_q;
using testing::random_vector;
using testing::TwoLink;

/// Independent reference: KDL's solvers on the model's chain (which carries no payload) extended
/// by a fixed segment whose tip is the flange (the pose RobotModel::flange() must equal, checked
/// separately) and whose inertia is the payload's, given about its CoM in that tip frame exactly as
/// KDL's RigidBodyInertia takes it.
struct KdlWithPayload {
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainDynParam> dyn;
  std::unique_ptr<KDL::ChainIdSolver_RNE> rne;

  KdlWithPayload(const RobotModel& m, const Payload& p, const KDL::Frame& flange) {
    chain = m.chain();
    const Eigen::Matrix3d& i = p.inertia;
    chain.addSegment(KDL::Segment(
        "payload", KDL::Joint(KDL::Joint::None), flange,
        KDL::RigidBodyInertia(p.mass, KDL::Vector(p.com(0), p.com(1), p.com(2)),
                              KDL::RotationalInertia(i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2),
                                                     i(1, 2)))));
    const Eigen::Vector3d g = m.gravity();
    dyn = std::make_unique<KDL::ChainDynParam>(chain, KDL::Vector(g(0), g(1), g(2)));
    rne = std::make_unique<KDL::ChainIdSolver_RNE>(chain, KDL::Vector(g(0), g(1), g(2)));
  }
  JointVector gravity(const JointVector& q) {
    const auto n = static_cast<unsigned>(q.size());
    KDL::JntArray jq(n), out(n);
    jq.data = q;
    dyn->JntToGravity(jq, out);
    return out.data;
  }
  Eigen::MatrixXd mass(const JointVector& q) {
    KDL::JntArray jq(static_cast<unsigned>(q.size()));
    jq.data = q;
    KDL::JntSpaceInertiaMatrix m(static_cast<int>(q.size()));
    dyn->JntToMass(jq, m);
    return m.data;
  }
  JointVector inverse(const JointVector& q, const JointVector& dq, const JointVector& ddq) {
    const auto n = static_cast<unsigned>(q.size());
    KDL::JntArray jq(n), jdq(n), jddq(n), out(n);
    jq.data = q;
    jdq.data = dq;
    jddq.data = ddq;
    const KDL::Wrenches none(chain.getNrOfSegments(), KDL::Wrench::Zero());
    rne->CartToJnt(jq, jdq, jddq, none, out);
    return out.data;
  }
};

RobotModel with(const RobotModel& m, const Payload& p) {
  Calibration c = m.calibration();
  c.payload = p;
  return m.with_calibration(c);
}

/// A payload with every kind of term: off-axis CoM and a full, physically consistent tensor.
Payload tilted_payload() {
  Payload p;
  p.name = "test";
  p.mass = 1.3;
  p.com = Eigen::Vector3d(0.02, -0.035, 0.06);
  p.inertia << 0.004, 0.0007, -0.0004, 0.0007, 0.0035, 0.0009, -0.0004, 0.0009, 0.003;
  return p;
}

void expect_matches_kdl(const RobotModel& bare, const Payload& p, const KDL::Frame& flange,
                        std::uint64_t seed) {
  const RobotModel loaded = with(bare, p);
  KdlWithPayload ref(bare, p, flange);
  RecursiveDynamics rd(loaded);
  std::mt19937_64 rng(seed);
  double worst_g = 0.0, worst_m = 0.0, worst_id = 0.0;
  for (int k = 0; k < 100; ++k) {
    const JointVector q = random_q(loaded.calibration(), rng);
    const JointVector dq = random_vector(q.size(), 2.5, rng);
    const JointVector ddq = random_vector(q.size(), 15.0, rng);
    JointVector g, tau;
    Eigen::MatrixXd m;
    rd.gravity(q, g);
    rd.mass_matrix(q, m);
    rd.inverse_dynamics(q, dq, ddq, tau);
    worst_g = std::max(worst_g, (g - ref.gravity(q)).cwiseAbs().maxCoeff());
    worst_m = std::max(worst_m, (m - ref.mass(q)).cwiseAbs().maxCoeff());
    worst_id = std::max(worst_id, (tau - ref.inverse(q, dq, ddq)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_g, 1e-9) << "g(q) [Nm]";
  EXPECT_LT(worst_m, 1e-9) << "M(q) [kg m^2]";
  EXPECT_LT(worst_id, 1e-9) << "M ddq + C dq + g [Nm]";
}

TEST(Payload, PandaFlangeIsLink8) {
  // The published DH table's flange row: d = 0.107 m along z7, no rotation.
  const Eigen::Isometry3d f = RobotModel::panda().flange();
  EXPECT_TRUE(f.linear().isIdentity(0.0));
  EXPECT_EQ(f.translation(), Eigen::Vector3d(0.0, 0.0, 0.107));
}

TEST(Payload, FrankaHandOnThePandaMatchesKdl) {
  const RobotModel panda = RobotModel::panda();
  expect_matches_kdl(panda, *payload_preset("franka-hand"), KDL::Frame(KDL::Vector(0, 0, 0.107)),
                     1);
  expect_matches_kdl(panda, tilted_payload(), KDL::Frame(KDL::Vector(0, 0, 0.107)), 2);
}

TEST(Payload, RotatedFlangeMatchesKdl) {
  // The two-link arm's tool frame is rotated by rpy (pi/2, 0, 0) at (l2, 0, 0) of link 2: the
  // payload's CoM and inertia axes must be turned into link 2's frame.
  const TwoLink arm;
  const RobotModel m = arm.model();
  const KDL::Frame flange(KDL::Rotation::RPY(1.5707963267948966, 0, 0), KDL::Vector(arm.l2, 0, 0));
  const Eigen::Isometry3d f = m.flange();
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(f.translation()(r), flange.p(r), 1e-15);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f.linear()(r, c), flange.M(r, c), 1e-15);
  }
  expect_matches_kdl(m, tilted_payload(), flange, 3);
}

TEST(Payload, HandOnTheStretchedArm) {
  // By hand, independent of any dynamics code: with the arm stretched horizontally, the hand adds
  // m g d to joint 2's gravity torque, d the horizontal distance of its CoM from joint 2's
  // (horizontal) axis, which differs from the flange point's by at most |com| < 0.032 m.
  const RobotModel panda = RobotModel::panda();
  const RobotModel hand = with(panda, *payload_preset("franka-hand"));
  RecursiveDynamics r0(panda), r1(hand);
  JointVector q(7);
  q << 0, 1.5707963267948966, 0, -0.0698, 0, 1.5707963267948966, 0;
  JointVector g0, g1;
  r0.gravity(q, g0);
  r1.gravity(q, g1);
  const Eigen::Vector3d flange = r1.position(q, 6, Eigen::Vector3d(0, 0, 0.107));
  const Eigen::Vector3d joint2 = r1.position(q, 1, Eigen::Vector3d::Zero());
  const double lever = std::hypot(flange.x() - joint2.x(), flange.y() - joint2.y());
  // Same sign as the arm's own load on joint 2 (-49 Nm stretched, docs/model.md), magnitude
  // m g lever within the CoM offset (|com| < 0.032 m).
  const double extra = g1(1) - g0(1);
  EXPECT_LT(extra, 0.0);
  EXPECT_NEAR(std::abs(extra), 0.73 * 9.81 * lever, 0.73 * 9.81 * 0.032);
  EXPECT_NEAR(g1(0), 0.0, 1e-12);  // joint 1's axis is vertical: no gravity either way
}

TEST(Payload, NoPayloadLeavesTheDynamicsBitIdentical) {
  const RobotModel panda = RobotModel::panda();
  const RobotModel again = panda.with_calibration(panda.calibration());
  RecursiveDynamics a(panda), b(again);
  JointVector q(7), dq(7), ha, hb;
  q << 0.1, -0.7, 0.3, -2.0, 0.4, 1.7, 0.2;
  dq << 0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6;
  a.bias(q, dq, ha);
  b.bias(q, dq, hb);
  EXPECT_EQ(ha, hb);
}

TEST(Payload, WithPayloadOfZeroMassIsTheLink) {
  LinkInertial l;
  l.mass = 2.0;
  l.com = Eigen::Vector3d(0.1, -0.2, 0.05);
  l.inertia = Eigen::Vector3d(0.01, 0.02, 0.025).asDiagonal();
  const LinkInertial same = with_payload(l, Payload{}, Eigen::Isometry3d::Identity());
  EXPECT_EQ(same.mass, 2.0);
  EXPECT_LT((same.com - l.com).norm(), 1e-16);
  EXPECT_LT((same.inertia - l.inertia).cwiseAbs().maxCoeff(), 1e-17);
}

// ---------------------------------------------------------------------------------- YAML

std::string panda_yaml_with(const std::string& payload_lines) {
  return to_yaml(RobotModel::panda().calibration()) + payload_lines;
}

TEST(PayloadYaml, CalibrationRoundTripIsBitExact) {
  Calibration c = RobotModel::panda().calibration();
  c.payload = tilted_payload();
  const std::string text = to_yaml(c);
  const Calibration back = parse_calibration(text, "round trip");
  ASSERT_TRUE(back.payload);
  EXPECT_EQ(back.payload->name, "test");
  EXPECT_EQ(back.payload->mass, c.payload->mass);
  EXPECT_EQ(back.payload->com, c.payload->com);
  EXPECT_EQ(back.payload->inertia, c.payload->inertia);
  EXPECT_EQ(to_yaml(back), text);
  // Without a payload the file has no payload section (every older output stays as it was).
  EXPECT_EQ(to_yaml(RobotModel::panda().calibration()).find("payload"), std::string::npos);
}

TEST(PayloadYaml, MinimalSectionIsAPointMass) {
  const Calibration c =
      parse_calibration(panda_yaml_with("  payload: {mass: 0.5, com: [0, 0, 0.1]}\n"), "t");
  ASSERT_TRUE(c.payload);
  EXPECT_EQ(c.payload->mass, 0.5);
  EXPECT_EQ(c.payload->com, Eigen::Vector3d(0, 0, 0.1));
  EXPECT_TRUE(c.payload->inertia.isZero(0.0));
  EXPECT_TRUE(c.payload->name.empty());
}

TEST(PayloadYaml, ShippedFileIsThePreset) {
  const Payload file =
      load_payload(std::filesystem::path(DTEACH_SOURCE_DIR) / "calibration/payloads/franka-hand.yaml");
  const Payload preset = *payload_preset("franka-hand");
  EXPECT_EQ(file.name, preset.name);
  EXPECT_EQ(file.mass, preset.mass);
  EXPECT_EQ(file.com, preset.com);
  EXPECT_EQ(file.inertia, preset.inertia);
  // Independently: franka_description's hand values (panda_hand frame) turned by -pi/4 about z.
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d i_hand = Eigen::Vector3d(0.001, 0.0025, 0.0017).asDiagonal();
  EXPECT_LT((preset.com - rz * Eigen::Vector3d(-0.01, 0, 0.03)).norm(), 1e-17);
  EXPECT_LT((preset.inertia - rz * i_hand * rz.transpose()).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_EQ(preset.mass, 0.73);
  EXPECT_FALSE(payload_preset("franka_hand"));
  EXPECT_EQ(parse_payload(to_yaml(preset), "round trip").com, preset.com);
}

void expect_error(const std::string& payload_lines, const std::string& message) {
  try {
    (void)parse_calibration(panda_yaml_with(payload_lines), "file 'c.yaml'");
    ADD_FAILURE() << "accepted: " << payload_lines;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos)
        << e.what() << "\nexpected: " << message;
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST(PayloadYaml, BadInputNamesTheField) {
  expect_error("  payload: {mass: -0.2, com: [0, 0, 0]}\n",
               "payload mass = -0.2: must be a finite number >= 0 [kg]");
  expect_error("  payload: {name: tool, mass: 1, com: [0, 0]}\n",
               "model.payload.com: expected [x, y, z] [m], found 2 numbers");
  expect_error("  payload: {mass: 1}\n", "model.payload: missing 'com'");
  expect_error("  payload: {mass: 1, com: [0, 0, 0], cog: 1}\n",
               "model.payload.cog: unknown key");
  expect_error("  payload: {mass: 1, com: [0, 0, 0], inertia: {ixx: 0.1}}\n",
               "model.payload.inertia: missing 'ixy' (give all six or omit inertia)");
  expect_error(
      "  payload: {name: rod, mass: 1, com: [0, 0, 0], inertia: {ixx: 0.1, ixy: 0, ixz: 0, "
      "iyy: 0.01, iyz: 0, izz: 0.01}}\n",
      "payload 'rod' inertia principal moments = (0.01, 0.01, 0.1) [kg m^2]: must be >= 0 and "
      "each <= the sum of the other two");
  expect_error("  payload: {mass: 1, com: [0, 0, .nan]}\n", "model.payload.com");
}

TEST(PayloadYaml, PayloadFileErrors) {
  try {
    (void)parse_payload("mass: 1\n", "file 'p.yaml'");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected a top-level 'payload:' map"), std::string::npos)
        << e.what();
  }
  try {
    (void)parse_payload("payload: {mass: 1, com: [0, 0, 1e400]}\n", "file 'p.yaml'");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("file 'p.yaml'"), std::string::npos) << e.what();
  }
}

TEST(PayloadYaml, ValidateRefusalsAreAtTheFieldsLine) {
  // Like every other YAML error: "<file>, line L, column C: ..." at the refused value, counted by
  // hand from the texts below (1-based, the value's first character).
  const auto message = [](const std::string& text) {
    try {
      (void)parse_payload(text, "file 'p.yaml'");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("payload:\n  name: grip\n  mass: -1\n  com: [0, 0, 0]\n"),
            "file 'p.yaml', line 3, column 9: payload 'grip' mass = -1: must be a finite "
            "number >= 0 [kg]");
  // Principal moments (0.01, 0.01, 0.1): 0.1 > 0.01 + 0.01, located at the inertia map.
  EXPECT_EQ(message("payload:\n  mass: 1\n  com: [0, 0, 0]\n"
                    "  inertia: {ixx: 0.1, ixy: 0, ixz: 0, iyy: 0.01, iyz: 0, izz: 0.01}\n"),
            "file 'p.yaml', line 4, column 12: payload inertia principal moments = (0.01, 0.01, "
            "0.1) [kg m^2]: must be >= 0 and each <= the sum of the other two (physical "
            "consistency)");
  // The calibration's model.payload section: the same rule; the mass is the third line after
  // the calibration's own lines.
  const std::string cal = to_yaml(RobotModel::panda().calibration());
  const auto line = std::count(cal.begin(), cal.end(), '\n') + 3;
  try {
    (void)parse_calibration(cal + "  payload:\n    com: [0, 0, 0]\n    mass: -0.5\n",
                            "file 'c.yaml'");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "file 'c.yaml', line " + std::to_string(line) +
                                         ", column 11: payload mass = -0.5: must be a finite "
                                         "number >= 0 [kg]");
  }
}

}  // namespace
}  // namespace dteach::model
