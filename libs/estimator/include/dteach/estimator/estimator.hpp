#pragma once
/// Contact-torque estimation from measured joint torques: what the recognizer consumes as tau_ext.
///
/// Sign convention (both methods): the link dynamics are
///   M(q) ddq + C(q, dq) dq + g(q) + tau_f(dq) = tau_J + tau_ext,
/// so tau_ext is the torque the environment (the human) applies at the joints: a force F
/// pushing a point of the arm gives tau_ext = J^T F. tau_f is the link-side share of the
/// calibration's friction at the link velocity (model::link_friction: friction_link_share x the
/// friction curve; the motor-side rest is behind the sensor and not in tau_J; docs/model.md,
/// "Friction"). Details and checks: docs/controller.md.
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/recursive.hpp"

namespace dteach::estimator {

/// The two contact-torque estimators: the static model inversion (E3 in docs/controller.md) and
/// the generalized-momentum observer (E4-E6).
enum class Method { static_model, momentum };

/// One sample of what the estimators read (like controller::Input). Every vector has the model's
/// dof entries.
struct Input {
  double t = 0.0;     ///< sample time [s] (the momentum observer integrates over its differences)
  JointVector q;      ///< link position [rad]
  JointVector dq;     ///< link velocity [rad/s]
  JointVector tau_J;  ///< measured joint torque [Nm]
};

/// Parameters of the generalized-momentum observer (De Luca & Mattone 2003), p = M(q) dq:
///   r(t) = K [p(t) - p(0) - int_0^t (tau_J + C^T(q, dq) dq - g(q) - tau_f(dq) + r) ds],
/// i.e. dr/dt = K (tau_ext - r): each joint's estimate is tau_ext through a first-order lag 1/K.
/// The observer classes below take these alone: they are the momentum method.
struct ObserverOptions {
  JointVector gain;  ///< observer gain per joint [1/s], > 0; empty = 50 for every joint
  /// Subtract the link-side friction model::link_friction(dq) (the static estimate adds it).
  bool friction = true;
  /// Model mismatch on purpose (momentum method): the observer's M(q) and C(q, dq) are this
  /// multiple of the model's, as if every link's mass and inertia were identified that much off
  /// while gravity was identified separately (statically) and is exact [-], > 0. 1 = the model.
  /// With s != 1 the estimate converges to tau_ext + (s - 1) (M ddq + C dq): a fraction of the
  /// inertial torque, e.g. the joints' ringing after a tap, leaks into it (docs/simulator.md).
  double inertia_scale = 1.0;
  /// The checks of Options::validate (the method is not a field here).
  void validate(int dof) const;
  /// The gains actually used for `dof` joints (the default when `gain` is empty) [1/s].
  [[nodiscard]] JointVector gains(int dof) const;
};

/// An estimator: the method, and the observer's parameters (gain and inertia_scale matter for
/// the momentum method only). `method` selects what Estimator, estimate_log and the simulator's
/// closed loop (sim::ClosedLoopOptions::observer) run.
struct Options : ObserverOptions {
  Method method = Method::momentum;
  /// ConfigError "estimator option <field>[<joint>] = <value>: <constraint>".
  void validate(int dof) const;
};

inline constexpr double kDefaultGain = 50.0;  ///< [1/s]: 20 ms time constant

[[nodiscard]] std::string to_string(Method m);

/// Static estimate: tau_ext = g(q) + tau_f(dq) - tau_J (valid at low speed and acceleration,
/// where M ddq + C dq is negligible; in.t is not used); `rd` is built on `m`. Allocation-free
/// once tau_ext has dof entries.
void static_estimate(model::RecursiveDynamics& rd, const model::RobotModel& m, const Input& in,
                     JointVector& tau_ext, bool friction = true);

/// Joint-space generalized-momentum observer; step() is noexcept and allocation-free.
class MomentumObserver {
 public:
  /// The model must outlive the observer. Options are validated (ConfigError).
  MomentumObserver(const model::RobotModel& m, const ObserverOptions& options);
  MomentumObserver(MomentumObserver&&) noexcept;
  MomentumObserver& operator=(MomentumObserver&&) noexcept;
  ~MomentumObserver();

  /// Forget the past: the next step() takes its sample as t = 0 of the observer (p(0), r = 0).
  void reset() noexcept;
  /// One sample; returns the contact-torque estimate [Nm]. The interval to the previous sample
  /// is the samples' own t difference (any, non-uniform); a t not after the previous one
  /// restarts the integration from this sample and keeps the estimate.
  const JointVector& step(const Input& in) noexcept;
  /// Last estimate [Nm] (zeros before the second sample).
  [[nodiscard]] const JointVector& estimate() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The estimator Options::method selects, one sample at a time: the static estimate (no state)
/// or a MomentumObserver. What estimate_log runs; step() is noexcept and allocation-free.
class Estimator {
 public:
  /// The model must outlive the estimator. Options are validated (ConfigError).
  Estimator(const model::RobotModel& m, const Options& options);
  Estimator(Estimator&&) noexcept;
  Estimator& operator=(Estimator&&) noexcept;
  ~Estimator();

  [[nodiscard]] Method method() const noexcept;
  /// Momentum: MomentumObserver::reset. Static: nothing to forget (the estimate is kept).
  void reset() noexcept;
  /// One sample -> the contact-torque estimate [Nm] (static: of this sample alone).
  const JointVector& step(const Input& in) noexcept;
  /// Last estimate [Nm] (zeros before the first sample; momentum: before the second).
  [[nodiscard]] const JointVector& estimate() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The same observer for a caller that has already evaluated the dynamics over each interval (the
/// simulator, which shares one evaluation of M and C dq + g per step among arm, controller and
/// observer). Discretization (docs/simulator.md, "Shared dynamics"): over the
/// interval Delta from the previous sample, with M_mid and b_mid = C dq + g at the interval's
/// midpoint and g_mean the mean gravity torque,
///   w = s M_mid (dq_n - dq_n-1) / Delta + s b_mid + (1 - s) g_mean - (tau_J,n + tau_J,n-1) / 2
///       - tau_f((dq_n + dq_n-1) / 2),
///   r <- exp(-K Delta) r + (1 - exp(-K Delta)) w,
/// which is MomentumObserver's integral form with Mdot dq taken from the change of M over the
/// interval (Delta p - Delta M mean(dq) = mean(M) Delta dq) and the integrals by the midpoint rule:
/// second order, no acceleration. step() is noexcept and allocation-free.
class MidpointMomentumObserver {
 public:
  /// Options are validated for the model's dof (ConfigError).
  MidpointMomentumObserver(const model::RobotModel& m, const ObserverOptions& options);
  /// The next step() starts the observer (r = 0).
  void reset() noexcept;
  /// One sample at t [s]: dq [rad/s] and tau_J [Nm] at t; m_mid [kg m^2], b_mid [Nm] and g_mean
  /// [Nm] over the interval since the previous sample (ignored on the first sample after a reset
  /// or when t does not advance, which restarts the integration and keeps r).
  const JointVector& step(double t, const JointVector& dq, const JointVector& tau_J,
                          const Eigen::MatrixXd& m_mid, const JointVector& b_mid,
                          const JointVector& g_mean) noexcept;
  [[nodiscard]] const JointVector& estimate() const noexcept { return r_; }

 private:
  const model::RobotModel* m_;
  JointVector gain_;
  bool friction_;
  double scale_;
  JointVector r_, dq_prev_, tau_prev_, w_, tmp_;
  double t_prev_ = 0.0;
  bool started_ = false;
};

/// C^T(q, dq) dq [Nm], as the observer computes it: Mdot dq - C dq, Mdot dq from a central
/// difference of M along dq, M and C dq from `rd` (exposed for tests and for users checking their
/// own model; allocates its buffers on each call, unlike the observer).
void coriolis_transpose_times_dq(model::RecursiveDynamics& rd, const JointVector& q,
                                 const JointVector& dq, JointVector& out);

/// Fills tau_ext of a log from its q, dq, tau_J and records the method in the metadata extra key
/// `tau_ext_estimator`. InputError if it has no tau_J or its dof differs from the model's (naming
/// `file` when given: the file the log was read from); ConfigError for invalid options.
void estimate_log(const model::RobotModel& m, const Options& options, log::JointLog& log,
                  const std::string& file = "");

/// What estimate_logs did.
struct LogsSummary {
  std::vector<std::string> estimated;  ///< names of the logs whose tau_ext was filled
  std::vector<std::string> copied;     ///< motor logs, left unchanged
  log::Index samples = 0;              ///< rows of the estimated logs
  std::string estimator;               ///< the `tau_ext_estimator` metadata written
  /// "2 log(s), 20002 samples, tau_ext by <estimator>; 1 motor log(s) copied unchanged (a_motor)"
  /// (the last part only when there are some).
  [[nodiscard]] std::string brief_report() const;
};

/// estimate_log on every log of `logs` except the motor logs (log::is_motor_log: theta, dtheta
/// and tau_m in q / dq / tau_J, from which a tau_ext means nothing), which are left exactly as
/// they are. Throws as estimate_log does, naming the log and, when `files` is given (one per
/// log, e.g. log::list_logs' files), its file.
LogsSummary estimate_logs(const model::RobotModel& m, const Options& options,
                          std::vector<log::JointLog>& logs,
                          std::span<const std::string> files = {});

}  // namespace dteach::estimator
