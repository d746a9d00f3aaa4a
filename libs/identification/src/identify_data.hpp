#pragma once
// Private to the identification sources: logs turned into filtered, uniform, contact-free samples.
#include <string>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/log/log.hpp"
#include "dteach/identification/identify.hpp"

namespace dteach::identification::detail {

struct Prepared {
  int dof = 0;
  double h = 0.0;  // grid step [s]
  bool has_motor = false;
  // Filtered samples on uniform grids (contact-free, away from segment ends), row = sample.
  SampleMatrix q, dq, ddq, tau;
  SampleMatrix theta, dtheta, ddtheta, tau_m;  // motor side, same rows (empty without motor logs)
  // Raw rows for the joint (elasticity) regression: every finite row of logs with a motor log.
  SampleMatrix raw_q, raw_dq, raw_theta, raw_dtheta, raw_tau;
  // Ringing windows after taps: raw tau_J high-passed, one matrix per window.
  std::vector<SampleMatrix> tap_windows;
  double noise_sd_max = 0.0;
  Eigen::VectorXd range;      // per joint range of q over all finite rows [rad]
  Eigen::VectorXd speed_max;  // per joint max |dq| [rad/s]
  std::vector<std::string> warnings;
  int link_logs = 0;
  int motor_logs = 0;
  int threads = 1;  // for the regressor passes (IdentifyOptions::threads)
};

/// need_motor: InputError when a link log has no motor log.
Prepared prepare(const IdentifyOptions& o, int dof, const std::vector<double>& noise_sd,
                 std::span<const log::JointLog> logs, bool need_motor, bool keep_raw);

}  // namespace dteach::identification::detail
