#pragma once
/// The second-threshold rule of a tuning prior (`dteach tune --c2-mode / --tau-r /
/// --transmission`, `dteach.tune(c2_mode=, tau_r=, transmission=)`): one place, so that the
/// command and the Python call tune the same prior.
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::tuning {

/// One joint's transmission: a calibration's K, D, B (libs/model's JointCalibration; tuning
/// knows no robot model).
struct Transmission {
  std::string joint;           ///< joint name, for messages
  double stiffness = 0.0;      ///< K [Nm/rad]
  double damping = 0.0;        ///< D [Nm s/rad]
  double motor_inertia = 0.0;  ///< B [kg m^2]
};

/// c2_mode decay's tau_r [s]: the slowest ringing envelope of the joints (2 B / D,
/// recognizer::decay_time_constant(); docs/recognizer.md "Beyond the paper: decay-aware c2"), so
/// that the threshold follows the ringing of whichever joint is the receptor no faster than it
/// decays. ConfigError "joint '<name>' of <origin>: <reason>" for a joint that does not ring.
[[nodiscard]] double transmission_tau_r(std::span<const Transmission> joints,
                                        std::string_view origin);

/// Sets `prior`'s c2_mode to `mode` (constant or decay; empty: the prior's own). In decay mode
/// its tau_r becomes `tau_r()` [s] (called only then: it may read a transmission) and its a_min
/// is clamped to a (a constant-mode prior's a_min is only a start: the floor may not exceed a).
/// Returns whether `prior` is now in decay mode. ConfigError for an unknown mode.
bool set_second_threshold(recognizer::Params& prior, std::string_view mode,
                          const std::function<double()>& tau_r);

/// tune's second-threshold options as a caller received them.
struct SecondThresholdOptions {
  std::string mode;              ///< constant or decay; empty: each prior's own
  std::optional<double> tau_r;   ///< [s]; none: from the transmission
  bool transmission = false;     ///< whether a transmission calibration was given
};

/// How the caller spells those options in its messages: the command's {"--tau-r",
/// "--transmission", "--c2-mode decay"}, the Python call's {"tau_r", "transmission",
/// "c2_mode='decay'"}.
struct SecondThresholdNames {
  std::string_view tau_r;
  std::string_view transmission;
  std::string_view decay;
};

/// Checks `o` and applies it to each of `priors` with set_second_threshold(): tau_r is o.tau_r,
/// else `transmission_tau_r()` [s] (called only for a decay prior: it may read a file). The
/// command and the Python call share it so that both refuse the same combinations:
/// ConfigError "tune <tau_r> and <transmission>: give one (...)" when both are given (the
/// transmission only computes tau_r), "tune <tau_r> / <transmission>: only with <decay> (or a
/// decay prior)" when either is given and a prior is not in decay mode afterwards.
void set_second_thresholds(std::span<recognizer::Params* const> priors,
                           const SecondThresholdOptions& o, const SecondThresholdNames& names,
                           const std::function<double()>& transmission_tau_r);

}  // namespace dteach::tuning
