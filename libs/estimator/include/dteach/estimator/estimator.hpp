#pragma once
/// Contact-torque estimation from measured joint torques: what the recognizer consumes as tau_ext.
///
/// Sign convention (both methods): the link dynamics are
///   M(q) ddq + C(q, dq) dq + g(q) + tau_f(dq) = tau_J + tau_ext,
/// so tau_ext is the torque the environment (the human) applies at the joints: a force F
/// pushing a point of the arm gives tau_ext = J^T F. tau_f is the calibration's friction model
/// (model::friction) at the link velocity, on the link side of the torque sensor as in Gaz et al.
/// 2019, where it was identified from tau_J. Details and checks: docs/controller.md.
#include <memory>
#include <string>

#include "dteach/core/types.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"

namespace dteach::estimator {

enum class Method { static_model, momentum };

/// Generalized-momentum observer (De Luca & Mattone 2003), p = M(q) dq:
///   r(t) = K [p(t) - p(0) - int_0^t (tau_J + C^T(q, dq) dq - g(q) - tau_f(dq) + r) ds],
/// i.e. dr/dt = K (tau_ext - r): each joint's estimate is tau_ext through a first-order lag 1/K.
struct Options {
  Method method = Method::momentum;
  JointVector gain;      ///< observer gain per joint [1/s], > 0; empty = 50 for every joint
  bool friction = true;  ///< subtract the calibration's friction model tau_f(dq)
  /// ConfigError "estimator option <field>[<joint>] = <value>: <constraint>".
  void validate(int dof) const;
  /// The gains actually used for `dof` joints (the default when `gain` is empty) [1/s].
  [[nodiscard]] JointVector gains(int dof) const;
};

inline constexpr double kDefaultGain = 50.0;  ///< [1/s]: 20 ms time constant

[[nodiscard]] std::string to_string(Method m);

/// Static estimate: tau_ext = g(q) + tau_f(dq) - tau_J (valid at low speed and acceleration,
/// where M ddq + C dq is negligible). Allocation-free once tau_ext has dof entries.
void static_estimate(model::Workspace& ws, const model::RobotModel& m, const JointVector& q,
                     const JointVector& dq, const JointVector& tau_J, JointVector& tau_ext,
                     bool friction = true);

/// Joint-space generalized-momentum observer; step() is noexcept and allocation-free.
class MomentumObserver {
 public:
  /// The model must outlive the observer. Options are validated (ConfigError); the method field
  /// is ignored (this is the momentum method).
  MomentumObserver(const model::RobotModel& m, Options options);
  MomentumObserver(MomentumObserver&&) noexcept;
  MomentumObserver& operator=(MomentumObserver&&) noexcept;
  ~MomentumObserver();

  /// Forget the past: the next step() takes its sample as t = 0 of the observer (p(0), r = 0).
  void reset() noexcept;
  /// One sample at time t [s] (q [rad], dq [rad/s], tau_J [Nm], dof entries each); returns the
  /// contact-torque estimate [Nm]. The interval to the previous sample is the samples' own
  /// t difference (any, non-uniform); a t not after the previous one restarts the integration
  /// from this sample and keeps the estimate.
  const JointVector& step(double t, const JointVector& q, const JointVector& dq,
                          const JointVector& tau_J) noexcept;
  /// Last estimate [Nm] (zeros before the second sample).
  [[nodiscard]] const JointVector& estimate() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// C^T(q, dq) dq [Nm], as the observer computes it: Mdot dq - C dq, Mdot dq from a central
/// difference of M along dq (exposed for tests and for users checking their own model; allocates
/// its buffers on each call, unlike the observer).
void coriolis_transpose_times_dq(model::Workspace& ws, const JointVector& q, const JointVector& dq,
                                 JointVector& out);

/// Fills tau_ext of a log from its q, dq, tau_J and records the method in the metadata extra key
/// `tau_ext_estimator`. InputError if it has no tau_J or its dof differs from the model's;
/// ConfigError for invalid options.
void estimate_log(const model::RobotModel& m, const Options& options, log::JointLog& log);

}  // namespace dteach::estimator
