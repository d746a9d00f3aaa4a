#pragma once
/// Excitation for identification (docs/identification.md, "Excitation"): a Fourier-series joint
/// trajectory (Swevers et al. 1997) inside the position, velocity and torque limits, chosen for
/// a low regressor condition number, then followed by the simulated closed loop of the model
/// (position mode, 1 kHz), with an optional section of taps on the held arm for the elasticity.
/// The result is a link log and its motor log (identify.hpp).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {

struct ExcitationOptions {
  std::uint64_t seed = 1;          ///< design and sensor-noise streams
  double duration_s = 60.0;        ///< Fourier part [s], > 0 (whole periods of 1 / base_frequency)
  double base_frequency_hz = 0.1;  ///< f0 [Hz], > 0
  int harmonics = 5;               ///< per joint, 1..20
  double ramp_s = 2.0;             ///< smooth start and end (quintic envelope) [s], >= 0
  double margin = 0.8;             ///< fraction of each limit (range, dq_max, tau_max) used, (0, 1]
  int candidates = 24;             ///< random starts of the design, >= 1
  int refinements = 120;           ///< random-perturbation steps after the best start, >= 0
  int design_samples = 150;        ///< trajectory samples in the condition number, >= 20
  double log_rate_hz = 1000.0;     ///< must divide 1000 (the control rate)
  int taps = 6;                    ///< taps on the held arm after the motion (0: none), 0..50
  double tap_peak_n = 40.0;        ///< [N], > 0
  double tap_duration_s = 0.02;    ///< half-sine [s], in (0, 0.2]
  double tap_spacing_s = 1.0;      ///< [s], >= 0.5
  double noise_scale = 1.0;        ///< x calibration torque_noise, >= 0
  std::string name = "excitation";  ///< link log name (motor log: name + "_motor")
  /// ConfigError "excitation option <field> = <value>: <constraint>".
  void validate() const;
};

/// q_j(t) = q0_j + w(t) sum_k (a_jk sin(2 pi k f0 t) + b_jk cos(2 pi k f0 t)) - w(t) sum_k b_jk,
/// w the quintic envelope (0 -> 1 over ramp_s, 1 -> 0 over the last ramp_s), so the motion
/// starts and ends at rest at q0.
struct FourierTrajectory {
  double f0 = 0.1, duration_s = 60.0, ramp_s = 2.0;
  JointVector q0;
  Eigen::MatrixXd a, b;  ///< dof x harmonics [rad]
  void evaluate(double t, JointVector& q, JointVector& dq, JointVector& ddq) const;
};

struct ExcitationSummary {
  FourierTrajectory trajectory;
  double condition_number = 0.0;  ///< design measure (identify.hpp's, on the design samples)
  int base_rank = 0;              ///< identifiable inertial combinations of the model
  double position_use = 0.0, velocity_use = 0.0, torque_use = 0.0;  ///< max fraction of limits
  double tracking_rms = 0.0;        ///< RMS of q_set - q in the simulation [rad]
  std::vector<log::JointLog> logs;  ///< link log, then its motor log
  std::string message;
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Designs the trajectory for `m` and simulates `m` following it. Deterministic in the options.
[[nodiscard]] ExcitationSummary DesignExcitation(const ExcitationOptions& options, const model::RobotModel& m);

}  // namespace dteach::identification
