#pragma once
/// Behaviour events and the timeline (docs/behavior.md, "Timeline"): every transition of the
/// teaching and playback state machines, and the notices the paper's Table 3 lists without a
/// change of state (yield, back to equilibrium, rejected double-tap candidates), each with its
/// time, the states before and after, what triggered it and the numbers behind the trigger.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "dteach/log/log.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::behavior {

using log::BehaviorState;

enum class Trigger : std::uint8_t {
  start,       ///< the machine leaves CLOSED ("passively open" in Table 3)
  double_tap,  ///< a recognized double tap (numbers in Event::tap)
  /// a double-tap candidate rejected: no transition (reason in Event::tap; a recognized one
  /// whose first excursion began before the state was entered has value = its t_start and
  /// threshold = the entry time, T9 / P12)
  tap_rejected,
  no_teaching_force,  ///< force-free: ||tau_ext|| <= teach_force for idle_timeout_s
  segment_full,       ///< force-free: the segment buffer is full; locks
  reached_start,      ///< back to start: the profile ended and |q - q_start| < reach_tol
  collision,          ///< some |tau_ext_i| > collision_threshold_i
  stopped,            ///< e-stop: ||dq|| < estop_speed, or the controller handed over
  estop_timeout,      ///< e-stop: estop_max_s passed without stopping; compliant anyway
  request_clear,   ///< compliant entered: ask the human to clear the obstacle (the paper's sound)
  external_force,  ///< compliant: ||tau_ext|| > yield_force (the robot yields)
  force_released,  ///< compliant: ||tau_ext|| back under yield_force for release_s
  end_of_trajectory,  ///< the last point was commanded
  session_end,        ///< the input ended (a force-free segment is closed and saved)
  /// playback: a non-finite q, dq or tau_ext (a sensor or estimator fault); reacts like a
  /// collision (P11)
  non_finite_input,
};
inline constexpr int kTriggerCount = 15;
[[nodiscard]] std::string_view to_string(Trigger t) noexcept;

/// One timeline entry. `from == to` for notices.
struct Event {
  double t = 0.0;  ///< [s], the input's clock
  BehaviorState from = BehaviorState::closed;
  BehaviorState to = BehaviorState::closed;
  Trigger trigger = Trigger::start;
  int joint = -1;  ///< 0-based joint behind `value` (-1: a norm or none)
  /// The number compared (|tau_ext_j| [Nm], ||tau_ext|| [Nm], ||dq|| [rad/s], a time [s],
  /// |q - q_start| [rad]; which one: docs/behavior.md); NaN when none.
  double value = std::numeric_limits<double>::quiet_NaN();
  double threshold = std::numeric_limits<double>::quiet_NaN();  ///< what it was compared with
  long long point = -1;     ///< trajectory point (break point, new start, last point); -1 none
  recognizer::Event tap{};  ///< the recognizer's outcome (double_tap, tap_rejected)
  [[nodiscard]] bool transition() const noexcept { return from != to; }
};

/// Up to kMaxEventsPerStep events of one step() (fixed capacity: no allocation).
inline constexpr int kMaxEventsPerStep = 4;
struct EventBuffer {
  std::array<Event, kMaxEventsPerStep> items{};
  int count = 0;
  void clear() noexcept { count = 0; }
  void push(const Event& e) noexcept {
    if (count < kMaxEventsPerStep) items[static_cast<std::size_t>(count++)] = e;
  }
  [[nodiscard]] std::span<const Event> view() const noexcept {
    return {items.data(), static_cast<std::size_t>(count)};
  }
};

/// Table 3's "event" column: what happened, with the numbers ("collision: |tau_ext_2| = 12.1 Nm
/// > 8 Nm").
[[nodiscard]] std::string event_text(const Event& e);
/// Table 3's "behaviour" column ("emergency stop", "yield", "trajectory tracking").
[[nodiscard]] std::string behavior_text(const Event& e);
/// The human-readable timeline: one row per event, columns time, event, behaviour.
[[nodiscard]] std::string format_table(std::span<const Event> events);
/// CSV (header + one row per event; docs/formats.md "Behaviour timeline").
[[nodiscard]] std::string timeline_csv(std::span<const Event> events);
/// JSON array of objects with the same fields.
[[nodiscard]] std::string timeline_json(std::span<const Event> events);
/// The timeline as the text of `target`'s format (.csv or .json; ConfigError otherwise).
[[nodiscard]] std::string timeline_text(const std::filesystem::path& target,
                                        std::span<const Event> events);
/// Writes the timeline by the extension of `target` (.csv or .json; ConfigError otherwise),
/// atomically.
void write_timeline(const std::filesystem::path& target, std::span<const Event> events);

}  // namespace dteach::behavior
