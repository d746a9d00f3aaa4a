#pragma once
/// The simulated robot in closed loop: the flexible-joint arm (arm.hpp) commanded by the cascade
/// controller (controller::Controller) at the control rate, the generalized-momentum observer
/// (estimator::MomentumObserver) estimating the contact torque from the noisy joint-torque
/// sensor, and a recorder that samples the simulation at the log rate.
///
/// One control period at t_n (= n * period):
///   1. sense q, dq (as the encoders report them), theta, dtheta and the noisy tau_J of the state
///      at t_n, g(q_n), friction estimate (motor share at dtheta_n, link share at dq_n);
///   2. controller step -> tau_m (held over the period), applied mode;
///   3. observer step -> tau_ext estimate at t_n, from the model terms the arm evaluated over the
///      last period (M and C dq + g at each step's midpoint: one dynamics evaluation per step is
///      shared by arm and observer, docs/simulator.md "Shared dynamics"), or the static estimate;
///   4. when t_n is a log instant (n divisible by control rate / log rate): record t_n, q, dq,
///      tau_J (measured), tau_ext (the observer's), tau_ext_true (sum J_c^T F_c of the contacts at
///      the state and time t_n) and the applied mode as a BehaviorState;
///   5. `substeps` arm steps.
/// step() is noexcept and allocation-free (the log is preallocated by start_log()).
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "dteach/controller/controller.hpp"
#include "dteach/controller/params_io.hpp"
#include "dteach/estimator/estimator.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"
#include "dteach/sim/arm.hpp"
#include "dteach/sim/realism.hpp"

namespace dteach::sim {

/// The `controller:` section of calibration/panda-sim.yaml (compiled in): the Panda gains of
/// calibration/panda-controller.yaml with kd scaled by 0.7, which keeps the 1 kHz sampled closed
/// loop of the elastic-joint arm stable at every pose (the file says why).
[[nodiscard]] const controller::Params& panda_sim_controller_params();
/// The text of calibration/panda-sim.yaml as compiled in.
[[nodiscard]] const std::string& panda_sim_calibration_yaml();

/// Momentum observer with the default gain and the link-side friction term (the calibration's
/// link share of its friction, which the simulated tau_J carries: docs/model.md, "Friction").
[[nodiscard]] inline estimator::Options default_observer_options() { return estimator::Options{}; }

struct ClosedLoopOptions {
  ArmOptions arm;                  ///< arm.dt is the physics step [s]
  int substeps = 1;                ///< physics steps per control period, 1..100
  double log_rate_hz = 100.0;      ///< must divide the control rate 1 / (arm.dt * substeps) [Hz]
  /// The controller gets tau_f = motor_friction(dtheta) + (1 + k_torque) link_friction(dq): both
  /// shares compensated (the link share through the torque loop's set point).
  bool friction_compensation = true;
  /// Gains (validated for the model's dof); default: panda_sim_controller_params().
  controller::Params controller = panda_sim_controller_params();
  /// The logged tau_ext's estimator: momentum (the observer, discretized on the arm's shared model
  /// terms, estimator::MidpointMomentumObserver; inertia_scale != 1 gives it a model mismatch) or
  /// static_model (tau_ext = g(q) [+ tau_f,link(dq)] - tau_J: the joints' ringing shows in full).
  /// Its friction term (on by default) is the link-side share the simulated tau_J carries.
  estimator::Options observer = default_observer_options();
  /// Realistic sensing (realism.hpp; null: none, the clean simulation): the arm simulates
  /// realism->plant while the observer, the static estimate and the friction compensation keep
  /// the loop's model; the estimator reads tau_J with the drawn offsets, and its estimate is
  /// low-passed. The controller's gravity compensation stays the plant's (a real arm's firmware
  /// holds it still; docs/simulator.md says why). The logged tau_J is the estimator's reading.
  std::shared_ptr<const Realism> realism;
  /// ConfigError "closed-loop option <field> = <value>: <constraint>" (also the nested arm,
  /// controller and observer options).
  void validate(int dof) const;
  [[nodiscard]] double control_period() const noexcept { return arm.dt * substeps; }
  /// Control periods per log sample (control rate / log rate, an integer when valid).
  [[nodiscard]] long long log_decimation() const noexcept;
};

/// Maps a controller mode to the BehaviorState written in logs: position -> locked,
/// force_free -> force_free, compliant -> compliant, emergency_stop -> emergency_stop.
[[nodiscard]] log::BehaviorState behavior_state(controller::Mode mode) noexcept;

/// Metadata key of a simulated log that names the robot model it was simulated with, when that
/// model is not the embedded Panda (docs/simulator.md, "Determinism").
inline constexpr std::string_view kModelMetaKey = "sim_model";

/// What a simulated log records about `model` under kModelMetaKey: empty for the embedded Panda
/// (the chain, link inertias and calibration of RobotModel::panda(), so default logs stay as
/// they were), else its calibration's `source` on one line (line breaks become spaces; the CLI
/// prefixes it with the calibration and URDF files), or "calibration of robot '<robot>' without
/// a source".
[[nodiscard]] std::string model_provenance(const model::RobotModel& model);

class ClosedLoop {
 public:
  /// The model must outlive the loop.
  ClosedLoop(const model::RobotModel& model, ClosedLoopOptions options);
  ClosedLoop(ClosedLoop&&) noexcept;
  ~ClosedLoop();

  /// Arm at rest at q0 [rad] with its springs holding gravity, controller and observer reset,
  /// mode position with set point q0, time 0, no contacts, recording stopped.
  void reset(const JointVector& q0);

  /// Scripted mode, applied from the next control period. Entering position mode (from another
  /// mode) sets the set point to the current measured q with zero velocity ("locked here").
  void set_mode(controller::Mode mode) noexcept;
  /// Position / compliant set point [rad] and its velocity [rad/s]; sizes dof (else ignored).
  void set_setpoint(const JointVector& q_set, const JointVector& dq_set) noexcept;
  /// State code written in the log's `state` column from the next recorded sample on; nullopt
  /// (the default after reset) writes behavior_state(applied mode). A behaviour supervisor sets
  /// it to its own state (back_to_start, tracking, ...).
  void set_recorded_state(std::optional<log::BehaviorState> s) noexcept { recorded_state_ = s; }
  /// Contacts acting from now on (see FlexibleJointArm::set_contacts).
  bool set_contacts(std::span<const Contact> contacts) noexcept { return arm_.set_contacts(contacts); }
  void clear_contacts() noexcept { arm_.clear_contacts(); }

  /// One control period.
  void step() noexcept;

  /// Preallocates a log for the samples at the log instants in [time(), time() + duration_s]
  /// and starts recording them (InputError-free: ConfigError for a bad duration).
  void start_log(double duration_s);
  /// The recorded log (rows actually recorded), with `meta` (its dof is set, and
  /// kModelMetaKey when the model is not the embedded Panda) and `labels`; recording stops.
  /// Labels are validated against the recorded time range.
  [[nodiscard]] log::JointLog finish_log(log::Metadata meta, std::vector<log::Label> labels = {});
  [[nodiscard]] bool recording() const noexcept { return recording_; }
  /// Samples dropped because the preallocated log was full.
  [[nodiscard]] long long dropped_samples() const noexcept { return dropped_; }

  [[nodiscard]] double time() const noexcept { return arm_.time(); }
  [[nodiscard]] long long periods() const noexcept { return periods_; }
  [[nodiscard]] FlexibleJointArm& arm() noexcept { return arm_; }
  [[nodiscard]] const FlexibleJointArm& arm() const noexcept { return arm_; }
  [[nodiscard]] const controller::Controller& controller() const noexcept { return ctrl_; }
  [[nodiscard]] const controller::Output& command() const noexcept { return out_; }
  [[nodiscard]] controller::Mode scripted_mode() const noexcept { return in_.mode; }
  /// Mode the controller applied in the last period.
  [[nodiscard]] controller::Mode applied_mode() const noexcept { return out_.mode; }
  /// Observer estimate of the last period (at its start) [Nm].
  [[nodiscard]] const JointVector& tau_ext() const noexcept { return tau_ext_; }
  [[nodiscard]] const JointVector& q_set() const noexcept { return in_.q_set; }
  [[nodiscard]] const ClosedLoopOptions& options() const noexcept { return options_; }

 private:
  const model::RobotModel* model_;
  ClosedLoopOptions options_;
  FlexibleJointArm arm_;
  controller::Controller ctrl_;
  estimator::MidpointMomentumObserver observer_;
  std::unique_ptr<RealisticSensing> real_;  // null without options_.realism
  controller::Input in_;
  controller::Output out_;
  JointVector tau_ext_, tau_true_;
  JointVector g_prev_, g_mean_, b_acc_;  // gravity of the last period, means over the period
  Eigen::MatrixXd m_acc_;                // mean midpoint M over the period (substeps > 1)
  long long periods_ = 0;
  long long decimation_ = 1;
  bool mode_pending_ = false;
  std::optional<log::BehaviorState> recorded_state_;
  controller::Mode pending_mode_ = controller::Mode::position;
  // Recording.
  bool recording_ = false;
  log::Index rows_ = 0;
  long long dropped_ = 0;
  long long first_period_ = 0;
  log::JointLog log_;
};

}  // namespace dteach::sim
