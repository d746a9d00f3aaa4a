#pragma once
/// The paper's cascade variable-stiffness joint controller (Section II, Fig. 3): an outer PD loop
/// with gravity compensation whose stiffness depends on the mode, an inner joint-torque loop with
/// negative velocity feedback, and an emergency stop outside the stiffness controller.
#include <cstdint>

#include "dteach/core/types.hpp"

namespace dteach::controller {

enum class Mode : std::uint8_t {
  position,        ///< high Kp: hold / track the set point
  compliant,       ///< low, non-zero Kp; equilibrium = the measured position when entered
  force_free,      ///< Kp = 0: gravity (and friction) compensation only
  emergency_stop,  ///< max allowed torque against each joint's velocity, until ||dq|| < eps
};

/// Gains per joint (calibration YAML, section `controller:`). Validated, then immutable.
struct Params {
  JointVector kp_position;   ///< outer-loop stiffness in position mode [Nm/rad]
  JointVector kp_compliant;  ///< outer-loop stiffness in compliant mode [Nm/rad], > 0
  JointVector kd;            ///< outer-loop damping [Nm s/rad]
  JointVector k_torque;      ///< inner torque-loop proportional gain [-]
  JointVector k_velocity;    ///< inner-loop negative velocity feedback [Nm s/rad]
  JointVector tau_max;       ///< motor torque limit [Nm] (e-stop uses it)
  double estop_speed = 0.01; ///< ||dq|| below which the e-stop hands over to compliant [rad/s]
  /// ConfigError naming field, joint, value and constraint; all vectors of size dof.
  void validate(int dof) const;
};

/// What the controller reads each control period.
struct Input {
  double t = 0.0;        ///< [s]
  JointVector q;         ///< link position [rad]
  JointVector dq;        ///< link velocity [rad/s]
  JointVector theta;     ///< motor position (through the gear) [rad]
  JointVector dtheta;    ///< motor velocity [rad/s]
  JointVector tau_J;     ///< measured joint torque [Nm]
  JointVector g;         ///< gravity torque g(q) from the model [Nm]
  JointVector tau_f;     ///< friction estimate at the motor velocity [Nm] (zeros: no compensation)
  JointVector q_set;     ///< set point (position / compliant modes) [rad]
  JointVector dq_set;    ///< set-point velocity [rad/s]
  Mode mode = Mode::position;
};

/// Controller state: plain data.
struct State {
  Mode mode = Mode::position;
  JointVector q_eq;      ///< compliant equilibrium (captured on entering compliant) [rad]
  bool estop_done = false;
};

struct Output {
  JointVector tau_m;     ///< motor torque command [Nm], within tau_max
  JointVector tau_J_des; ///< outer-loop joint torque demand [Nm]
  Mode mode = Mode::position;  ///< mode actually applied (e-stop may hand over to compliant)
};

/// step() is noexcept and allocation-free once Output vectors have the dof size.
class Controller {
 public:
  Controller(Params params, int dof);
  void reset(const JointVector& q) noexcept;
  void step(const Input& in, Output& out) noexcept;
  [[nodiscard]] const State& state() const noexcept { return state_; }
  [[nodiscard]] const Params& params() const noexcept { return params_; }

 private:
  Params params_;
  int dof_;
  State state_;
};

}  // namespace dteach::controller
