#pragma once
/// The behaviour state machines (libs/behavior) in closed loop with the simulated robot: a
/// sim::Supervisor that runs like the paper's host computer (Fig. 2) at host_hz (100 Hz by
/// default, the paper's link rate). At each host tick it reads what a real host reads (measured
/// q, dq and the observer's tau_ext of the last control period, the controller's e-stop flag),
/// steps the teaching or playback machine, and sends the mode and set point; between ticks the
/// set point is extrapolated at the commanded velocity (the controller-side interpolator).
/// Teaching: RunTeach -> log + timeline + taught trajectories. Playback: RunReplay -> log +
/// timeline + statistics (collisions, stopping, tracking error). docs/behavior.md.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/behavior/audit.hpp"
#include "dteach/behavior/defaults.hpp"
#include "dteach/behavior/events.hpp"
#include "dteach/behavior/playback.hpp"
#include "dteach/behavior/teaching.hpp"
#include "dteach/behavior/trajectory.hpp"
#include "dteach/sim/scenario.hpp"

namespace dteach::sim {

/// Outcome of a session: the simulation's own (ok, unstable) or a failure of the host.
enum class SessionStatus : std::uint8_t {
  ok,
  unstable,         ///< the simulation diverged (ScenarioStatus::unstable)
  segment_dropped,  ///< a finished teaching segment could not be copied (out of memory)
  events_dropped,   ///< the timeline's fixed capacity was exhausted; later events are lost
};
[[nodiscard]] std::string_view to_string(SessionStatus s) noexcept;

/// What the host saw and decided at each tick (for tests and statistics).
struct SessionTrace {
  int dof = 0;
  std::vector<double> t;                  ///< [s]
  std::vector<log::BehaviorState> state;  ///< after the tick's step
  std::vector<controller::Mode> mode;     ///< commanded
  std::vector<long long> point;           ///< playback: newest point passed (-1 none)
  std::vector<double> q_set;              ///< ticks x dof [rad], commanded at the tick
  std::vector<double> q;                  ///< ticks x dof [rad], measured at the tick
  std::vector<double> dq;                 ///< ticks x dof [rad/s], measured at the tick
  std::vector<double> tau_ext;            ///< ticks x dof [Nm], the observer's, as the host saw it
  std::vector<double> dq_norm;            ///< ||dq|| [rad/s]
  std::vector<unsigned char> tap_since_lock;  ///< teaching: a double tap since the last lock
  [[nodiscard]] std::size_t size() const noexcept { return t.size(); }
};

struct TeachOptions {
  /// Fig. 10 machine; default behavior::default_teaching_params() (the recognizer of
  /// calibration/panda-sim.yaml).
  behavior::TeachingParams teaching = default_teaching();
  double host_hz = 100.0;  ///< must divide the scenario's control rate [Hz]
  /// Timeline capacity [events], reserved before the run (H4); 0: ticks x kMaxEventsPerStep,
  /// at most kMaxTimelineEvents. Overflow: status events_dropped.
  std::size_t max_events = 0;
  /// ConfigError naming the field (teaching params for dof; host rate against control_hz).
  void validate(int dof, double control_hz) const;
  [[nodiscard]] static behavior::TeachingParams default_teaching();
};

/// Default timeline capacity cap [events] (H4): 2^16 (~14 MB); a session of a few minutes
/// has well under a thousand events.
inline constexpr std::size_t kMaxTimelineEvents = 65536;

struct TeachSummary {
  SessionStatus status = SessionStatus::ok;
  std::string message;
  ScenarioSummary run;  ///< the log: state column = the machine's state
  std::vector<behavior::Event> timeline;
  std::vector<behavior::Trajectory> trajectories;  ///< one per saved segment, filtered
  SessionTrace trace;
  long long events_dropped = 0;  ///< timeline events lost to the capacity (status events_dropped)
  [[nodiscard]] bool ok() const noexcept { return status == SessionStatus::ok; }
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;  ///< + the timeline table
};

/// Runs `scenario` with the teaching machine commanding the controller (its scripted `mode:`
/// and `move:` entries are overridden). ConfigError for bad options.
[[nodiscard]] TeachSummary RunTeach(
    const Scenario& scenario, const TeachOptions& options,  // NOLINT(readability-identifier-naming)
    const model::RobotModel* model = nullptr);

struct ReplayOptions {
  /// Fig. 11 machine; default behavior::default_playback_params() with the e-stop speed of the
  /// simulator's controller (panda_sim_controller_params().estop_speed).
  behavior::PlaybackParams playback = default_playback();
  double host_hz = 100.0;  ///< must divide the scenario's control rate [Hz]
  /// Timeline capacity [events] (as TeachOptions::max_events).
  std::size_t max_events = 0;
  /// via-point mode: this many via points of the trajectory, evenly spaced in index, first and
  /// last kept; 2 (default): start -> end, the paper's single-point positioning (P7); 0: all
  int via_points = 2;
  /// point whose Cartesian error / stopping distance is reported, in the last link's frame [m]
  Eigen::Vector3d tip_point{0.0, 0.0, 0.1};
  /// Start at the trajectory's last point instead of the scenario's initial_q (the paper's
  /// replay starts where teaching ended).
  bool start_at_end = false;
  void validate(int dof, double control_hz) const;
  [[nodiscard]] static behavior::PlaybackParams default_playback();
};

/// One collision reaction, from detection to the hand-over to compliant.
struct CollisionStats {
  double t_detected = 0.0;    ///< [s]
  int joint = -1;             ///< 0-based joint that crossed its threshold
  double tau_detected = 0.0;  ///< its |tau_ext| [Nm]
  double threshold = 0.0;     ///< [Nm]
  std::string cause;          ///< scenario entry in contact (obstacle, push, tap, ...) or "unknown"
  double t_contact = std::numeric_limits<double>::quiet_NaN();  ///< first true contact [s]
  /// peak contact force of that entry [N] (obstacle: simulated contact force; push/tap: the
  /// scripted peak when fixed); NaN when unknown
  double force_peak_n = std::numeric_limits<double>::quiet_NaN();
  double tau_peak = 0.0;       ///< max_j |tau_ext_j| from contact to stopped [Nm]
  double tau_true_peak = 0.0;  ///< max_j |tau_ext_true_j| over the same window [Nm]
  double stop_time_s = std::numeric_limits<double>::quiet_NaN();  ///< detection -> stopped [s]
  double stop_distance_rad = 0.0;  ///< max_i |q_i(stopped) - q_i(detected)| [rad]
  double stop_distance_m = 0.0;    ///< tip displacement over the same interval [m]
  bool timed_out = false;          ///< the e-stop ended by estop_max_s, not by stopping
};

struct ReplayStats {
  std::vector<CollisionStats> collisions;
  double max_tracking_error_rad = 0.0;  ///< max over tracking ticks of max_i |q_set_i - q_i| [rad]
  double max_tracking_error_m = 0.0;    ///< same at the tip [m]
  double t_done = std::numeric_limits<double>::quiet_NaN();  ///< end of the trajectory [s]
  long long restarts = 0;
  long long points = 0;  ///< trajectory points
  /// distinct points commanded in tracking / via point: every point from the newest one of the
  /// previous tick to this tick's, the ones erased at a collision (before the break point), the
  /// last one at DONE
  long long points_executed = 0;
  [[nodiscard]] std::string report() const;  ///< human-readable, with ISO/TS 15066 reminders
  [[nodiscard]] std::string json() const;
};

struct ReplaySummary {
  SessionStatus status = SessionStatus::ok;
  std::string message;
  ScenarioSummary run;
  std::vector<behavior::Event> timeline;
  ReplayStats stats;
  SessionTrace trace;
  long long events_dropped = 0;  ///< timeline events lost to the capacity (status events_dropped)
  [[nodiscard]] bool ok() const noexcept { return status == SessionStatus::ok; }
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Plays `traj` back on the simulated robot through `scenario`'s interactions (obstacles,
/// pushes, taps; its `mode:` / `move:` entries are overridden). InputError if the trajectory's
/// dof differs from the model's.
[[nodiscard]] ReplaySummary RunReplay(
    const Scenario& scenario,
    const behavior::Trajectory& traj,  // NOLINT(readability-identifier-naming)
    const ReplayOptions& options, const model::RobotModel* model = nullptr);

}  // namespace dteach::sim
