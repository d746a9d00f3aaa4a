#pragma once
/// Event-level scoring of the double-tap recognizer against a log's labels.
///
/// Matching rules (exact):
///  - A detection is a recognized Event; its time is t_d = Event::t_decided.
///  - A detection can match a `double_tap` label when t_start <= t_d <= t_end + tol.
///  - Detections are processed in time order (stable for equal t_d); each one matches the first
///    still-unmatched double_tap label, by t_start (stable for equal t_start), whose window holds
///    t_d. Every label matches at most one detection.
///  - An unmatched detection is a false positive, attributed to the kind of the first label (by
///    t_start, any kind, matched double_taps included) whose interval [t_start, t_end] holds t_d,
///    else to `background`. A second detection inside one double tap is thus an FP of kind
///    double_tap.
///  - An unmatched double_tap label is a false negative, attributed to the reason
///    (recognizer::to_string) of the first rejected candidate (smallest t_p1, stable) whose t_p1
///    lies in [t_start, t_end], else to `no_candidate`.
///  - State split: a detection belongs to the behaviour state at t_d, a label to the state at its
///    t_start (the state of the last sample at or before that time; the first sample's state for
///    earlier times).
///  - Per-state sets (ScoreOptions::force_free): the events scored are those of the force-free
///    set's run whose t_start lies in force_free and those of the params' run whose t_start does
///    not, merged in t_decided order.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/progress.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::scoring {

/// FP attribution when no label interval holds the detection.
inline constexpr std::string_view kBackground = "background";
/// FN attribution when no rejected candidate had its first peak inside the label.
inline constexpr std::string_view kNoCandidate = "no_candidate";

/// Options of a scoring run (validated by every entry point).
struct ScoreOptions {
  /// how late after a double_tap label's t_end a detection still matches it [s]; >= 0, finite
  double tol = 0.15;
  /// samples per block when streaming a log; >= 1
  log::Index block_rows = 65536;
  /// accept NaN/Inf sample values (the recognizer skips such samples)
  bool allow_nan = false;
  /// column map of CSV logs in another layout (log/columns.hpp); null = dteach's own layout
  std::shared_ptr<const log::ColumnMap> columns = nullptr;
  /// ROS 2 bags: topic, clock, joint names (log/log.hpp BagOptions)
  log::BagOptions bag = {};
  /// a file or log that cannot be read is reported in ScoreSummary::skipped and the rest scored;
  /// false: the first one ends the run (all-or-nothing)
  bool keep_going = false;
  /// standstill offset removal of tau_ext before the recognizer (default: none)
  recognizer::OffsetParams offset;
  /// score() reads and recognizes this many logs (with keep_going: files) at once; >= 1. The
  /// summary, its order and the error reported do not depend on it.
  int threads = 1;
  /// Per-state parameter sets (`recognizer.force_free:`, paper Section III.B): the set of the
  /// force-free state, the scored params being the locked set. A log with a state channel is then
  /// recognized once per set and each candidate taken from the set of the state at its t_start
  /// (the state it began in: docs/behavior.md, T10); a log without one uses the locked set.
  /// Empty or equal to the params: one run, as without per-state sets.
  std::optional<recognizer::Params> force_free;

  /// ConfigError naming the field, its value and the violated constraint.
  void validate() const;
  friend bool operator==(const ScoreOptions&, const ScoreOptions&) = default;
};

/// Behaviour state over time, run-length encoded, built while streaming a log.
class StateTimeline {
 public:
  struct Run {
    double t_start = 0.0;  ///< time of the run's first sample [s]
    log::BehaviorState state = log::BehaviorState::closed;
    friend bool operator==(const Run&, const Run&) = default;
  };

  /// Appends one sample; times must be strictly increasing (InputError otherwise).
  void add(double t, log::BehaviorState state);
  /// Appends every row of a block (no-op when the block has no state channel).
  void add(const log::SampleBlock& block);

  [[nodiscard]] bool empty() const noexcept { return runs_.empty(); }
  [[nodiscard]] const std::vector<Run>& runs() const noexcept { return runs_; }
  /// Time of the last sample added [s].
  [[nodiscard]] double t_last() const noexcept { return t_last_; }
  /// State of the last sample at or before `t` (the first sample's state before it);
  /// nullopt when empty.
  [[nodiscard]] std::optional<log::BehaviorState> at(double t) const noexcept;
  /// Time spent in each state [s]: run i lasts until run i+1 starts, the last run until t_last().
  [[nodiscard]] std::map<std::string, double> durations() const;

 private:
  std::vector<Run> runs_;
  double t_last_ = 0.0;
};

/// Latency statistics [s] over true positives; NaN when there are none.
/// median: middle value, or the mean of the two middle values; p95: nearest rank, i.e. the
/// ceil(0.95 n)-th smallest value; max: largest.
struct LatencyStats {
  long long count = 0;
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
};
[[nodiscard]] LatencyStats latency_stats(std::vector<double> latencies);

/// Counts of one scope (a log, a state within a log, or an aggregate).
///
/// In a state split a true positive can fall in two states (its detection's and its label's),
/// so matched detections (tp) and matched labels (tp_labels) are counted separately: precision
/// uses tp, recall uses tp_labels. For a whole log or an aggregate, tp == tp_labels.
struct Tally {
  long long tp = 0;             ///< matched detections (scope of the detection)
  long long fp = 0;             ///< unmatched detections
  long long tp_labels = 0;      ///< matched double_tap labels (scope of the label)
  long long fn = 0;             ///< unmatched double_tap labels
  long long joint_named = 0;    ///< true positives whose label names a joint
  long long joint_correct = 0;  ///< ... of which the detection's receptor joint is that joint
  double duration_s = 0.0;      ///< log time in this scope [s]
  std::map<std::string, long long> fp_by_kind;    ///< label kind name or "background"
  std::map<std::string, long long> fn_by_reason;  ///< reason name or "no_candidate"
  std::vector<double> latencies_s;                ///< t_d - t_end of each true positive [s]

  [[nodiscard]] long long detections() const noexcept { return tp + fp; }
  [[nodiscard]] long long positives() const noexcept { return tp_labels + fn; }
  /// tp / (tp + fp); 1 when there are no detections.
  [[nodiscard]] double precision() const noexcept;
  /// tp_labels / (tp_labels + fn); 1 when there are no double_tap labels.
  [[nodiscard]] double recall() const noexcept;
  /// 2 P R / (P + R) from the two above; 0 when P + R == 0.
  [[nodiscard]] double f1() const noexcept;
  /// joint_correct / joint_named; NaN when no true positive names a joint.
  [[nodiscard]] double joint_accuracy() const noexcept;
  /// False activations per hour: fp / (duration_s / 3600); 0 when fp == 0, +inf when fp > 0 and
  /// duration_s == 0.
  [[nodiscard]] double fp_per_hour() const noexcept;
  [[nodiscard]] LatencyStats latency() const { return latency_stats(latencies_s); }

  /// Sums counts, durations and the maps; appends latencies.
  Tally& operator+=(const Tally& other);
};

/// One error, for listings: a false positive or a false negative.
struct Miss {
  bool false_positive = false;  ///< else a false negative
  double t = 0.0;               ///< FP: t_d; FN: the label's t_start [s]
  double t_end = 0.0;           ///< FP: t_d (again); FN: the label's t_end [s]
  int joint = 0;                ///< FP: detection's receptor joint, 1-based; FN: label's joint
  std::string cause;            ///< FP: kind or background; FN: reason or no_candidate
  std::string state;            ///< behaviour state name; empty without a state channel
};

/// The score of one log.
struct LogScore {
  std::string file;
  std::string log;
  long long samples = 0;
  long long candidates = 0;     ///< every Event the recognizer produced (recognized or not)
  long long labels = 0;         ///< the log's labels, every kind
  bool has_state = false;
  Tally total;
  std::map<std::string, Tally> by_state;  ///< by BehaviorState name; empty without state
  std::vector<Miss> misses;     ///< FPs and FNs, in time order
};

/// Scores one log's recognizer output against its labels (pure: no I/O).
/// `events` is every Event of the run (rejected candidates are needed for FN reasons);
/// `duration_s` the log's duration; `timeline` its states, or nullptr / empty for none.
/// ConfigError for invalid options.
[[nodiscard]] LogScore score_events(std::span<const recognizer::Event> events,
                                    std::span<const log::Label> labels, double duration_s,
                                    const StateTimeline* timeline, const ScoreOptions& options);

/// Result of scoring a set of logs, shaped like a solver summary: the inputs that produced it,
/// per-log scores, and aggregates (sums of counts, latency percentiles over every TP, per-hour
/// rates over the total duration).
struct ScoreSummary {
  recognizer::Params params;
  ScoreOptions options;
  std::vector<LogScore> logs;
  Tally total;
  std::map<std::string, Tally> by_state;  ///< over the logs that have a state channel
  long long logs_without_state = 0;
  /// with ScoreOptions::keep_going: the one-line error of every file or log left out
  std::vector<std::string> skipped;
  /// One line per log without any label (every detection then counts as a false positive),
  /// naming the places the labels were looked for.
  [[nodiscard]] std::vector<std::string> warnings() const;

  /// options.force_free is set and differs from params (per-state sets were scored).
  [[nodiscard]] bool per_state() const noexcept {
    return options.force_free && !(*options.force_free == params);
  }

  /// One line: "score: 3 logs, 0.833 h: TP 40 FP 2 FN 3, P 0.952 R 0.930 F1 0.941, 2.40 FP/h".
  [[nodiscard]] std::string brief_report() const;
  /// Tables: per log and total, FP by kind, FN by reason, split by state.
  [[nodiscard]] std::string full_report() const;
  /// JSON document (schema "dteach.score/1"); NaN/Inf figures are null.
  [[nodiscard]] std::string to_json() const;
};

/// Adds `log` to `summary` (appending it to summary.logs and to the aggregates).
void accumulate(ScoreSummary& summary, LogScore log);

/// Streams one log (blocks of options.block_rows), runs scoring::recognize over it while
/// collecting its state timeline, and scores it. InputError / ConfigError naming file and log.
[[nodiscard]] LogScore score_log(const log::LogRef& ref, const recognizer::Params& params,
                                 const ScoreOptions& options);
/// The same on a log in memory (e.g. read or generated by the Python module): the score is the
/// one score_log gives for the file it came from, named `file` (empty: none) and its name.
/// options.columns is not used (the log is read already).
[[nodiscard]] LogScore score_log(const log::JointLog& log, const std::string& file,
                                 const recognizer::Params& params, const ScoreOptions& options);

/// Scores every log of the given files and directories (log::list_logs order). `progress` is
/// called with the logs scored so far and their count (with options.keep_going: the files read
/// so far and their count, as a file's logs are known only once it is opened). InputError when
/// no path is given or they hold no log.
[[nodiscard]] ScoreSummary score(std::span<const std::filesystem::path> paths,
                                 const recognizer::Params& params, const ScoreOptions& options,
                                 const Progress& progress = {});

/// A log in memory to score, named after the file it came from (empty: none).
struct MemoryLog {
  const log::JointLog* log = nullptr;  ///< not owned; must outlive the score() call
  std::string file;
};

/// score() over logs in memory (e.g. read or generated by the Python module): score_log on each,
/// options.threads at once, the summary in the given order and the same for any thread count.
/// `progress` counts logs. With options.keep_going a log whose scoring fails with an InputError
/// is reported in ScoreSummary::skipped and the rest scored (an InputError when none is left);
/// without it the first failure in log order ends the run. InputError for no logs (empty totals
/// would read as F1 1), ConfigError for a null log.
[[nodiscard]] ScoreSummary score(std::span<const MemoryLog> logs, const recognizer::Params& params,
                                 const ScoreOptions& options, const Progress& progress = {});

/// Pass/fail limits on a summary's totals; unset limits are not checked.
struct Thresholds {
  std::optional<double> min_f1;           ///< in [0, 1]
  std::optional<double> max_fp_per_hour;  ///< finite, >= 0
  /// ConfigError naming the field, its value and the violated constraint.
  void validate() const;
};

/// One failed threshold.
struct ThresholdFailure {
  std::string key;          ///< "min_f1" or "max_fp_per_hour"
  std::string figure;       ///< "F1" or "FP/h"
  double measured = 0.0;
  std::string relation;     ///< "<" or ">"
  double limit = 0.0;
  /// "F1 0.912 < min_f1 0.95" (callers with other option spellings build their own).
  [[nodiscard]] std::string message() const;
};

/// Failed thresholds, in the order min_f1, max_fp_per_hour; empty when all pass.
/// Validates `thresholds`.
[[nodiscard]] std::vector<ThresholdFailure> check(const Tally& total, const Thresholds& thresholds);

/// Number formatting shared by reports and threshold messages: %.6g, "n/a" for NaN, "inf".
[[nodiscard]] std::string format_number(double v);

}  // namespace dteach::scoring
