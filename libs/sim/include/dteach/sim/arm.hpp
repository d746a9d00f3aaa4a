#pragma once
/// Physical simulation of a torque-controlled arm with elastic joints (Spong's reduced model):
///
///   link side   M(q) q'' + C(q, q') q' + g(q) = tau_J - tau_f,link(q') + sum_c J_c(q)^T F_c
///   motor side  B theta'' + tau_J            = tau_m - tau_f,motor(theta')
///   joint       tau_J = K (theta - q) + D (theta' - q')
///
/// q [rad] link position, theta [rad] motor position seen through the gear, B [kg m^2] reflected
/// rotor inertia, K [Nm/rad] / D [Nm s/rad] transmission stiffness / damping, tau_f,link /
/// tau_f,motor [Nm] the calibration's friction split by its link share (model::link_friction,
/// model::motor_friction; docs/model.md "Friction"), tau_m [Nm] motor torque, F_c [N] point
/// forces in the base frame.
/// B, K, D, friction and the torque-sensor noise come from the model's model::Calibration.
///
/// Integrator (docs/simulator.md): a linearly implicit midpoint rule. The stiff, linear joint
/// coupling (K, D) is integrated with the implicit midpoint (trapezoidal) rule, which is
/// A-stable and conserves the spring + kinetic energy of the linear part exactly, with M frozen
/// over the step; M(q), C q' + g, the contact forces and the friction are evaluated once per step
/// at the predicted midpoint (q + h/2 q', q' + h/2 q''_prev), which makes the scheme second
/// order. Cost: one model::RecursiveDynamics pass (one pose pass, Newton-Euler for C q' + g,
/// composite rigid bodies for M) and one 7x7 LDLT per step, plus a cached-frame Jacobian per
/// active contact. Stability: unconditional in K and D; explicit in the rest, whose stiffness
/// (gravity, contacts) must keep omega h < 2.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/recursive.hpp"
#include "dteach/sim/signals.hpp"

namespace dteach::sim {

/// A state-dependent point force: a hand coupled by a spring-damper, an obstacle surface.
/// Implementations are pure functions of their arguments (the arm calls them at the step's
/// midpoint and again when a log sample asks for the true contact torque).
class ForceLaw {
 public:
  virtual ~ForceLaw() = default;
  /// Force [N, base frame] at time t [s] on a point at world position x [m] with velocity v [m/s].
  [[nodiscard]] virtual Eigen::Vector3d force(double t, const Eigen::Vector3d& x,
                                              const Eigen::Vector3d& v) const noexcept = 0;
  /// False for a law of time only (taps, pushes): the arm then skips the point's forward
  /// kinematics and passes x = v = 0.
  [[nodiscard]] virtual bool state_dependent() const noexcept { return true; }
};

/// A force acting on the arm at a point fixed to a link.
struct Contact {
  int link = 0;                                     ///< index into RobotModel::link_names()
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< [m], in the frame of `link`
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< [N], base frame (used when law is null)
  const ForceLaw* law = nullptr;  ///< not owned; when set it gives the force instead of `force`
};

struct ArmOptions {
  double dt = 1e-3;             ///< integration step h [s], in (0, 0.01]
  bool gravity = true;          ///< false: the link dynamics have no g(q) (tests)
  bool friction = true;         ///< the calibration's friction, link and motor side by its share
  double damping_scale = 1.0;   ///< multiplies the calibration's D [-], >= 0 (0: undamped)
  double noise_scale = 1.0;     ///< multiplies the calibration's torque_noise [-], >= 0
  std::uint64_t seed = 0;       ///< key of the sensor noise streams
  int max_contacts = 16;        ///< capacity of the contact list, 1..1024
  /// Link encoder resolution [rad], >= 0: the measured q is q rounded to a multiple of it
  /// (0: exact). A 19-bit absolute encoder on the link is 2 pi / 2^19 = 1.2e-5 rad.
  double encoder_resolution = 0.0;
  /// Standard deviation of the white noise on the measured link velocity dq [rad/s], >= 0.
  double velocity_noise = 0.0;
  /// Mechanical end stops at the calibration's q_min / q_max: a link-side spring-damper
  /// -k (q - q_lim) - d dq while a joint is beyond its limit, integrated implicitly with the
  /// joint coupling (stable for any k), d = 2 stop_damping_ratio sqrt(k M_ii(q)).
  bool joint_limits = true;
  double stop_stiffness = 2e4;     ///< [Nm/rad], > 0
  double stop_damping_ratio = 1.0;  ///< [-], >= 0
  /// ConfigError "arm option <field> = <value>: <constraint>".
  void validate() const;
};

/// The mechanical state (all of size dof).
struct ArmState {
  JointVector q;       ///< link position [rad]
  JointVector dq;      ///< link velocity [rad/s]
  JointVector theta;   ///< motor position [rad]
  JointVector dtheta;  ///< motor velocity [rad/s]
};

/// Flexible-joint arm. step() is noexcept and allocation-free; so are the setters and getters.
/// The model must outlive the arm; ForceLaws must outlive the contacts that name them.
class FlexibleJointArm {
 public:
  FlexibleJointArm(const model::RobotModel& model, ArmOptions options = {});
  FlexibleJointArm(FlexibleJointArm&&) noexcept;
  ~FlexibleJointArm();

  /// Link at q [rad] with velocity dq [rad/s] (empty: zero); the motors at the position whose
  /// spring torque holds gravity (theta = q + K^-1 g(q), or q without gravity) and dtheta = dq;
  /// time 0, no contacts, tau_m = g(q). Sizes must be dof (ConfigError otherwise).
  void reset(const JointVector& q, const JointVector& dq = {});
  /// Any state; time 0, no contacts, tau_m = 0.
  void reset(const ArmState& state);

  /// Motor torque [Nm] held over the next steps (zero-order hold); size dof.
  void set_motor_torque(const JointVector& tau_m) noexcept;
  /// Replaces the contact list (copied; at most max_contacts entries are kept). Returns false if
  /// some were dropped. A link index outside 0..dof-1 makes the contact inert.
  bool set_contacts(std::span<const Contact> contacts) noexcept;
  void clear_contacts() noexcept { n_contacts_ = 0; }

  /// Advances by one step h.
  void step() noexcept;

  [[nodiscard]] int dof() const noexcept { return n_; }
  [[nodiscard]] double dt() const noexcept { return options_.dt; }
  [[nodiscard]] double time() const noexcept { return t_; }
  [[nodiscard]] long long steps() const noexcept { return steps_; }
  [[nodiscard]] const ArmState& state() const noexcept { return x_; }
  [[nodiscard]] const JointVector& q() const noexcept { return x_.q; }
  [[nodiscard]] const JointVector& dq() const noexcept { return x_.dq; }
  [[nodiscard]] const JointVector& theta() const noexcept { return x_.theta; }
  [[nodiscard]] const JointVector& dtheta() const noexcept { return x_.dtheta; }
  /// True joint torque K (theta - q) + D (dtheta - dq) at the current state [Nm].
  [[nodiscard]] const JointVector& tau_J() const noexcept { return tau_J_; }
  /// Torque sensor reading at the current state: tau_J + N(0, (noise_scale torque_noise)^2) [Nm],
  /// one draw per joint per step (and at reset).
  [[nodiscard]] const JointVector& tau_J_measured() const noexcept { return tau_J_meas_; }
  /// Link position / velocity as the encoders report them (resolution, velocity noise; one draw
  /// per joint per step from Rng::stream(seed, 0, 102)) [rad], [rad/s]. Equal to q(), dq() with
  /// the default options.
  [[nodiscard]] const JointVector& q_measured() const noexcept { return q_meas_; }
  [[nodiscard]] const JointVector& dq_measured() const noexcept { return dq_meas_; }
  /// M at the last step's predicted midpoint (q_n + h/2 dq_n) [kg m^2] and C dq + g there
  /// (C dq without gravity) [Nm]: the step's model terms, shared with the observer.
  [[nodiscard]] const Eigen::MatrixXd& mass_matrix_mid() const noexcept { return m_; }
  [[nodiscard]] const JointVector& bias_mid() const noexcept { return bias_; }
  /// End-stop torque of the last step (mean over the step) [Nm]; 0 for joints within limits.
  [[nodiscard]] const JointVector& tau_stop() const noexcept { return tau_stop_; }
  /// Contact torque sum J_c^T F_c applied during the last step (at its midpoint) [Nm].
  [[nodiscard]] const JointVector& tau_contact_applied() const noexcept { return tau_c_; }
  /// Link acceleration of the last step (Delta dq / h) [rad/s^2].
  [[nodiscard]] const JointVector& ddq() const noexcept { return a_prev_; }
  [[nodiscard]] const JointVector& motor_torque() const noexcept { return tau_m_; }
  [[nodiscard]] const JointVector& stiffness() const noexcept { return k_; }
  [[nodiscard]] const JointVector& motor_inertia() const noexcept { return b_; }
  [[nodiscard]] const JointVector& damping() const noexcept { return d_; }

  /// Contact torque of the current contact list at the current state and time t [s] [Nm]
  /// (the log's tau_ext_true). noexcept, allocation-free.
  void contact_torque(double t, JointVector& tau) noexcept;
  /// World position [m] of a point of a link at the current state (allocation-free).
  [[nodiscard]] Eigen::Vector3d point_position(int link, const Eigen::Vector3d& point) noexcept;
  /// World velocity [m/s] of that point at the current state (allocation-free).
  [[nodiscard]] Eigen::Vector3d point_velocity(int link, const Eigen::Vector3d& point) noexcept;
  /// Its position [m] and the linear rows of its Jacobian [m/rad] at the current state, from one
  /// pose pass, into a j of 3 x dof. False (outputs untouched) for a link outside 0..dof-1 or a
  /// j of another size.
  bool point_jacobian(int link, const Eigen::Vector3d& point, Eigen::Vector3d& x,
                      Eigen::Matrix<double, 3, Eigen::Dynamic>& j) noexcept;
  /// g(q) at the current state [Nm] (zero without gravity); allocation-free.
  void gravity(JointVector& g) noexcept;
  /// g(q) at any q [Nm] (zero without gravity): model::RecursiveDynamics::gravity, the same
  /// torque as model::Workspace::gravity to round-off (tests/model/recursive_test.cpp) at a
  /// fraction of a KDL pass. The controller's gravity compensation uses it every period.
  /// Allocation-free; q has dof entries.
  void gravity_at(const JointVector& q, JointVector& g) noexcept;

  [[nodiscard]] const model::RobotModel& model() const noexcept { return *model_; }
  [[nodiscard]] const ArmOptions& options() const noexcept { return options_; }

 private:
  void accumulate_contacts(double t, const JointVector& dq, JointVector& tau) noexcept;
  void update_sensor() noexcept;

  const model::RobotModel* model_;
  ArmOptions options_;
  model::RecursiveDynamics dyn_;  // the step's dynamics and contact kinematics
  int n_;
  // Parameters.
  JointVector b_, k_, d_, noise_sd_, q_lo_, q_hi_;
  std::vector<model::JointCalibration> joints_;
  // State.
  ArmState x_;
  double t_ = 0.0;
  long long steps_ = 0;
  JointVector a_prev_, b_prev_;  // last step's link / motor acceleration
  JointVector tau_m_, tau_J_, tau_J_meas_, tau_c_, q_meas_, dq_meas_, tau_stop_;
  std::vector<Contact> contacts_;
  int n_contacts_ = 0;
  Rng noise_, encoder_noise_;
  // Scratch (preallocated).
  JointVector q_mid_, v_mid_, w_mid_, bias_, f_l_, f_m_, tau_star_, s_, p_, rhs_, dv_, dw_,
      stop_d_, stop_c_;
  Eigen::MatrixXd m_, a_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

}  // namespace dteach::sim
