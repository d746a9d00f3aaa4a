#pragma once
/// The paper's cascade variable-stiffness joint controller (Section II, Fig. 3): an outer PD loop
/// with gravity compensation whose stiffness depends on the mode, an inner joint-torque loop with
/// negative velocity feedback, and an emergency stop outside the stiffness controller
/// (Section IV.C). The laws and the choices the paper leaves open: docs/controller.md.
#include <cstdint>
#include <string_view>

#include "dteach/core/types.hpp"

namespace dteach::controller {

enum class Mode : std::uint8_t {
  position,        ///< high Kp: hold / track the set point
  compliant,       ///< low, non-zero Kp; equilibrium = the measured position when entered
  force_free,      ///< Kp = Kd = 0: gravity (and friction) compensation, inner-loop damping only
  emergency_stop,  ///< max allowed torque against each motor's velocity, until ||dq|| < estop_speed
};

[[nodiscard]] std::string_view to_string(Mode m) noexcept;

/// Gains per joint (calibration YAML, section `controller:`; dteach/controller/params_io.hpp).
/// Validated, then immutable.
struct Params {
  JointVector kp_position;   ///< outer-loop stiffness in position mode [Nm/rad], > 0
  JointVector kp_compliant;  ///< compliant-mode stiffness [Nm/rad], in (0, kp_position]
  JointVector kd;            ///< outer-loop damping (position and compliant) [Nm s/rad], >= 0
  JointVector k_torque;      ///< inner torque-loop proportional gain [-], >= 0
  JointVector k_velocity;    ///< inner-loop negative motor-velocity feedback [Nm s/rad], >= 0
  JointVector tau_max;       ///< motor torque limit [Nm], > 0 (every command is clamped to it)
  /// ||dq|| below which the e-stop hands over to compliant [rad/s], > 0
  double estop_speed = 0.01;
  /// Half-width of the e-stop's smooth sign [rad/s], > 0: for |dtheta_i| >= estop_band the
  /// e-stop applies -tau_max_i sign(dtheta_i); inside it blends linearly to gravity holding, so a
  /// joint that has stopped neither chatters between +-tau_max nor sags. Keep
  /// dt tau_max_i / (estop_band B_i) < 2 (B: reflected motor inertia, dt: control period) for the
  /// blend to be a stable discrete damper (docs/controller.md, C5-C7).
  double estop_band = 0.3;
  /// ConfigError "controller parameter <field>[<joint>] = <value>: <constraint>"; every vector
  /// must have `dof` entries (1 <= dof <= kMaxJoints).
  void validate(int dof) const;
};

/// What the controller reads each control period. Every vector has dof entries, except tau_f
/// which may also be empty (no friction compensation).
struct Input {
  double t = 0.0;      ///< [s] (not used by the laws; kept for logging and tracing)
  JointVector q;       ///< link position [rad]
  JointVector dq;      ///< link velocity [rad/s]
  JointVector theta;   ///< motor position (through the gear) [rad] (not used by the laws)
  JointVector dtheta;  ///< motor velocity (through the gear) [rad/s]: inner-loop damping, e-stop
  JointVector tau_J;   ///< measured joint torque [Nm]
  JointVector g;       ///< gravity torque g(q) from the model [Nm]
  JointVector tau_f;   ///< friction estimate at the motor velocity [Nm] (zeros/empty: none)
  JointVector q_set;   ///< set point (position mode only) [rad]
  JointVector dq_set;  ///< set-point velocity (position mode only) [rad/s]
  Mode mode = Mode::position;  ///< commanded by the behaviour layer; acted on when it changes
};

/// Controller state: plain data.
struct State {
  Mode mode = Mode::position;       ///< mode applied (differs from `commanded` after an e-stop)
  Mode commanded = Mode::position;  ///< last Input::mode seen; a change of it is a new command
  JointVector q_eq;  ///< compliant equilibrium (captured on entering compliant) [rad]
  /// True from the e-stop's hand-over to compliant until the next change of Input::mode.
  bool estop_done = false;
};

struct Output {
  JointVector tau_m;           ///< motor torque command [Nm], within +-tau_max
  JointVector tau_J_des;       ///< outer-loop joint torque demand [Nm] (e-stop: equal to tau_m)
  Mode mode = Mode::position;  ///< mode actually applied (e-stop may hand over to compliant)
};

/// step() is noexcept and allocation-free once the Output vectors have the dof size (the first
/// step() sizes them).
class Controller {
 public:
  /// Validates `params` for `dof` joints (ConfigError).
  Controller(Params params, int dof);
  /// Back to position mode (commanded and applied), q_eq = q, estop_done = false.
  void reset(const JointVector& q) noexcept;
  void step(const Input& in, Output& out) noexcept;
  [[nodiscard]] const State& state() const noexcept { return state_; }
  [[nodiscard]] const Params& params() const noexcept { return params_; }
  [[nodiscard]] int dof() const noexcept { return dof_; }

 private:
  Params params_;
  int dof_;
  State state_;
};

}  // namespace dteach::controller
