#pragma once
#include <memory>
/// Contact-torque estimation from measured joint torques: what the recognizer consumes as tau_ext.
#include "dteach/core/types.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"

namespace dteach::estimator {

enum class Method { static_model, momentum };

/// Generalized-momentum observer options (De Luca et al.): r = K (p - p0 - int(tau_J - C^T dq... ))
struct Options {
  Method method = Method::momentum;
  JointVector gain;  ///< observer gain per joint [1/s]; empty = 50 for every joint
  void validate(int dof) const;  ///< ConfigError naming field, joint, value
};

/// Static estimate: tau_ext = tau_J - g(q) - tau_f(dq) (valid at low speed).
void static_estimate(model::Workspace& ws, const model::RobotModel& m, const JointVector& q,
                     const JointVector& dq, const JointVector& tau_J, JointVector& tau_ext);

/// Joint-space generalized-momentum observer; step() is noexcept and allocation-free.
class MomentumObserver {
 public:
  MomentumObserver(const model::RobotModel& m, Options options);
  void reset(const JointVector& q, const JointVector& dq) noexcept;
  /// One sample at time t [s]; returns the contact-torque estimate [Nm].
  const JointVector& step(double t, const JointVector& q, const JointVector& dq,
                          const JointVector& tau_J) noexcept;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

/// Fills tau_ext of a log from its tau_J (InputError if it has no tau_J).
void estimate_log(const model::RobotModel& m, const Options& options, log::JointLog& log);

}  // namespace dteach::estimator
