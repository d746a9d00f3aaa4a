#pragma once
/// Removal of the standstill offset of tau_ext before the recognizer (docs/recognizer.md,
/// "Beyond the paper: offset removal"). A real robot's contact-torque estimate is not zero at
/// rest: an unmodelled tool, model error and sensor offsets leave 0.3-3 Nm per joint, which the
/// zero-force precondition (the integral of ||tau_ext|| over s against e_f) and the thresholds c1
/// read as contact. The recognizer itself stays as the paper has it; this filter, applied to
/// tau_ext sample by sample, subtracts a per-joint bias estimated only while the arm is still:
///  - none: nothing (the default; outputs are exactly as without it);
///  - start: the mean of tau_ext over the first still interval (updated while it lasts, frozen
///    when it ends);
///  - standstill: start's estimate at the moment the arm is first still, then a slow, rate-
///    bounded first-order tracking of each joint while the arm is still, no candidate is open and
///    |tau_ext_i - bias_i| < gate c1_i: a drifting offset is followed, a tap never.
/// "Still" = for the last still_window seconds, ||dq|| <= still_speed and every |tau_ext_i -
/// ref_i| <= still_band, ref_i a low-pass of tau_ext_i with time constant still_window.
/// The recognizer needs no robot model; neither does this.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "dteach/core/types.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {

enum class ZeroOffset : std::uint8_t {
  none,        ///< tau_ext as given
  start,       ///< minus its mean over the first still interval
  standstill,  ///< start, then a slow bias tracking while still (bounded rate, never in a tap)
};
[[nodiscard]] std::string_view to_string(ZeroOffset m) noexcept;
/// "none", "start" or "standstill"; ConfigError naming `what` (e.g. "--zero-offset") otherwise.
[[nodiscard]] ZeroOffset parse_zero_offset(std::string_view text, std::string_view what);

/// Offset removal parameters (validated; defaults in docs/recognizer.md).
struct OffsetParams {
  ZeroOffset mode = ZeroOffset::none;
  /// the arm is still once quiet for this long [s], > 0
  double still_window = 0.5;
  /// quiet: ||dq|| at most this [rad/s], > 0
  double still_speed = 0.02;
  /// quiet: every |tau_ext_i - ref_i| at most this [Nm], > 0 (ref_i: low-pass of tau_ext_i with
  /// time constant still_window)
  double still_band = 0.3;
  /// standstill: time constant of the bias tracking [s], > 0
  double time_constant = 2.0;
  /// standstill: the bias changes at most this fast [Nm/s], > 0
  double max_rate = 0.2;
  /// standstill: joint i is tracked only while |tau_ext_i - bias_i| < gate c1_i [-], in (0, 1]
  double gate = 0.5;

  /// ConfigError "offset removal <field> = <value>: <rule>".
  void validate() const;
  friend bool operator==(const OffsetParams&, const OffsetParams&) = default;
};

/// One line naming the removal and its settings, as the reports print it: "offset removal:
/// standstill (still 0.5 s; tracking tau 2 s, <= 0.2 Nm/s)"; empty for none.
[[nodiscard]] std::string describe(const OffsetParams& params);

/// Plain state of an OffsetRemover.
struct OffsetState {
  std::array<double, kMaxJoints> bias{};  ///< subtracted from tau_ext [Nm]
  std::array<double, kMaxJoints> ref{};   ///< low-pass of tau_ext for the quiet test [Nm]
  std::array<double, kMaxJoints> run_sum{};  ///< sum of tau_ext over the current quiet run [Nm]
  std::uint64_t run_n = 0;                   ///< samples in the current quiet run
  double run_t0 = 0.0;                       ///< time of the run's first sample [s]
  bool have_prev = false;
  double t_prev = 0.0;       ///< [s]
  bool initialized = false;  ///< a bias was set (the first still interval was found)
  bool start_done = false;   ///< start / standstill: the first still interval has ended
  bool still = false;        ///< the arm was still at the last sample
  double t_initialized = 0.0;     ///< when the bias was first set [s]
  std::uint64_t tracked = 0;      ///< standstill: samples at which some joint's bias moved
  std::uint64_t skipped = 0;      ///< non-finite or non-increasing samples (bias unchanged)
};

/// Per-sample filter: step() is O(dof), noexcept, allocation-free and uses only the samples'
/// timestamps (identical input gives identical output whatever the block size).
class OffsetRemover {
 public:
  /// Validates `params`; `c1` (the recognizer's first-peak thresholds [Nm]) gives the dof and
  /// the gate. ConfigError.
  OffsetRemover(OffsetParams params, std::span<const double> c1);

  /// tau_ext minus the bias (dof entries, valid until the next step). `candidate_open`: the
  /// recognizer is inside a candidate or its hold-off (Recognizer::state().phase != idle), so
  /// the bias must not move.
  std::span<const double> step(double t, std::span<const double> dq,
                               std::span<const double> tau_ext, bool candidate_open) noexcept;
  /// The recognizer's sample with tau_ext corrected, gated by the recognizer's phase.
  [[nodiscard]] Sample correct(const Sample& s, const Recognizer& rec) noexcept {
    return {s.t, s.dq, step(s.t, s.dq, s.tau_ext, rec.state().phase != Phase::idle)};
  }

  [[nodiscard]] const OffsetParams& params() const noexcept { return params_; }
  [[nodiscard]] const OffsetState& state() const noexcept { return state_; }
  [[nodiscard]] std::span<const double> bias() const noexcept {
    return {state_.bias.data(), static_cast<std::size_t>(dof_)};
  }
  [[nodiscard]] int dof() const noexcept { return dof_; }

 private:
  OffsetParams params_;
  int dof_;
  std::array<double, kMaxJoints> c1_{};
  std::array<double, kMaxJoints> out_{};
  OffsetState state_;
};

}  // namespace dteach::recognizer
