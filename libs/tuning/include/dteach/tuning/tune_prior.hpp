#pragma once
/// The second-threshold rule of a tuning prior (`dteach tune --c2-mode / --tau-r /
/// --transmission`, `dteach.tune(c2_mode=, tau_r=, transmission=)`): one place, so that the
/// command and the Python call tune the same prior.
#include <functional>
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

}  // namespace dteach::tuning
