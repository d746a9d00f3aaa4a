#pragma once
/// Identification of the load on the flange with the arm's parameters held
/// (docs/identification.md, "Payload identification"; `dteach identify --payload-only`).
///
/// The load's ten inertial parameters, written in the flange frame, enter the dynamics through
/// the last moving link's regressor columns (a fixed linear map from the flange frame to that
/// link's frame). With every arm parameter held at the model's (links without the payload, and the
/// link-side friction as the calibration has it), what the load explains is
///   tau_J - (Y(q, dq, ddq) pi_arm + tau_f,link(dq)) = Y_last(q, dq, ddq) L pi_load,
/// a least-squares problem in at most 10 unknowns: mass and CoM always (the inertia about the
/// CoM held), the inertia too when asked and when the excitation determines it.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "dteach/identification/filter.hpp"
#include "dteach/identification/regressor.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {

struct PayloadIdentifyOptions {
  /// Also fit the inertia about the CoM (6 entries); off: held at the model's payload inertia
  /// (zero without one). Even when on, it is only taken when the logs determine it (see
  /// PayloadIdentifySummary::inertia_identified).
  bool inertia = false;
  /// Zero-phase low-pass before differentiation (the same as the arm identification's).
  FilterOptions filter;
  double label_margin_s = 0.3;  ///< samples within a label +- this are not contact-free [s], >= 0
  /// Largest relative standard error of the inertia's principal moments that still counts as
  /// determined by the logs [-], > 0.
  double inertia_max_rel_sd = 0.25;
  /// ConfigError "identify payload option <field> = <value>: <constraint>".
  void validate() const;
};

struct PayloadIdentifySummary {
  model::Payload payload;  ///< the identified load (name "identified"), flange frame
  double mass_sd = 0.0;    ///< standard error of the mass [kg]
  Eigen::Vector3d com_sd = Eigen::Vector3d::Zero();  ///< standard errors of the CoM [m]
  /// Standard errors of (ixx, ixy, ixz, iyy, iyz, izz) about the CoM [kg m^2]; NaN when the
  /// inertia was held.
  Eigen::Matrix<double, 6, 1> inertia_sd;
  bool inertia_requested = false;
  bool inertia_identified = false;  ///< fitted and determined by the logs (else held)
  /// cond of the column-scaled load regressor (all 10 columns) [-]: large = some load parameter
  /// barely changes the torques of this excitation.
  double condition_number = 0.0;
  long long samples = 0;  ///< contact-free samples used
  double rate_hz = 0.0;   ///< grid the logs were resampled to [Hz]
  /// RMS per joint of tau_J minus the model torque with no payload / with the identified one [Nm]
  Eigen::VectorXd tau_rms_without, tau_rms_with;
  std::vector<std::string> warnings;

  /// One line: "identify payload: m = 0.731 +- 0.002 kg, CoM (x, y, z) +- (..) mm, ..."
  [[nodiscard]] std::string brief_report() const;
  /// brief_report, the residuals per joint, the conditioning and the warnings.
  [[nodiscard]] std::string full_report() const;
};

/// The linear map from a body's ten parameters in the flange frame to the same body's parameters
/// in the last moving link's frame, `flange` being the flange pose in that frame (regressor.hpp's
/// parameter order: [m, m c, I about the frame origin]).
[[nodiscard]] Eigen::Matrix<double, kLinkParams, kLinkParams> flange_to_link_map(
    const Eigen::Isometry3d& flange);

/// Identifies the flange load from the link logs `logs` (motor logs are ignored) with the arm of
/// `arm` held (its own payload, if any, is not used except for the held inertia). InputError for
/// unusable data (no link log, wrong dof, fewer than 100 contact-free samples, no motion) and when
/// the load's mass is not determined.
[[nodiscard]] PayloadIdentifySummary IdentifyPayload(const PayloadIdentifyOptions& options,
                                                     const model::RobotModel& arm,
                                                     std::span<const log::JointLog> logs);

/// The payload file of the result (model::parse_payload / `--payload FILE` read it; its payload
/// map also fits under a calibration's `model.payload`), with comments naming the logs and the
/// standard errors.
[[nodiscard]] std::string payload_yaml(const PayloadIdentifySummary& s,
                                       const std::vector<std::string>& logs,
                                       const std::string& arm_source);

}  // namespace dteach::identification
