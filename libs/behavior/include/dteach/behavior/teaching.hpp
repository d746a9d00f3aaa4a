#pragma once
/// The teaching state machine of Fig. 10 (paper Section IV.B): CLOSED -> LOCKED at start;
/// LOCKED -> FORCE_FREE only on a recognized double tap; FORCE_FREE records the track points and
/// returns to LOCKED on a recognized double tap or after idle_timeout_s without effective
/// teaching force; the recorded segment is then handed over for filtering and saving.
/// Choices the paper leaves open: docs/behavior.md (T1-T7).
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "dteach/behavior/events.hpp"
#include "dteach/controller/controller.hpp"
#include "dteach/core/types.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::behavior {

struct TeachingParams {
  /// double-tap recognizer while locked (default: Table 2); also in force-free without the next
  recognizer::Params recognizer;
  /// the set used in force-free teaching (paper Section III.B; `recognizer.force_free:` of a
  /// calibration); empty or equal to `recognizer`: one recognizer for both states (T10)
  std::optional<recognizer::Params> force_free_recognizer;
  /// standstill offset removal of tau_ext before everything else (default: none)
  recognizer::OffsetParams offset;
  /// effective teaching force: ||tau_ext|| above this counts as the human guiding [Nm], > 0
  double teach_force = 0.1;
  /// force-free -> locked after this long without effective teaching force [s]; 0 disables it
  double idle_timeout_s = 1.0;
  /// median filter window applied to the saved segment [samples], odd >= 1
  int median_window = 5;
  /// a segment shorter than this is not saved (a double tap straight after entering) [s], >= 0
  double min_segment_s = 0.5;
  /// capacity of the segment buffer [points] (10 min at 100 Hz); full -> locked
  std::size_t max_points = 60000;
  /// shortest sample interval expected [s] (sizes the recognizer's window buffer)
  double min_dt_hint = 1e-3;
  /// ConfigError naming field, value and constraint (recognizer params for `dof` too).
  void validate(int dof) const;
  /// force_free_recognizer is set and differs from recognizer.
  [[nodiscard]] bool per_state() const noexcept {
    return force_free_recognizer && !(*force_free_recognizer == recognizer);
  }
};

/// One host sample (dof entries each).
struct TeachingInput {
  double t = 0.0;                   ///< [s]
  std::span<const double> q;        ///< measured position [rad]
  std::span<const double> dq;       ///< measured velocity [rad/s]
  std::span<const double> tau_ext;  ///< estimated contact torque [Nm]
};

struct TeachingOutput {
  BehaviorState state = BehaviorState::closed;  ///< after this step
  controller::Mode mode = controller::Mode::position;
  JointVector q_set;      ///< locked: the position captured when locking [rad]; force-free: q
  JointVector dq_set;     ///< zero [rad/s]
  bool recorded = false;  ///< this sample was appended to the segment
  bool segment_done =
      false;  ///< a segment ended at this step: segment() holds it until the next step
  EventBuffer events;
};

/// The segment recorded in force-free (raw, unfiltered), valid until the next step().
struct RecordedSegment {
  std::span<const double> t;        ///< n
  std::span<const double> q;        ///< n x dof, row-major
  std::span<const double> tau_ext;  ///< n x dof, row-major
  Trigger end = Trigger::double_tap;
  [[nodiscard]] std::size_t size() const noexcept { return t.size(); }
};

struct TeachingState {
  BehaviorState state = BehaviorState::closed;
  double t_entered = 0.0;     ///< when the current state was entered [s]
  double t_last_force = 0.0;  ///< force-free: last sample with effective teaching force [s]
  JointVector q_lock;         ///< [rad]
  // Segment buffer (capacity max_points, fixed at construction).
  std::vector<double> seg_t, seg_q, seg_tau;
  std::size_t seg_n = 0;     ///< points recorded
  std::size_t seg_keep = 0;  ///< points kept when it ended (trimmed)
  Trigger seg_end = Trigger::double_tap;
  long long double_taps = 0;    ///< recognized
  long long segments = 0;       ///< ended
  bool tap_since_lock = false;  ///< a double tap was recognized since the last lock (invariant)
};

/// step() is noexcept and allocation-free; everything is in TeachingState.
class TeachingMachine {
 public:
  /// Validates `params` for `dof` (ConfigError).
  TeachingMachine(TeachingParams params, int dof);
  /// tau_ext is first offset-corrected (params.offset; none: as given).
  const TeachingOutput& step(const TeachingInput& in) noexcept;
  /// Ends the session: a force-free segment is closed (end reason session_end) and the machine
  /// is locked; returns the output with that event (segment_done when a segment was open).
  const TeachingOutput& finish(double t) noexcept;
  /// The segment that ended at the last step (empty otherwise).
  [[nodiscard]] RecordedSegment segment() const noexcept;
  [[nodiscard]] const TeachingState& state() const noexcept { return state_; }
  [[nodiscard]] const TeachingParams& params() const noexcept { return params_; }
  /// The locked set's recognizer (the only one without per-state sets).
  [[nodiscard]] const recognizer::Recognizer& recognizer() const noexcept { return rec_; }

 private:
  void lock(double t, Trigger why, std::span<const double> q, const Event& base) noexcept;
  void emit(const Event& e) noexcept { out_.events.push(e); }
  /// T9/T10: a recognized double tap that began before the current state was entered.
  void reject_stale(double t, const recognizer::Event& tap) noexcept;
  const TeachingOutput& advance(const TeachingInput& in) noexcept;

  TeachingParams params_;
  int dof_;
  recognizer::Recognizer rec_;
  /// the force-free set's recognizer, fed every sample alongside rec_ (T10); per-state only
  std::optional<recognizer::Recognizer> rec_free_;
  recognizer::OffsetRemover offset_;
  TeachingState state_;
  TeachingOutput out_;
};

}  // namespace dteach::behavior
