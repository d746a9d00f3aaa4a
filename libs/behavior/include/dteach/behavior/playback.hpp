#pragma once
/// The playback state machine of Fig. 11 (paper Section IV.C): BACK_TO_START (joint-space linear
/// interpolation to the first point within velocity and acceleration limits), TRACKING (the
/// taught points at their taught timing) or VIA_POINT ("spline interpolate and move"), a
/// collision (some |tau_ext_i| over its threshold) -> EMERGENCY_STOP until ||dq|| < eps ->
/// COMPLIANT (request to clear) -> restart on a recognized double tap (the executed points are
/// erased, the break point is the new start) -> ... -> DONE. Choices: docs/behavior.md (P1-P10).
#include <span>
#include <vector>

#include "dteach/behavior/events.hpp"
#include "dteach/behavior/trajectory.hpp"
#include "dteach/controller/controller.hpp"
#include "dteach/core/types.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::behavior {

enum class PlaybackMode : std::uint8_t {
  tracking,   ///< the taught points at their taught timing
  via_point,  ///< the points as via points of a cubic spline timed by the limits
};

struct PlaybackParams {
  /// restart double tap (default: Table 2); with per-state sets the locked one, as playback has
  /// no force-free state (docs/behavior.md, T10)
  recognizer::Params recognizer;
  /// standstill offset removal of tau_ext before everything else (default: none)
  recognizer::OffsetParams offset;
  PlaybackMode mode = PlaybackMode::tracking;
  /// collision when |tau_ext_i| exceeds this [Nm], per joint (default: Table 2's c1)
  std::vector<double> collision_threshold = {8, 8, 4, 4, 2, 2, 1};
  std::vector<double> v_max = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};  ///< interpolation [rad/s]
  std::vector<double> a_max = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0};  ///< interpolation [rad/s^2]
  double reach_tol = 0.01;    ///< start reached when max_i |q_i - q_start_i| below this [rad]
  double settle_max_s = 1.0;  ///< ... or this long after the profile ended [s]
  double estop_speed = 0.01;  ///< e-stop ends when ||dq|| is below this [rad/s]
  double estop_max_s = 1.0;   ///< ... or after this long at most (then compliant anyway) [s]
  double yield_force = 1.0;   ///< compliant: ||tau_ext|| above this is an external force [Nm]
  double yield_min_s = 0.3;   ///< ... held this long (a tap is not a push) [s]
  double release_s = 0.2;     ///< ... and released when below it for this long [s]
  double rearm_max_s = 0.5;   ///< after a restart wait at most this for the contact to clear [s]
  double min_dt_hint = 1e-3;  ///< shortest sample interval expected [s] (recognizer buffer)
  /// ConfigError naming field, value and constraint; vectors must have dof entries.
  void validate(int dof) const;
};

struct PlaybackInput {
  double t = 0.0;                   ///< [s]
  std::span<const double> q;        ///< measured position [rad]
  std::span<const double> dq;       ///< measured velocity [rad/s]
  std::span<const double> tau_ext;  ///< estimated contact torque [Nm]
  /// The controller reports that its e-stop handed over to compliant (false when unknown).
  bool controller_stopped = false;
};

struct PlaybackOutput {
  BehaviorState state = BehaviorState::closed;
  controller::Mode mode = controller::Mode::position;
  JointVector q_set;   ///< [rad] (e-stop, compliant: frozen where the reaction began)
  JointVector dq_set;  ///< [rad/s]
  /// Tracking / via point: the newest trajectory point passed (its index in the original
  /// trajectory); -1 in the other states.
  long long point = -1;
  bool moving_setpoint = false;  ///< the set point moves (interpolation or tracking)
  EventBuffer events;
};

struct PlaybackState {
  BehaviorState state = BehaviorState::closed;
  double t_entered = 0.0;      ///< [s]
  Eigen::Index first = 0;      ///< points before this are erased (executed); the current start
  Eigen::Index cur = 0;        ///< tracking: newest point passed
  double t_track0 = 0.0;       ///< tracking began [s]
  double t_reaction = -1e300;  ///< the last collision (or non-finite input) was detected [s]
  // Back to start.
  bool profile_started = false;
  double t_profile0 = 0.0, profile_T = 0.0, profile_vs = 0.0, profile_as = 0.0;
  JointVector q_from, q_to, q_hold;
  // Compliant.
  bool yielding = false;
  double t_over = -1.0;   ///< since when ||tau_ext|| > yield_force [s] (-1: not)
  double t_under = -1.0;  ///< since when it is back under [s] (-1: not)
  // Counters.
  long long collisions = 0, restarts = 0, double_taps = 0;
};

/// step() is noexcept and allocation-free; the trajectory is copied at construction.
class PlaybackMachine {
 public:
  /// Validates params for the trajectory's dof and the trajectory (ConfigError / InputError).
  PlaybackMachine(PlaybackParams params, const Trajectory& traj);
  /// tau_ext is first offset-corrected (params.offset; none: as given).
  const PlaybackOutput& step(const PlaybackInput& in) noexcept;
  [[nodiscard]] const PlaybackState& state() const noexcept { return state_; }
  [[nodiscard]] const PlaybackParams& params() const noexcept { return params_; }
  /// Point times of the plan [s] from the first point: the taught timing (tracking) or the
  /// spline's timing (via point).
  [[nodiscard]] const Eigen::VectorXd& plan_times() const noexcept { return times_; }
  [[nodiscard]] Eigen::Index points() const noexcept { return times_.size(); }
  [[nodiscard]] const SampleMatrix& plan_q() const noexcept { return q_; }

 private:
  void enter(BehaviorState s, double t) noexcept;
  void emit(const Event& e) noexcept { out_.events.push(e); }
  const PlaybackOutput& advance(const PlaybackInput& in) noexcept;
  void start_profile(double t, std::span<const double> q) noexcept;
  /// Collision test; returns true (and moves to the e-stop) when one is detected.
  bool check_collision(const PlaybackInput& in) noexcept;
  /// The e-stop reaction (collision or non-finite input): break point, event, frozen set point.
  void react(const PlaybackInput& in, Trigger why, int joint, double value,
             double threshold) noexcept;
  [[nodiscard]] int non_finite_joint(const PlaybackInput& in) const noexcept;
  void follow(double t) noexcept;

  PlaybackParams params_;
  int dof_;
  recognizer::Recognizer rec_;
  recognizer::OffsetRemover offset_;
  Eigen::VectorXd times_;  ///< [s] from the first point
  SampleMatrix q_, dq_;    ///< plan points and their velocities (via: spline tangents)
  PlaybackState state_;
  PlaybackOutput out_;
};

}  // namespace dteach::behavior
