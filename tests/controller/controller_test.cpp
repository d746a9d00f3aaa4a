// Controller laws against hand-computed values (the arithmetic is written next to each
// expectation), mode switching, the e-stop and its hand-over, parameter validation and YAML.
#include "dteach/controller/controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"

// ---- allocation counter: malloc interposed in this test binary (glibc), counting only while
// armed, so step() can be shown not to allocate (Eigen and operator new both go through malloc).
// Off under AddressSanitizer, which owns malloc and free itself.
#include "../common/alloc_counter.hpp"

namespace dteach::controller {
namespace {

JointVector vec(std::initializer_list<double> v) {
  JointVector out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

// Two joints with round numbers, so every expected value below is hand-computable.
Params two_joint_params() {
  Params p;
  p.kp_position = vec({100, 50});
  p.kp_compliant = vec({10, 5});
  p.kd = vec({4, 2});
  p.k_torque = vec({2, 1});
  p.k_velocity = vec({0.5, 0.25});
  p.tau_max = vec({40, 20});
  p.estop_speed = 0.01;
  p.estop_band = 0.2;
  return p;
}

Input base_input() {
  Input in;
  in.q = vec({0.1, -0.2});
  in.dq = vec({0.5, -1.0});
  in.theta = vec({0.1, -0.2});
  in.dtheta = vec({0.6, -1.2});
  in.tau_J = vec({3, -1});
  in.g = vec({5, 2});
  in.tau_f = vec({0.3, -0.1});
  in.q_set = vec({0.2, -0.1});
  in.dq_set = vec({0.0, 0.5});
  return in;
}

constexpr double kTol = 1e-12;

TEST(Controller, PositionModeIsPdWithGravityThenTorqueLoop) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::position);
  // Joint 1: tau_d = g + Kp (q_set - q) + Kd (dq_set - dq) = 5 + 100*0.1 + 4*(0 - 0.5) = 13.
  //          tau_m = tau_d + kT (tau_d - tau_J) - kv dtheta + tau_f = 13 + 2*10 - 0.3 + 0.3 = 33.
  EXPECT_NEAR(out.tau_J_des[0], 13.0, kTol);
  EXPECT_NEAR(out.tau_m[0], 33.0, kTol);
  // Joint 2: tau_d = 2 + 50*0.1 + 2*(0.5 + 1.0) = 10;
  //          tau_m = 10 + 1*(10 + 1) + 0.25*1.2 - 0.1 = 21.2, saturated to tau_max = 20.
  EXPECT_NEAR(out.tau_J_des[1], 10.0, kTol);
  EXPECT_EQ(out.tau_m[1], 20.0);
}

TEST(Controller, EmptyFrictionMeansNoCompensation) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.tau_f.resize(0);
  c.step(in, out);
  EXPECT_NEAR(out.tau_m[0], 33.0 - 0.3, kTol);  // the 0.3 Nm friction term of the test above
}

TEST(Controller, CompliantCapturesEquilibriumOnEntryAndIgnoresSetPoint) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  c.step(in, out);  // position
  in.mode = Mode::compliant;
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::compliant);
  EXPECT_EQ(c.state().q_eq, in.q);
  // At the captured equilibrium only damping and gravity remain: tau_d = g - Kd dq.
  EXPECT_NEAR(out.tau_J_des[0], 5.0 - 4.0 * 0.5, kTol);  // 3
  EXPECT_NEAR(out.tau_J_des[1], 2.0 + 2.0 * 1.0, kTol);  // 4

  // Displaced by a push, with a different set point: the spring pulls back to q_eq, not q_set.
  in.q = vec({0.3, -0.5});
  in.q_set = vec({-1.0, 2.0});
  in.dq_set = vec({3.0, 3.0});
  c.step(in, out);
  EXPECT_EQ(c.state().q_eq, vec({0.1, -0.2}));
  // Joint 1: tau_d = 5 + 10*(0.1 - 0.3) - 4*0.5 = 1; tau_m = 1 + 2*(1 - 3) - 0.3 + 0.3 = -3.
  EXPECT_NEAR(out.tau_J_des[0], 1.0, kTol);
  EXPECT_NEAR(out.tau_m[0], -3.0, kTol);
  // Joint 2: tau_d = 2 + 5*(-0.2 + 0.5) + 2*1 = 5.5; tau_m = 5.5 + 1*(5.5 + 1) + 0.3 - 0.1 = 12.2.
  EXPECT_NEAR(out.tau_J_des[1], 5.5, kTol);
  EXPECT_NEAR(out.tau_m[1], 12.2, kTol);

  // Leaving and re-entering compliant captures the new position.
  in.mode = Mode::position;
  c.step(in, out);
  in.mode = Mode::compliant;
  c.step(in, out);
  EXPECT_EQ(c.state().q_eq, vec({0.3, -0.5}));
}

TEST(Controller, ForceFreeHasNoStiffnessAndNoOuterDamping) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.mode = Mode::force_free;
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::force_free);
  // tau_d = g; joint 1: tau_m = 5 + 2*(5 - 3) - 0.5*0.6 + 0.3 = 9;
  //           joint 2: tau_m = 2 + 1*(2 + 1) + 0.25*1.2 - 0.1 = 5.2.
  EXPECT_NEAR(out.tau_J_des[0], 5.0, kTol);
  EXPECT_NEAR(out.tau_J_des[1], 2.0, kTol);
  EXPECT_NEAR(out.tau_m[0], 9.0, kTol);
  EXPECT_NEAR(out.tau_m[1], 5.2, kTol);
  // Position, link velocity and set point have no effect: only the inner loop's motor damping.
  const JointVector before = out.tau_m;
  in.q = vec({1.5, -1.5});
  in.dq = vec({2.0, 2.0});
  in.q_set = vec({-2.0, 2.0});
  in.dq_set = vec({-1.0, 1.0});
  c.step(in, out);
  EXPECT_NEAR((out.tau_m - before).cwiseAbs().maxCoeff(), 0.0, kTol);
  in.dtheta = vec({1.6, -1.2});  // +1 rad/s on joint 1 costs k_velocity = 0.5 Nm
  c.step(in, out);
  EXPECT_NEAR(out.tau_m[0], 9.0 - 0.5, kTol);
}

TEST(Controller, SaturatesEveryModeToTauMax) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.q_set = vec({10.0, -10.0});  // 100*9.9 and 50*9.8 Nm of demand
  c.step(in, out);
  EXPECT_EQ(out.tau_m[0], 40.0);
  EXPECT_EQ(out.tau_m[1], -20.0);
  in.mode = Mode::force_free;
  in.g = vec({-500.0, 500.0});
  c.step(in, out);
  EXPECT_EQ(out.tau_m[0], -40.0);
  EXPECT_EQ(out.tau_m[1], 20.0);
}

TEST(Controller, EmergencyStopOpposesVelocityWithTauMax) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.mode = Mode::emergency_stop;
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::emergency_stop);
  EXPECT_FALSE(c.state().estop_done);
  // |dtheta| = (0.6, 1.2) >= estop_band: -tau_max sign(dtheta), whatever the set point or gravity.
  EXPECT_EQ(out.tau_m[0], -40.0);
  EXPECT_EQ(out.tau_m[1], 20.0);
  EXPECT_EQ(out.tau_J_des, out.tau_m);
  // The sign is the motor's: a link swinging back through the elastic transmission while the
  // motor still runs forward does not flip the braking torque.
  in.dq = vec({-0.3, 0.4});
  c.step(in, out);
  EXPECT_EQ(out.tau_m[0], -40.0);
  EXPECT_EQ(out.tau_m[1], 20.0);

  // Inside the band the sign is dtheta / band and gravity is blended in by (1 - |s|):
  // joint 1: s = 0.05/0.2 = 0.25, tau = 0.75*5 - 40*0.25 = -6.25;
  // joint 2: s = -0.1/0.2 = -0.5, tau = 0.5*2 + 20*0.5 = 11. ||dq|| = 0.5 > estop_speed.
  in.dtheta = vec({0.05, -0.1});
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::emergency_stop);
  EXPECT_NEAR(out.tau_m[0], -6.25, kTol);
  EXPECT_NEAR(out.tau_m[1], 11.0, kTol);
  // A stopped motor holds gravity exactly.
  in.dtheta = vec({0.0, 0.0});
  c.step(in, out);
  EXPECT_EQ(out.tau_m, in.g);
}

TEST(Controller, EmergencyStopNeverAddsEnergyBeyondGravity) {
  // For |g| <= tau_max the e-stop's torque net of gravity, tau_m - g, never has the sign of the
  // motor velocity (it only removes kinetic energy) and |tau_m| <= tau_max.
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.mode = Mode::emergency_stop;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  in.dq = vec({1.0, 1.0});  // no hand-over
  for (int k = 0; k < 2000; ++k) {
    in.dtheta = vec({v(rng), v(rng)});
    in.g = vec({40.0 * v(rng), 20.0 * v(rng)});
    c.step(in, out);
    ASSERT_EQ(out.mode, Mode::emergency_stop);
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE((out.tau_m[i] - in.g[i]) * in.dtheta[i], 1e-12);
      EXPECT_LE(std::abs(out.tau_m[i]), c.params().tau_max[i]);
      if (std::abs(in.dtheta[i]) >= 0.2) {
        EXPECT_EQ(out.tau_m[i], -std::copysign(c.params().tau_max[i], in.dtheta[i]));
      }
    }
  }
}

TEST(Controller, EmergencyStopHandsOverToCompliantBelowEstopSpeed) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.mode = Mode::emergency_stop;
  c.step(in, out);
  ASSERT_EQ(out.mode, Mode::emergency_stop);
  // Link speed ||dq|| = 0.00707 < 0.01 (the motors may still move): hand over in this very
  // period, equilibrium = q now.
  in.q = vec({0.4, -0.7});
  in.dq = vec({0.005, 0.005});
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::compliant);
  EXPECT_EQ(c.state().mode, Mode::compliant);
  EXPECT_EQ(c.state().commanded, Mode::emergency_stop);
  EXPECT_TRUE(c.state().estop_done);
  EXPECT_EQ(c.state().q_eq, vec({0.4, -0.7}));
  // Compliant law at q = q_eq: tau_d = g - Kd dq = (5 - 4*0.005, 2 - 2*0.005).
  EXPECT_NEAR(out.tau_J_des[0], 4.98, kTol);
  EXPECT_NEAR(out.tau_J_des[1], 1.99, kTol);

  // The held e-stop command does not re-arm it: pushed at 1 rad/s, the arm stays compliant and
  // the spring pulls it back to where it stopped (Kp_c * 0.1 = 1 Nm on joint 1).
  in.q = vec({0.5, -0.7});
  in.dq = vec({1.0, 0.0});
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::compliant);
  EXPECT_NEAR(out.tau_J_des[0], 5.0 - 10.0 * 0.1 - 4.0 * 1.0, kTol);

  // Acknowledging the hand-over by commanding compliant keeps that equilibrium.
  in.mode = Mode::compliant;
  c.step(in, out);
  EXPECT_EQ(c.state().q_eq, vec({0.4, -0.7}));
  EXPECT_FALSE(c.state().estop_done);

  // A new e-stop command re-arms it.
  in.mode = Mode::emergency_stop;
  c.step(in, out);
  EXPECT_EQ(out.mode, Mode::emergency_stop);
  EXPECT_EQ(out.tau_m[0], -40.0);
}

TEST(Controller, ResetReturnsToPositionMode) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  in.mode = Mode::compliant;
  c.step(in, out);
  c.reset(vec({1.0, 2.0}));
  EXPECT_EQ(c.state().mode, Mode::position);
  EXPECT_EQ(c.state().commanded, Mode::position);
  EXPECT_EQ(c.state().q_eq, vec({1.0, 2.0}));
  // compliant is a new command again after reset, so q_eq is captured from q.
  c.step(in, out);
  EXPECT_EQ(c.state().q_eq, in.q);
}

#if defined(DTEACH_COUNTS_ALLOCS)
TEST(Controller, StepDoesNotAllocateOnceSized) {
  Controller c(two_joint_params(), 2);
  Output out;
  Input in = base_input();
  c.step(in, out);  // sizes the outputs
  // The counter sees Eigen's allocations (else the zero below would prove nothing).
  long allocs_before = test::allocations();
  JointVector probe = JointVector::Random(64);
  ASSERT_GT(test::allocations() - allocs_before, 0) << probe.sum();
  const Mode modes[] = {Mode::position, Mode::compliant, Mode::force_free, Mode::emergency_stop};
  allocs_before = test::allocations();
  for (int k = 0; k < 100; ++k) {
    in.mode = modes[k % 4];
    in.dq[0] = (k % 7 == 0) ? 0.001 : 0.5;
    c.step(in, out);
  }
  EXPECT_EQ(test::allocations() - allocs_before, 0);
}
#endif

// ---------------------------------------------------------------- Params

std::string config_error(const Params& p, int dof) {
  try {
    p.validate(dof);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(Params, ValidationNamesFieldJointValueAndRule) {
  Params p = two_joint_params();
  EXPECT_EQ(config_error(p, 2), "<valid>");
  EXPECT_EQ(config_error(p, 3),
            "controller parameter kp_position: has 2 entries but the robot has 3 joints");
  EXPECT_EQ(config_error(p, 0), "controller dof = 0: must be in [1, 16]");
  p.kd = vec({4});
  EXPECT_EQ(config_error(p, 2),
            "controller parameter kd: has 1 entries but the robot has 2 joints");
  p = two_joint_params();
  p.kp_compliant[1] = 0.0;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter kp_compliant[2] = 0: must be a finite number > 0");
  p = two_joint_params();
  p.kp_compliant[0] = 150.0;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter kp_compliant[1] = 150: must be <= kp_position[1] = 100 "
            "(compliant is the softer mode)");
  p = two_joint_params();
  p.kp_position[0] = std::nan("");
  EXPECT_EQ(config_error(p, 2),
            "controller parameter kp_position[1] = nan: must be a finite number > 0");
  p = two_joint_params();
  p.kd[1] = -1.5;
  EXPECT_EQ(config_error(p, 2), "controller parameter kd[2] = -1.5: must be a finite number >= 0");
  p = two_joint_params();
  p.k_torque[0] = -0.5;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter k_torque[1] = -0.5: must be a finite number >= 0");
  p = two_joint_params();
  p.k_velocity[1] = INFINITY;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter k_velocity[2] = inf: must be a finite number >= 0");
  p = two_joint_params();
  p.tau_max[1] = 0.0;
  EXPECT_EQ(config_error(p, 2), "controller parameter tau_max[2] = 0: must be a finite number > 0");
  p = two_joint_params();
  p.estop_speed = 0.0;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter estop_speed = 0: must be a finite number > 0");
  p = two_joint_params();
  p.estop_band = -0.1;
  EXPECT_EQ(config_error(p, 2),
            "controller parameter estop_band = -0.1: must be a finite number > 0");
  EXPECT_THROW(Controller(p, 2), ConfigError);
}

TEST(Params, YamlRoundTripsBitExactly) {
  Params p = two_joint_params();
  p.kd[0] = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  p.estop_band = 1.0 / 3.0;
  const Params back = parse_params(to_yaml(p, "a comment\nover two lines"), "test");
  EXPECT_EQ(back.kp_position, p.kp_position);
  EXPECT_EQ(back.kp_compliant, p.kp_compliant);
  EXPECT_EQ(back.kd, p.kd);
  EXPECT_EQ(back.k_torque, p.k_torque);
  EXPECT_EQ(back.k_velocity, p.k_velocity);
  EXPECT_EQ(back.tau_max, p.tau_max);
  EXPECT_EQ(back.estop_speed, p.estop_speed);
  EXPECT_EQ(back.estop_band, p.estop_band);
}

std::string input_error(const std::string& yaml) {
  try {
    (void)parse_params(yaml, "file 'x.yaml'");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<parsed>";
}

TEST(Params, YamlErrorsNameFileAndKey) {
  const std::string ok =
      "controller:\n  kp_position: [100, 50]\n  kp_compliant: [10, 5]\n  kd: [4, 2]\n"
      "  k_torque: [2, 1]\n  k_velocity: [0.5, 0.25]\n  tau_max: [40, 20]\n";
  EXPECT_EQ(input_error(ok), "<parsed>");
  const Params p = parse_params("model:\n  robot: x\n" + ok, "t");  // other sections are ignored
  EXPECT_EQ(p.estop_speed, 0.01);                                   // optional scalars default
  EXPECT_EQ(p.estop_band, 0.3);
  EXPECT_EQ(input_error("recognizer:\n  a: 1\n"),
            "file 'x.yaml', line 1, column 1: expected a top-level 'controller:' map");
  EXPECT_EQ(input_error(ok + "  kq: 3\n"),
            "file 'x.yaml', line 8, column 7: controller.kq: unknown key (expected kp_position, "
            "kp_compliant, kd, k_torque, k_velocity, tau_max, estop_speed, estop_band)");
  EXPECT_EQ(
      input_error("controller:\n  kp_position: []\n"),
      "file 'x.yaml', line 2, column 16: controller.kp_position: expected a list of per-joint "
      "values [Nm/rad], found an empty list");
  EXPECT_EQ(input_error(ok + "  estop_speed: fast\n"),
            "file 'x.yaml', line 8, column 16: controller.estop_speed: 'fast' is not a number");
  EXPECT_EQ(input_error("controller:\n  kp_position: [100, 5x]\n"),
            "file 'x.yaml', line 2, column 22: controller.kp_position[2]: '5x' is not a number");
  EXPECT_EQ(
      input_error("controller:\n  kp_position: [100, 50]\n"),
      "file 'x.yaml': controller.kp_compliant: missing (a list of per-joint values [Nm/rad])");
  EXPECT_EQ(input_error("controller:\n  kd: 4\n"),
            "file 'x.yaml', line 2, column 7: controller.kd: expected a list of per-joint values "
            "[Nm s/rad], found a scalar");
  std::string short_kd = ok;
  short_kd.replace(short_kd.find("kd: [4, 2]"), 10, "kd: [4]");
  EXPECT_EQ(input_error(short_kd),
            "file 'x.yaml': controller parameter kd: has 1 entries but the robot has 2 joints");
  const std::string bad = input_error("controller: [1\n");
  EXPECT_EQ(bad.rfind("file 'x.yaml', line ", 0), 0u) << bad;
  EXPECT_NE(bad.find(": not valid YAML: "), std::string::npos) << bad;
  try {
    (void)load_params("/nonexistent/c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "file '/nonexistent/c.yaml': cannot open calibration file");
  }
}

TEST(Params, PandaDefaultsAreTheShippedFileAndValid) {
  const std::string file = std::string(DTEACH_SOURCE_DIR) + "/calibration/panda-controller.yaml";
  std::ifstream f(file);
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_EQ(panda_params_yaml(), text.str()) << "rebuild: the compiled-in copy is stale";
  const Params file_params = load_params(file);
  const Params p = panda_params();
  EXPECT_EQ(config_error(p, 7), "<valid>");
  EXPECT_EQ(p.kp_position, file_params.kp_position);
  EXPECT_EQ(p.kd, file_params.kd);
  // The paper's "large to small to zero" stiffness: compliant is a tenth of position here.
  EXPECT_EQ(p.kp_position, vec({600, 600, 600, 600, 250, 150, 50}));
  EXPECT_EQ(p.kp_compliant, vec({60, 60, 60, 60, 25, 15, 5}));
  // Franka's published joint torque limits.
  EXPECT_EQ(p.tau_max, vec({87, 87, 87, 87, 12, 12, 12}));
  Controller c(p, 7);
  EXPECT_EQ(c.dof(), 7);
}

// ---------------------------------------------------------------- the Panda gains

const JointVector kHome = vec({0.0, -std::numbers::pi / 4, 0.0, -3 * std::numbers::pi / 4, 0.0,
                               std::numbers::pi / 2, std::numbers::pi / 4});

TEST(PandaGains, KdGivesDampingRatio05AtHomeAndLimitsMatchTheModel) {
  const Params p = panda_params();
  const model::RobotModel m = model::RobotModel::panda();
  model::Workspace ws(m);
  Eigen::MatrixXd M;
  ws.mass_matrix(kHome, M);
  for (int i = 0; i < 7; ++i) {
    const auto& j = m.calibration().joints[static_cast<size_t>(i)];
    EXPECT_EQ(p.tau_max[i], j.tau_max) << "joint " << i + 1;
    // The recipe of panda-controller.yaml: I = M_ii + B / (1 + kT); the inner loop adds
    // kv / (1 + kT) of link damping; zeta = (kd + kv / (1 + kT)) / (2 sqrt(kp I)).
    const double inertia = M(i, i) + j.motor_inertia / (1.0 + p.k_torque[i]);
    const double zeta = (p.kd[i] + p.k_velocity[i] / (1.0 + p.k_torque[i])) /
                        (2.0 * std::sqrt(p.kp_position[i] * inertia));
    EXPECT_NEAR(zeta, 0.5, 0.025) << "joint " << i + 1;  // kd rounded to 0.1 Nm s/rad
  }
}

// The whole arm at rest about q0, linearized, with the controller's laws, sampled exactly with
// the zero-order hold h. State x = (dq, dth, ddq, ddth) deviations [rad, rad, rad/s, rad/s]:
//   link   M x'' = -G dq + K (dth - dq) + D (ddth - ddq)        (G = dg/dq, central differences)
//   motor  B th'' = u - K (dth - dq) - D (ddth - ddq)
//   u = (1 + kT) (G dq - Kp dq - Kd ddq) - kT tau_J - kv ddth  (sampled, held over h)
// (gravity compensation linearizes to G dq; friction compensation cancels friction to first
// order). Returns the largest |z| over the oscillatory eigenvalues (above 5 Hz) of the sampled
// loop and that mode's frequency [Hz]: the transmission modes the gains must keep damped. Slow
// real modes (the overdamped compliant creep, the force-free drift) are left out.
std::pair<double, double> worst_oscillatory_mode(const model::RobotModel& m, const JointVector& q0,
                                                 const Params& p, Mode mode, double h) {
  const int n = m.dof(), N = 4 * n;
  model::Workspace ws(m);
  Eigen::MatrixXd M, G(n, n);
  ws.mass_matrix(q0, M);
  for (int j = 0; j < n; ++j) {
    JointVector a = q0, b = q0, ga, gb;
    a[j] += 1e-6;
    b[j] -= 1e-6;
    ws.gravity(a, ga);
    ws.gravity(b, gb);
    G.col(j) = (ga - gb) / 2e-6;
  }
  JointVector K(n), B(n), D(n);
  for (int j = 0; j < n; ++j) {
    const auto& c = m.calibration().joints[static_cast<size_t>(j)];
    K[j] = c.stiffness;
    B[j] = c.motor_inertia;
    D[j] = c.damping;
  }
  JointVector kp = JointVector::Zero(n), kd = JointVector::Zero(n);
  if (mode == Mode::position) kp = p.kp_position, kd = p.kd;
  if (mode == Mode::compliant) kp = p.kp_compliant, kd = p.kd;
  const Eigen::MatrixXd Mi = M.inverse();
  const Eigen::MatrixXd Kd = K.asDiagonal(), Dd = D.asDiagonal();
  const Eigen::MatrixXd Bi = B.cwiseInverse().asDiagonal();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N), Bu = Eigen::MatrixXd::Zero(N, n);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n, N);
  A.block(0, 2 * n, n, n).setIdentity();
  A.block(n, 3 * n, n, n).setIdentity();
  A.block(2 * n, 0, n, n) = Mi * (-G - Kd);
  A.block(2 * n, n, n, n) = Mi * Kd;
  A.block(2 * n, 2 * n, n, n) = -Mi * Dd;
  A.block(2 * n, 3 * n, n, n) = Mi * Dd;
  A.block(3 * n, 0, n, n) = Bi * Kd;
  A.block(3 * n, n, n, n) = -Bi * Kd;
  A.block(3 * n, 2 * n, n, n) = Bi * Dd;
  A.block(3 * n, 3 * n, n, n) = -Bi * Dd;
  Bu.block(3 * n, 0, n, n) = Bi;
  for (int j = 0; j < n; ++j) {
    const double kt = p.k_torque[j];
    F.row(j).head(n) = (1 + kt) * G.row(j);
    F(j, j) += -(1 + kt) * kp[j] + kt * K[j];  // tau_J = K (th - q) + D (dth - dq)
    F(j, n + j) -= kt * K[j];
    F(j, 2 * n + j) += -(1 + kt) * kd[j] + kt * D[j];
    F(j, 3 * n + j) += -kt * D[j] - p.k_velocity[j];
  }
  // Exact zero-order-hold discretization: exp([A Bu; 0 0] h) = [Ad0 Bd; 0 I].
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(N + n, N + n);
  E.topLeftCorner(N, N) = A * h;
  E.topRightCorner(N, n) = Bu * h;
  const Eigen::MatrixXd X = E.exp();
  const Eigen::MatrixXd Ad = X.topLeftCorner(N, N) + X.topRightCorner(N, n) * F;
  const Eigen::VectorXcd z = Eigen::EigenSolver<Eigen::MatrixXd>(Ad, false).eigenvalues();
  double worst = 0.0, freq = 0.0;
  for (Eigen::Index k = 0; k < z.size(); ++k) {
    const double f = std::abs(std::arg(z[k])) / (2 * std::numbers::pi * h);
    if (f > 5.0 && std::abs(z[k]) > worst) worst = std::abs(z[k]), freq = f;
  }
  return {worst, freq};
}

TEST(PandaGains, SampledWholeArmLoopIsStableWithMarginAtRandomPoses) {
  const Params p = panda_params();
  const model::RobotModel m = model::RobotModel::panda();
  std::mt19937 rng(2024);
  double worst = 0.0, worst_f = 0.0;
  for (int k = 0; k < 100; ++k) {
    JointVector q(7);
    for (int j = 0; j < 7; ++j) {  // inside the limits with a 5 % margin
      const auto& c = m.calibration().joints[static_cast<size_t>(j)];
      const double u = static_cast<double>(rng()) / 4294967296.0;
      q[j] = c.q_min + (0.05 + 0.9 * u) * (c.q_max - c.q_min);
    }
    for (Mode mode : {Mode::position, Mode::compliant, Mode::force_free}) {
      const auto [z, f] = worst_oscillatory_mode(m, q, p, mode, 1e-3);
      ASSERT_LT(z, 0.99) << "pose " << k << ", " << to_string(mode) << ": mode at " << f << " Hz";
      if (z > worst) worst = z, worst_f = f;
    }
  }
  std::printf("panda-controller.yaml, 100 poses x 3 modes: worst oscillatory |z| %.5f at %.1f Hz\n",
              worst, worst_f);
}

// One flexible joint: link inertia M on a spring K, D to a motor of inertia B, no gravity:
//   M ddq = tau_J,  B ddtheta = tau_m - tau_J,  tau_J = K (theta - q) + D (dtheta - dq),
// integrated at 25 us under the controller at 1 kHz (zero-order hold), the setting the gains
// were checked in (panda-controller.yaml). This guards the gains, not the laws: the full
// multi-joint closed loop is the simulator's test.
struct FlexJoint {
  double m, b, k, d;
  double q = 0.0, dq = 0.0, th = 0.0, dth = 0.0;
  [[nodiscard]] double tau_J() const { return k * (th - q) + d * (dth - dq); }
  void advance(double tau_m, double period) {
    const int sub = 40;
    const double h = period / sub;
    for (int s = 0; s < sub; ++s) {
      const double tj = tau_J();
      dq += h * tj / m;
      dth += h * (tau_m - tj) / b;
      q += h * dq;
      th += h * dth;
    }
  }
};

// Max |theta - q| over the last 0.5 s of 3 s, relative to that over [1.5, 2] s: < 1 means the
// transmission oscillation dies out.
struct JointRun {
  double tail_deflection = 0.0, growth = 0.0, t_handover = -1.0;
};

JointRun run_joint(const Params& all, int i, double link_inertia, Mode mode, double q0,
                   double dq0) {
  const model::RobotModel& m = []() -> const model::RobotModel& {
    static const model::RobotModel panda = model::RobotModel::panda();
    return panda;
  }();
  const auto& cal = m.calibration().joints[static_cast<size_t>(i)];
  Params p;
  p.kp_position = all.kp_position.segment(i, 1);
  p.kp_compliant = all.kp_compliant.segment(i, 1);
  p.kd = all.kd.segment(i, 1);
  p.k_torque = all.k_torque.segment(i, 1);
  p.k_velocity = all.k_velocity.segment(i, 1);
  p.tau_max = all.tau_max.segment(i, 1);
  p.estop_speed = all.estop_speed;
  p.estop_band = all.estop_band;
  Controller c(p, 1);
  FlexJoint j{link_inertia, cal.motor_inertia, cal.stiffness, cal.damping};
  j.q = j.th = q0;
  j.dq = j.dth = dq0;
  Input in;
  in.q.resize(1);
  in.dq.resize(1);
  in.theta.resize(1);
  in.dtheta.resize(1);
  in.tau_J.resize(1);
  in.g = JointVector::Zero(1);
  in.q_set = JointVector::Zero(1);
  in.dq_set = JointVector::Zero(1);
  in.mode = mode;
  Output out;
  JointRun r;
  double early = 0.0;
  const double period = 1e-3;
  for (int k = 0; k < 3000; ++k) {
    in.t = k * period;
    in.q[0] = j.q;
    in.dq[0] = j.dq;
    in.theta[0] = j.th;
    in.dtheta[0] = j.dth;
    in.tau_J[0] = j.tau_J();
    c.step(in, out);
    if (r.t_handover < 0 && mode == Mode::emergency_stop && out.mode == Mode::compliant) {
      r.t_handover = in.t;
    }
    j.advance(out.tau_m[0], period);
    const double defl = std::abs(j.th - j.q);
    if (k >= 1500 && k < 2000) early = std::max(early, defl);
    if (k >= 2500) r.tail_deflection = std::max(r.tail_deflection, defl);
  }
  r.growth = r.tail_deflection / (early + 1e-300);
  return r;
}

TEST(PandaGains, StableOnAFlexibleJointOverThePandaInertiaRange) {
  const Params p = panda_params();
  // Extremes of diag(M) over 2e5 uniformly random poses within the joint limits
  // (RobotModel::panda(); measured once, see panda-controller.yaml), and the home values.
  const double lo[7] = {0.0935, 0.519, 0.0648, 0.580, 0.0219, 0.0289, 0.0049};
  const double hi[7] = {3.14, 3.15, 1.21, 0.822, 0.0386, 0.0334, 0.0049};
  const model::RobotModel m = model::RobotModel::panda();
  model::Workspace ws(m);
  Eigen::MatrixXd M;
  ws.mass_matrix(kHome, M);
  for (int i = 0; i < 7; ++i) {
    for (double inertia : {lo[i], M(i, i), hi[i]}) {
      for (Mode mode : {Mode::position, Mode::compliant, Mode::force_free}) {
        // Released 0.05 rad from the set point (force-free: moving at 0.5 rad/s).
        const JointRun r = mode == Mode::force_free ? run_joint(p, i, inertia, mode, 0.0, 0.5)
                                                    : run_joint(p, i, inertia, mode, 0.05, 0.0);
        const bool settled = r.tail_deflection < 1e-7 || r.growth < 0.9;
        EXPECT_TRUE(settled) << "joint " << i + 1 << ", M = " << inertia << ", " << to_string(mode)
                             << ": deflection " << r.tail_deflection << " rad, growth " << r.growth;
      }
      // The e-stop from 1 rad/s: hands over within 0.2 s, and the compliant arm then settles.
      const JointRun e = run_joint(p, i, inertia, Mode::emergency_stop, 0.0, 1.0);
      EXPECT_GE(e.t_handover, 0.0) << "joint " << i + 1 << ", M = " << inertia;
      EXPECT_LT(e.t_handover, 0.2) << "joint " << i + 1 << ", M = " << inertia;
      EXPECT_TRUE(e.tail_deflection < 1e-7 || e.growth < 0.9)
          << "joint " << i + 1 << ", M = " << inertia << ": e-stop then compliant";
    }
  }
}

TEST(Mode, Names) {
  EXPECT_EQ(to_string(Mode::position), "position");
  EXPECT_EQ(to_string(Mode::compliant), "compliant");
  EXPECT_EQ(to_string(Mode::force_free), "force_free");
  EXPECT_EQ(to_string(Mode::emergency_stop), "emergency_stop");
}

}  // namespace
}  // namespace dteach::controller
