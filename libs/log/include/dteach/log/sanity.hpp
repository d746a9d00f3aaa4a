#pragma once
/// Sanity checks of a log against what a robot can do: the unit mistakes that otherwise pass
/// silently (timestamps in ms read as s, angles in degrees read as rad, torques in another
/// unit, a tau_ext channel that was never recorded, a log of another robot). Run by every
/// command that reads logs unless --no-sanity; docs/formats.md "Sanity checks".
#include <string>
#include <vector>

#include "dteach/log/columns.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log {

/// What the robot model says a log may hold. Empty vectors (or a joint's 0 limits) are not
/// checked, so logs of robots without a model get only the model-free checks.
struct RobotLimits {
  std::string robot;            ///< the model's robot name ("panda"); empty = no model
  std::vector<double> q_min;    ///< per joint [rad]
  std::vector<double> q_max;    ///< per joint [rad]
  std::vector<double> dq_max;   ///< per joint [rad/s]
  std::vector<double> tau_max;  ///< per joint [Nm]
};

struct SanityOptions {
  /// Samples read from the start of the log (unit mistakes are global, so a prefix shows them
  /// without a second pass over a big log): 2^17 = 131 s at 1 kHz.
  Index max_samples = Index{1} << 17;
  /// A joint outside [q_min, q_max] by more than this share of its range is refused.
  double q_range_tolerance = 0.1;
  /// |dq| above this multiple of dq_max, |tau| above this multiple of tau_max are refused.
  double limit_factor = 3.0;
  /// The unit a column map read the time column in: a unit hint names the unit to give in its
  /// place (it named one relative to the applied unit: "ms" on ns data suggested "us").
  TimeUnit time_unit = TimeUnit::s;
  void validate() const;  ///< ConfigError naming the field
};

enum class Severity { warning, error };

struct SanityFinding {
  Severity severity = Severity::warning;
  std::string message;  ///< one line naming the file, log, channel, value and the likely cause
};

/// Reads up to options.max_samples samples from `reader` (a freshly opened reader; it is
/// consumed) and checks them. Errors are findings where the result would be wrong, warnings
/// where the data are usable. `limits` may be null (model-free checks only).
[[nodiscard]] std::vector<SanityFinding> check_sanity(LogReader& reader, const RobotLimits* limits,
                                                      const SanityOptions& options = {});

/// Opens `ref` with `read` and checks it.
[[nodiscard]] std::vector<SanityFinding> check_log_sanity(const LogRef& ref, const ReadOptions& read,
                                                          const RobotLimits* limits,
                                                          const SanityOptions& options = {});

/// The median time step [s] below which, and at or above which, timestamps are taken for a
/// wrong unit: 10 us (100 kHz) and 1 s (a robot log at 1 Hz shows no tap; 1 kHz in ms is 1).
inline constexpr double kMinPlausibleStep = 1e-5;
inline constexpr double kMaxPlausibleStep = 1.0;

}  // namespace dteach::log
