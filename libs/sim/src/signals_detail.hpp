#pragma once
// Private to libs/sim: what the signal generator's option, YAML, generation and report files
// share (signals_options.cpp, signals_io.cpp, signals_episodes.cpp, signals_generate.cpp,
// signals_report.cpp).
#include <array>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dteach/core/number.hpp"
#include "dteach/sim/signals.hpp"
#include "text.hpp"

namespace dteach::sim::detail {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// The paper's zero-speed / zero-force window s [s]; the pseudo motion check uses it.
constexpr double kWindowS = 0.1;
/// A force-free robot is considered at rest this many admittance time constants after the last
/// human force (exp(-6) = 0.25 % of its speed is left, then faded to exactly zero).
constexpr double kDecayConstants = 6.0;
/// The pseudo_double_tap label extends this far around the two humps [s]: more than s, so the
/// recognizer's precondition window before the first hump lies inside the label.
constexpr double kPseudoMargin = 0.2;
/// Redraws allowed for a pseudo double tap before GenerateSignals() reports SignalStatus::infeasible.
constexpr int kMaxPseudoAttempts = 64;
/// Rate of the grid on which the pseudo motion check integrates (independent of the log's grid,
/// because the event's length must be known before it is placed on that grid) [Hz].
constexpr double kCheckRateHz = 1000.0;
/// The human keeps the arm near its home pose: once a joint is farther than this from
/// motion.home_pose, teaching directions of that joint point back towards it [rad].
constexpr double kWorkspaceRad = 0.5;
/// Limits that keep a typo from allocating the machine away.
constexpr double kMaxSamplesPerLog = 5e7;
constexpr int kMaxLogs = 100000;
constexpr int kMaxEventsPerLog = 1000000;

// Stream purposes: separate streams, so e.g. zero noise leaves every event unchanged.
constexpr std::uint64_t kStreamPlan = 1;
constexpr std::uint64_t kStreamJitter = 2;
constexpr std::uint64_t kStreamPose = 3;
constexpr std::uint64_t kStreamTauNoise = 4;
constexpr std::uint64_t kStreamDqNoise = 5;
/// TapOptions::resonance_per_log: the log's mode, drawn apart from the plan.
constexpr std::uint64_t kStreamResonance = 6;


inline std::string fmt(double v) {
  return format_shortest(v);
}


inline std::string show(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
}
inline std::string_view shape_name(IntervalShape s) {
  return s == IntervalShape::normal ? "normal" : "uniform";
}


/// One option as its YAML key and a pointer into a SignalOptions: the single list that YAML
/// reading and writing share, so a new option cannot be readable but not writable.
using FieldPtr = std::variant<std::uint64_t*, int*, double*, bool*, Range*, std::vector<double>*,
                              IntervalShape*>;
struct Field {
  std::string_view key;
  FieldPtr ptr;
  /// Added after kSignalsVersion 1's metadata was fixed: to_yaml leaves it out while it has its
  /// default, so the synth_options of logs generated with the defaults keep their bytes.
  bool omit_default = false;
};

/// Every option of `o` with its YAML key, in the order YAML output lists them.
[[nodiscard]] std::vector<Field> field_table(SignalOptions& o);
/// An option's value as YAML flow text.
[[nodiscard]] std::string field_value_text(const FieldPtr& p);
/// Entry j of a per-joint list (`fallback` when empty, the single entry for all joints).
[[nodiscard]] double joint_entry(const std::vector<double>& v, int j, double fallback = 0.0);
/// "double_tap N, single_tap N, ..." for reports and messages.
[[nodiscard]] std::string counts_text(const EventCounts& n);
/// One line of the full report: an event's truth.
[[nodiscard]] std::string event_line(const EventTruth& e);

}  // namespace dteach::sim::detail
