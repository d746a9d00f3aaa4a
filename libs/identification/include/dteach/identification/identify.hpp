#pragma once
/// Identification of a robot's dynamic parameters from joint logs with Ceres
/// (docs/identification.md): link inertial parameters (physically consistent log-Cholesky
/// parameterization of each link's pseudo-inertia, or the identifiable base combination),
/// per-joint friction with the reflected motor inertia, and joint elasticity (K, D) with the
/// measured ringing attenuation per period that the recognizer's `a` must exceed.
///
/// Which signal identifies what (friction split by the calibration's link share, docs/model.md
/// "Friction"; the Panda's is all on the link side, in tau_J):
///   link side   tau_J = M(q) ddq + C(q, dq) dq + g(q) [+ tau_f,link(dq)]     -> inertial (+ link
///   friction) motor side  tau_m - tau_J = B ddtheta + tau_f(dtheta)                  -> B, motor
///   friction joint       tau_J = K (theta - q) + D (dtheta - dq)                     -> K, D
/// The motor side needs a *motor log* next to the link log: same timestamps, named
/// `<link log name>_motor`, metadata extra `dteach_log_kind: motor`, whose q / dq / tau_J
/// columns hold theta [rad], dtheta [rad/s] and the motor torque command tau_m [Nm] (held from
/// its row's time to the next row's). `dteach synth excitation` writes both.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "dteach/core/progress.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"
#include "dteach/identification/filter.hpp"

namespace dteach::identification {

/// Name suffix and metadata of motor logs (see the file comment; defined in dteach::log).
using log::kLogKindKey;
using log::kLogKindMotor;
using log::kMotorLogSuffix;

/// physical: log-Cholesky, every link physically consistent (written to the calibration);
/// base: unconstrained linear fit of the identifiable combination (its parameters are reported;
/// the calibration takes them only when every link comes out consistent, otherwise a warning).
enum class InertialMode { physical, base };
enum class FrictionModel { sigmoid, coulomb_viscous, stribeck };
/// motor: from motor logs (tau_m - tau_J); link: inside the tau_J regression, in the friction
/// model's form (the sigmoid: phi1 a column, phi2 and phi3 refitted between linear solves; B still
/// from motor logs when they exist); automatic: motor when every link log has its motor log and
/// some joint has a motor share, else link.
enum class FrictionSide { automatic, motor, link };
enum class RobustLoss { none, huber, cauchy };

struct IdentifyOptions {
  bool inertial = true;     ///< link inertial parameters
  bool friction = true;     ///< friction (and, motor side, the motor inertia B)
  bool elasticity = false;  ///< K, D and the ringing attenuation (needs motor logs)
  InertialMode inertial_mode = InertialMode::physical;
  FrictionModel friction_model = FrictionModel::sigmoid;
  FrictionSide friction_side = FrictionSide::automatic;
  /// Zero-phase low-pass applied to every signal before differentiation (docs: why 15 Hz).
  FilterOptions filter;
  double label_margin_s = 0.3;  ///< samples within a label +- this are not contact-free [s], >= 0
  /// Regularization toward the initial parameters, relative to the data's own scale [-], >= 0.
  /// It only decides the directions the data cannot see (docs/identification.md).
  double prior_weight = 1e-6;
  RobustLoss loss = RobustLoss::none;
  double loss_scale = 0.1;      ///< robust loss scale [Nm], > 0
  int max_iterations = 1000;    ///< Ceres iterations per problem, >= 1
  double min_range_rad = 0.02;  ///< a joint whose range is below this "never moves" [rad], > 0
  /// Recognizer `a` to check against the measured attenuation; <= 0: Table 2's 0.99.
  double recognizer_a = 0.0;
  /// Threads for the regressor passes, >= 1; the results are the same bits for any count.
  int threads = 1;
  /// ConfigError "identify option <field> = <value>: <constraint>".
  void validate() const;
};

/// One identified scalar.
struct ParameterEstimate {
  std::string name;  ///< e.g. "panda_link3.m", "panda_joint2.phi1", "panda_joint5.K"
  double initial = 0.0;
  double value = 0.0;
  double stddev =
      0.0;  ///< from ceres::Covariance, scaled by the residual variance; NaN if not available
};

/// One identified base parameter (docs/identification.md, "Base parameters"): a combination of
/// standard parameters that the logs determine, e.g. "panda_link1.Izz + 0.0137 panda_link2.m".
struct BaseParameterEstimate {
  std::string name;  ///< its leading (independent) parameter, e.g. "panda_link1.Izz"
  std::string combination;  ///< the combination written out
  double initial = 0.0;
  double value = 0.0;
  double stddev = 0.0;  ///< NaN if not available
  /// RMS over the training samples and joints of the torque one unit of it produces [Nm per
  /// unit]: an error e in it changes the predicted tau_J by e times this (RMS).
  double torque_per_unit = 0.0;
};

struct ElasticityResult {
  std::string joint;
  double stiffness = 0.0;     ///< K [Nm/rad]
  double damping = 0.0;       ///< D [Nm s/rad]
  double stiffness_sd = 0.0;  ///< [Nm/rad]
  double damping_sd = 0.0;    ///< [Nm s/rad]
  /// Median ratio of successive same-sign peaks of the tau_J ringing after taps [-]; NaN when
  /// the logs have no ringing on this joint above 10 x the noise.
  double attenuation = 0.0;
  int periods = 0;  ///< peak ratios behind `attenuation`
  /// exp(-2 pi zeta / sqrt(1 - zeta^2)), zeta = D / (2 sqrt(K B)) (motor against a locked link) [-]
  double attenuation_model = 0.0;
};

struct IdentifySummary {
  enum class Status { converged, no_convergence };
  Status status = Status::converged;
  std::string message;
  model::Calibration calibration;  ///< the initial calibration with the identified values
  std::vector<std::string> warnings;
  std::vector<ParameterEstimate> parameters;
  long long samples = 0;  ///< contact-free samples used (link side)
  double rate_hz = 0.0;   ///< grid the logs were resampled to [Hz]
  // Inertial problem.
  bool inertial_done = false;
  int base_rank = 0;  ///< identifiable combinations (numerical rank of the regressor)
  int inertial_params = 0;
  /// cond of the column-scaled regressor restricted to its identifiable subspace [-]
  double condition_number = 0.0;
  /// The identified base parameters, and their map from the link-side parameter vector (10 per
  /// link, then per joint with link friction its linear coefficients: sigmoid phi1; coulomb:
  /// coulomb, viscous, offset; stribeck: + stribeck_torque): beta = base_map theta.
  std::vector<BaseParameterEstimate> base_parameters;
  Eigen::MatrixXd base_map;
  int inertial_iterations = 0;  ///< Ceres iterations of the last linear solve
  /// Shape refits of the link-side friction (the sigmoid's phi2, phi3) before the final linear
  /// solve; 0 without link friction or with the linear Coulomb model.
  int link_friction_rounds = 0;
  std::string inertial_termination;
  Eigen::VectorXd tau_rms_initial, tau_rms_final;  ///< link-side residual per joint [Nm]
  // Friction.
  bool friction_done = false;
  FrictionSide friction_side = FrictionSide::motor;
  Eigen::VectorXd motor_rms_initial, motor_rms_final;  ///< motor-side residual per joint [Nm]
  // Elasticity.
  bool elasticity_done = false;
  std::vector<ElasticityResult> elasticity;
  double recognizer_a = 0.99;
  bool a_safe = true;  ///< a > every measured attenuation

  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Identifies from `logs` (link logs and their motor logs, any order) starting at `initial`.
/// InputError for unusable data (no link log, wrong dof, every joint static, elasticity without
/// motor logs, ...); warnings for what cannot be identified (named). `progress` counts Ceres
/// solves: (0, total) once the logs are prepared, then one unit per solve (each IRLS pass of the
/// inertial problem, of each moving joint's motor-side problem, and each joint's elasticity). With
/// a link-side sigmoid the inertial problem counts its 30 possible rounds; the rounds it did not
/// need are counted as done in one step.
[[nodiscard]] IdentifySummary Identify(const IdentifyOptions& options,
                                       const model::RobotModel& initial,
                                       std::span<const log::JointLog> logs,
                                       const Progress& progress = {});

/// Prediction quality of a model on (held-out) logs, contact-free samples only.
struct EvaluationReport {
  long long samples = 0;
  Eigen::VectorXd tau_rms;      ///< link side: filtered tau_J - (Y pi + link friction) [Nm]
  Eigen::VectorXd motor_rms;    ///< motor side (empty without motor logs) [Nm]
  Eigen::VectorXd tau_ext_rms;  ///< momentum observer's tau_ext on contact-free motion [Nm]
};
[[nodiscard]] EvaluationReport evaluate(const IdentifyOptions& options, const model::RobotModel& m,
                                        std::span<const log::JointLog> logs);

}  // namespace dteach::identification
