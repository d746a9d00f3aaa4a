// Calibration: validation messages, friction model, YAML parse / to_yaml round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "fixtures.hpp"

namespace dteach::model {
namespace {

using testing::valid_calibration;

std::string config_error(const Calibration& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

std::string input_error(const std::string& yaml) {
  try {
    (void)parse_calibration(yaml, "file 'c.yaml'");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<parsed>";
}

TEST(CalibrationValidate, ValidPasses) {
  EXPECT_EQ(config_error(valid_calibration({"a", "b"})), "<valid>");
}

TEST(CalibrationValidate, EachViolationNamesJointFieldValueAndRule) {
  struct Case {
    void (*mutate)(JointCalibration&);
    const char* message;
  };
  const Case cases[] = {
      {[](JointCalibration& j) { j.motor_inertia = 0.0; },
       "calibration joint 2 'b' motor_inertia = 0: must be a finite number > 0 [kg m^2]"},
      {[](JointCalibration& j) { j.stiffness = -1.0; },
       "calibration joint 2 'b' stiffness = -1: must be a finite number > 0 [Nm/rad]"},
      {[](JointCalibration& j) { j.damping = -0.5; },
       "calibration joint 2 'b' damping = -0.5: must be a finite number >= 0 [Nm s/rad]"},
      {[](JointCalibration& j) { j.damping = std::numeric_limits<double>::quiet_NaN(); },
       "calibration joint 2 'b' damping = nan: must be a finite number >= 0 [Nm s/rad]"},
      {[](JointCalibration& j) { j.coulomb = -1.0; },
       "calibration joint 2 'b' friction.coulomb = -1: must be a finite number >= 0 [Nm]"},
      {[](JointCalibration& j) { j.viscous = -2.0; },
       "calibration joint 2 'b' friction.viscous = -2: must be a finite number >= 0 [Nm s/rad]"},
      {[](JointCalibration& j) { j.friction_link_share = 1.5; },
       "calibration joint 2 'b' friction.link_share = 1.5: must be in [0, 1] [-]"},
      {[](JointCalibration& j) { j.friction_link_share = -0.1; },
       "calibration joint 2 'b' friction.link_share = -0.1: must be in [0, 1] [-]"},
      {[](JointCalibration& j) {
         j.stribeck_torque = 1.0;
         j.stribeck_velocity = 0.0;
       },
       "calibration joint 2 'b' friction.stribeck_velocity = 0: must be a finite number > 0 "
       "[rad/s] (when stribeck_torque != 0)"},
      {[](JointCalibration& j) {
         j.phi1 = 0.5;
         j.phi2 = 0.0;
       },
       "calibration joint 2 'b' friction.phi2 = 0: must be a finite number > 0 [s/rad] (when "
       "phi1 != 0)"},
      {[](JointCalibration& j) {
         j.phi1 = 0.5;
         j.phi2 = 5.0;
         j.coulomb = 1.0;
       },
       "calibration joint 2 'b' friction.coulomb = 1: must be 0 when phi1 != 0"},
      {[](JointCalibration& j) { j.phi1 = -0.5; },
       "calibration joint 2 'b' friction.phi1 = -0.5: must be a finite number >= 0 [Nm]"},
      {[](JointCalibration& j) {
         j.q_min = 1.0;
         j.q_max = 1.0;
       },
       "calibration joint 2 'b' limits.q_min = 1: must be < q_max = 1"},
      {[](JointCalibration& j) { j.dq_max = 0.0; },
       "calibration joint 2 'b' limits.dq_max = 0: must be a finite number > 0 [rad/s]"},
      {[](JointCalibration& j) { j.tau_max = std::numeric_limits<double>::infinity(); },
       "calibration joint 2 'b' limits.tau_max = inf: must be a finite number > 0 [Nm]"},
      {[](JointCalibration& j) { j.torque_noise = -0.01; },
       "calibration joint 2 'b' torque_noise = -0.01: must be a finite number >= 0 [Nm]"},
  };
  for (const Case& c : cases) {
    Calibration cal = valid_calibration({"a", "b", "c"});
    c.mutate(cal.joints[1]);
    EXPECT_EQ(config_error(cal), c.message);
  }
}

TEST(CalibrationValidate, JointListRules) {
  EXPECT_EQ(config_error(valid_calibration({})),
            "calibration joints: none given (model.joints is empty)");
  EXPECT_EQ(config_error(valid_calibration({"a", "a"})),
            "calibration joint 2 name = 'a': is used by an earlier joint (names must be unique)");
  EXPECT_EQ(config_error(valid_calibration({"a", ""})),
            "calibration joint 2 name = '': must not be empty");
  std::vector<std::string> many;
  for (int i = 0; i < kMaxJoints + 1; ++i) many.push_back("j" + std::to_string(i));
  EXPECT_EQ(config_error(valid_calibration(many)),
            "calibration joints: 17 given, at most 16 supported");
}

// Golden values computed independently (Python, math.exp) from the formula of Gaz et al. 2019
// with their joint 1 and joint 3 parameters.
TEST(Friction, GazSigmoidMatchesTheFormula) {
  JointCalibration j1 = testing::valid_joint("j1");
  j1.phi1 = 0.54615;
  j1.phi2 = 5.1181;
  j1.phi3 = 0.039533;
  JointCalibration j3 = testing::valid_joint("j3");
  j3.phi1 = 0.64068;
  j3.phi2 = 10.136;
  j3.phi3 = -0.04607;
  EXPECT_EQ(friction(j1, 0.0), 0.0);
  EXPECT_NEAR(friction(j1, 0.5), 0.21307575866028433, 1e-15);
  EXPECT_NEAR(friction(j1, -0.5), -0.2533470682724463, 1e-15);
  EXPECT_NEAR(friction(j1, 0.01), 0.006897786531831984, 1e-15);
  EXPECT_NEAR(friction(j1, 2.0), 0.24552671502146323, 1e-15);
  EXPECT_NEAR(friction(j3, 0.5), 0.3874343609717807, 1e-15);
  EXPECT_NEAR(friction(j3, -0.5), -0.24435783979325587, 1e-15);
  // The offset adds a constant on top of the sigmoid.
  j1.offset = 0.1;
  EXPECT_NEAR(friction(j1, 0.5), 0.31307575866028433, 1e-15);
}

// The split of docs/model.md, "Friction": link part s tau_f(dq), motor part (1 - s) tau_f(dtheta),
// checked against the golden sigmoid values above (joint 1 at 0.5 rad/s: 0.21307575866028433 Nm;
// at -0.5: -0.2533470682724463 Nm), and exactly 0 for a side without share.
TEST(Friction, LinkShareSplitsTheCurve) {
  JointCalibration j = testing::valid_joint("j1");
  j.phi1 = 0.54615;
  j.phi2 = 5.1181;
  j.phi3 = 0.039533;
  EXPECT_EQ(j.friction_link_share, 1.0);  // the default: all on the link side
  EXPECT_EQ(link_friction(j, 0.5), friction(j, 0.5));
  EXPECT_EQ(motor_friction(j, 0.5), 0.0);
  j.friction_link_share = 0.25;
  EXPECT_NEAR(link_friction(j, 0.5), 0.25 * 0.21307575866028433, 1e-15);
  EXPECT_NEAR(motor_friction(j, -0.5), 0.75 * -0.2533470682724463, 1e-15);
  j.friction_link_share = 0.0;
  EXPECT_EQ(link_friction(j, 0.5), 0.0);
  EXPECT_EQ(motor_friction(j, 0.5), friction(j, 0.5));
  // Parsed from and written to YAML.
  const Calibration p = RobotModel::panda().calibration();
  for (const auto& pj : p.joints) EXPECT_EQ(pj.friction_link_share, 1.0) << pj.name;
  Calibration c = p;
  c.joints[2].friction_link_share = 0.375;
  EXPECT_EQ(parse_calibration(to_yaml(c), "round trip").joints[2].friction_link_share, 0.375);
}

TEST(Friction, CoulombViscousStribeck) {
  JointCalibration j = testing::valid_joint("j");
  j.coulomb = 2.0;
  j.viscous = 0.5;
  j.offset = 0.1;
  j.stribeck_torque = 1.0;
  j.stribeck_velocity = 0.1;
  // (2 + 1 exp(-(0.1/0.1)^2)) + 0.5 * 0.1 + 0.1
  EXPECT_NEAR(friction(j, 0.1), 2.5178794411714422, 1e-15);
  // -(2 + exp(-4)) + 0.5 * (-0.2) + 0.1
  EXPECT_NEAR(friction(j, -0.2), -2.018315638888734, 1e-15);
  EXPECT_EQ(friction(j, 0.0), 0.1);  // sgn(0) = 0: only the offset at rest
  j.stribeck_torque = 0.0;
  j.stribeck_velocity = 0.0;  // unused without a Stribeck torque: no division by zero
  EXPECT_EQ(friction(j, 1.0), 2.0 + 0.5 + 0.1);
}

TEST(Friction, DissipatesForEveryPandaJoint) {
  // A named model: a range-for over a member of the temporary would dangle.
  const RobotModel panda = RobotModel::panda();
  for (const auto& j : panda.calibration().joints) {
    for (double v = -3.0; v <= 3.0; v += 0.01) {
      if (v != 0.0) {
        EXPECT_GT(friction(j, v) * v, 0.0) << j.name << " v=" << v;
      }
    }
  }
}

// Doubles whose shortest decimal form is long or special: the round trip must be exact.
Calibration tricky_calibration() {
  Calibration c = valid_calibration({"joint \"one\"", "back\\slash: #two", "tab\tand\nnewline"});
  c.robot = "r: {x} [y] 'z' ü";
  c.source = "";
  c.joints[0].motor_inertia = 0.1 + 0.2;
  c.joints[0].stiffness = 1.0 / 3.0;
  c.joints[0].damping = 5e-324;
  c.joints[0].offset = -0.0;
  c.joints[0].phi1 = std::nextafter(1.0, 2.0);
  c.joints[0].phi2 = 1e300;
  c.joints[0].phi3 = -1.2345678901234567e-17;
  c.joints[1].coulomb = 123456789.123456789;
  c.joints[1].viscous = 2.2250738585072014e-308;
  c.joints[1].stribeck_torque = 0.7;
  c.joints[1].stribeck_velocity = 0.015625;
  c.joints[2].q_min = -3.0718;
  c.joints[2].q_max = -0.0698;
  c.joints[2].dq_max = 2.61;
  c.joints[2].tau_max = 87;
  c.joints[2].torque_noise = 0.0;
  return c;
}

void expect_bit_equal(double a, double b, const std::string& what) {
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << what << ": " << a << " vs " << b;
}

TEST(CalibrationYaml, RoundTripIsBitExact) {
  const Calibration c = tricky_calibration();
  ASSERT_EQ(config_error(c), "<valid>");
  const std::string text = to_yaml(c);
  const Calibration back = parse_calibration(text, "round trip");
  EXPECT_EQ(back.robot, c.robot);
  EXPECT_EQ(back.source, c.source);
  ASSERT_EQ(back.joints.size(), c.joints.size());
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const JointCalibration& a = c.joints[i];
    const JointCalibration& b = back.joints[i];
    const std::string w = "joint " + std::to_string(i + 1);
    EXPECT_EQ(a.name, b.name);
    expect_bit_equal(a.motor_inertia, b.motor_inertia, w + " motor_inertia");
    expect_bit_equal(a.stiffness, b.stiffness, w + " stiffness");
    expect_bit_equal(a.damping, b.damping, w + " damping");
    expect_bit_equal(a.coulomb, b.coulomb, w + " coulomb");
    expect_bit_equal(a.viscous, b.viscous, w + " viscous");
    expect_bit_equal(a.offset, b.offset, w + " offset");
    expect_bit_equal(a.stribeck_torque, b.stribeck_torque, w + " stribeck_torque");
    expect_bit_equal(a.stribeck_velocity, b.stribeck_velocity, w + " stribeck_velocity");
    expect_bit_equal(a.phi1, b.phi1, w + " phi1");
    expect_bit_equal(a.phi2, b.phi2, w + " phi2");
    expect_bit_equal(a.phi3, b.phi3, w + " phi3");
    expect_bit_equal(a.q_min, b.q_min, w + " q_min");
    expect_bit_equal(a.q_max, b.q_max, w + " q_max");
    expect_bit_equal(a.dq_max, b.dq_max, w + " dq_max");
    expect_bit_equal(a.tau_max, b.tau_max, w + " tau_max");
    expect_bit_equal(a.torque_noise, b.torque_noise, w + " torque_noise");
  }
  EXPECT_EQ(to_yaml(back), text);
}

TEST(CalibrationYaml, ShippedPandaFileRoundTrips) {
  const Calibration c = load_calibration(DTEACH_SOURCE_DIR "/calibration/panda.yaml");
  EXPECT_EQ(to_yaml(parse_calibration(to_yaml(c), "again")), to_yaml(c));
}

const char* kMinimal = R"(model:
  robot: t
  joints:
    - name: a
      motor_inertia: 0.3
      stiffness: 1e4
      damping: 7.7
      friction: {phi1: 0.5, phi2: 5, phi3: 0.01}
      limits: {q_min: -1, q_max: 1, dq_max: 2, tau_max: 87}
      torque_noise: 0.03
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(CalibrationYaml, MinimalParsesWithDefaults) {
  const Calibration c = parse_calibration(kMinimal, "m");
  ASSERT_EQ(c.joints.size(), 1u);
  EXPECT_EQ(c.source, "");
  EXPECT_EQ(c.joints[0].stiffness, 1e4);
  EXPECT_EQ(c.joints[0].coulomb, 0.0);
  EXPECT_EQ(c.joints[0].stribeck_velocity, 0.1);  // struct default, not in the file
  EXPECT_EQ(c.joints[0].phi2, 5.0);
}

TEST(CalibrationYaml, OtherTopLevelSectionsAreIgnored) {
  const std::string text =
      std::string("recognizer:\n  c1: [8]\n  a: 0.99\nfuture:\n  anything: [1, 2]\n") + kMinimal;
  EXPECT_EQ(parse_calibration(text, "m").joints.size(), 1u);
}

TEST(CalibrationYaml, ErrorsNameFileAndKey) {
  EXPECT_EQ(input_error(replace(kMinimal, "  robot: t\n", "  robot: t\n  colour: red\n")),
            "file 'c.yaml', line 3, column 11: model.colour: unknown key (expected robot, source, joints, links, payload)");
  EXPECT_EQ(input_error(replace(kMinimal, "stiffness:", "stifness:")),
            "file 'c.yaml', line 6, column 17: model.joints[1].stifness: unknown key (expected name, motor_inertia, "
            "stiffness, damping, friction, limits, torque_noise)");
  EXPECT_EQ(input_error(replace(kMinimal, "phi3:", "phi4:")),
            "file 'c.yaml', line 8, column 44: model.joints[1].friction.phi4: unknown key (expected coulomb, viscous, "
            "offset, stribeck_torque, stribeck_velocity, phi1, phi2, phi3, link_share)");
  EXPECT_EQ(input_error(replace(kMinimal, "dq_max:", "dqmax:")),
            "file 'c.yaml', line 9, column 44: model.joints[1].limits.dqmax: unknown key (expected q_min, q_max, "
            "dq_max, tau_max)");
  EXPECT_EQ(input_error(replace(kMinimal, "      damping: 7.7\n", "")),
            "file 'c.yaml', line 4, column 7: model.joints[1]: missing 'damping'");
  EXPECT_EQ(input_error(replace(kMinimal, ", tau_max: 87", "")),
            "file 'c.yaml', line 9, column 15: model.joints[1].limits: missing 'tau_max'");
  EXPECT_EQ(input_error(replace(kMinimal, "1e4", "10 kNm")),
            "file 'c.yaml', line 6, column 18: model.joints[1].stiffness: '10 kNm' is not a number");
  EXPECT_EQ(input_error(replace(kMinimal, "1e4", "[1, 2]")),
            "file 'c.yaml', line 6, column 18: model.joints[1].stiffness: expected a number, found "
            "a list");
  EXPECT_EQ(input_error(replace(kMinimal, "      damping: 7.7\n",
                                "      damping: 7.7\n      damping: 8\n")),
            "file 'c.yaml', line 8, column 7: model.joints[1].damping: given twice");
  EXPECT_EQ(input_error(replace(kMinimal, "1e4", "-5")),
            "file 'c.yaml': calibration joint 1 'a' stiffness = -5: must be a finite number > 0 "
            "[Nm/rad]");
  EXPECT_EQ(input_error("recognizer:\n  a: 1\n"),
            "file 'c.yaml', line 1, column 1: expected a top-level 'model:' map");
  // The joint maps go to `source:` so that `joints: 3` is the first error.
  EXPECT_EQ(input_error(replace(kMinimal, "  joints:\n", "  joints: 3\n  source:\n")),
            "file 'c.yaml', line 3, column 11: model.joints: expected a list of joints, found a "
            "scalar");
  const std::string bad = input_error("model: [unclosed\n");
  EXPECT_EQ(bad.rfind("file 'c.yaml', line 2, column 1: not valid YAML: ", 0), 0u) << bad;
  EXPECT_EQ(bad.find('\n'), std::string::npos) << bad;
}

TEST(CalibrationYaml, MissingFileNamesIt) {
  try {
    (void)load_calibration("/nonexistent/x.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "file '/nonexistent/x.yaml': cannot open calibration file");
  }
}

// calibration/panda.yaml against the published numbers it claims to carry: Gaz et al. 2019
// Table IX friction (inertial-friction-gaz2019.csv) and the manufacturer's limits (README table).
TEST(PandaCalibration, CarriesThePublishedNumbers) {
  const Calibration c = load_calibration(DTEACH_SOURCE_DIR "/calibration/panda.yaml");
  ASSERT_EQ(c.joints.size(), 7u);
  EXPECT_EQ(c.robot, "panda");
  const double phi[7][3] = {{0.54615, 5.1181, 0.039533}, {0.87224, 9.0657, 0.025882},
                            {0.64068, 10.136, -0.04607}, {1.2794, 5.5903, 0.036194},
                            {0.83904, 8.3469, 0.026226}, {0.30301, 17.133, -0.021047},
                            {0.56489, 10.336, 0.0035526}};
  const double lim[7][4] = {{-2.8973, 2.8973, 2.1750, 87}, {-1.7628, 1.7628, 2.1750, 87},
                            {-2.8973, 2.8973, 2.1750, 87}, {-3.0718, -0.0698, 2.1750, 87},
                            {-2.8973, 2.8973, 2.6100, 12}, {-0.0175, 3.7525, 2.6100, 12},
                            {-2.8973, 2.8973, 2.6100, 12}};
  for (std::size_t i = 0; i < 7; ++i) {
    const JointCalibration& j = c.joints[i];
    EXPECT_EQ(j.name, "panda_joint" + std::to_string(i + 1));
    EXPECT_EQ(j.phi1, phi[i][0]);
    EXPECT_EQ(j.phi2, phi[i][1]);
    EXPECT_EQ(j.phi3, phi[i][2]);
    EXPECT_EQ(j.coulomb, 0.0);
    EXPECT_EQ(j.viscous, 0.0);
    EXPECT_EQ(j.offset, 0.0);
    EXPECT_EQ(j.q_min, lim[i][0]);
    EXPECT_EQ(j.q_max, lim[i][1]);
    EXPECT_EQ(j.dq_max, lim[i][2]);
    EXPECT_EQ(j.tau_max, lim[i][3]);
    // docs/model.md: transmission damping ratio D / (2 sqrt(K B)) in the 0.05-0.1 of harmonic
    // drives; K ~ 1e4 on joints 1-4 and a few 1e3 on 5-7; B 0.1-0.5 on the large joints.
    const double zeta = j.damping / (2.0 * std::sqrt(j.stiffness * j.motor_inertia));
    EXPECT_GE(zeta, 0.05) << j.name;
    EXPECT_LE(zeta, 0.1) << j.name;
    if (i < 4) {
      EXPECT_GE(j.stiffness, 5e3);
      EXPECT_LE(j.stiffness, 5e4);
      EXPECT_GE(j.motor_inertia, 0.1);
      EXPECT_LE(j.motor_inertia, 0.5);
    } else {
      EXPECT_GE(j.stiffness, 1e3);
      EXPECT_LT(j.stiffness, 1e4);
      EXPECT_LT(j.motor_inertia, c.joints[0].motor_inertia);
    }
    EXPECT_GT(j.torque_noise, 0.0);
    EXPECT_LT(j.torque_noise, 0.1);
  }
}

TEST(PandaCalibration, EmbeddedCopyEqualsTheFile) {
  const Calibration file = load_calibration(DTEACH_SOURCE_DIR "/calibration/panda.yaml");
  EXPECT_EQ(to_yaml(RobotModel::panda().calibration()), to_yaml(file));
}

}  // namespace
}  // namespace dteach::model
