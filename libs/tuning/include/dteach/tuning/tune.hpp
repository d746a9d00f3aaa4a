#pragma once
/// Tuning of the double-tap recognizer's thresholds (c1, a, t1, t2, e_v, e_f) from labelled logs
/// with Ceres: a smooth surrogate of Algorithm 1 over candidate episodes, annealed from several
/// starts, every result re-scored with the real recognizer (docs/tuning.md).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/progress.hpp"
#include "dteach/log/log.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::tuning {

/// Closed interval [lo, hi].
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  friend bool operator==(const Interval&, const Interval&) = default;
};

/// One held parameter: `name` (c1, a, t1, t2, e_v, e_f, a_min, dip, s) at the prior's value, or
/// at `value`.
struct FixedParam {
  std::string name;
  std::optional<double> value;  ///< not for c1
  friend bool operator==(const FixedParam&, const FixedParam&) = default;
};

/// Parses "t1,t2" or "t1=0.1,t2=0.3" (ConfigError naming the item for an unknown name or a bad
/// value). Duplicates are kept: TuneOptions::validate() refuses contradictory ones.
[[nodiscard]] std::vector<FixedParam> parse_fixed(std::string_view list);

/// Everything the tuner needs besides the data (validated).
struct TuneOptions {
  /// starting point and regularisation target (default: Table 2); with the fixed values applied
  /// it is also the baseline candidate and the "before" of the report
  recognizer::Params prior;
  /// parameters held fixed (at the prior's value unless given)
  std::vector<FixedParam> fixed;
  /// fraction of the logs held out for validation, in (0, 1); at least one log each side
  double val_fraction = 0.3;
  /// the only source of randomness (split and starts)
  std::uint64_t seed = 0;
  /// cost of a false activation while locked (an unintended unlock) relative to a miss; >= 1
  double fa_weight = 3.0;
  /// weight of the pull towards the prior (per coordinate: log c1, log a, t / 0.1 s, log e_v,
  /// log e_f); >= 0
  double prior_weight = 1e-3;
  /// weight of the pull of c1's shape (log c1_i minus their mean) towards the prior's shape, so
  /// that joints with few taps in the data follow the common scale; >= 0
  double shape_weight = 0.1;
  /// optimisation starts: the prior, then seeded random points of the box; >= 1
  int starts = 4;
  /// a start is dropped once it matches another after a temperature (same exact training
  /// result, every free coordinate within dedup_tolerance of the surrogate's step width at that
  /// temperature; docs/tuning.md, "Duplicate starts"); 0 runs every start through every
  /// temperature; in [0, 1]
  double dedup_tolerance = 0.1;
  /// threads that evaluate the surrogate (0: all hardware threads); the result is the same bits
  /// for any count; >= 0
  int threads = 0;
  /// temperature schedule of the smooth steps (dimensionless, decreasing, > 0)
  std::vector<double> temperatures = {0.3, 0.1, 0.03, 0.01};
  /// Ceres iterations per temperature; >= 1
  int max_iterations = 50;
  /// c1_i is searched in [prior c1_i / c1_factor, prior c1_i * c1_factor]; > 1
  double c1_factor = 4.0;
  Interval a_range{0.1, 1.5};      ///< [-]
  Interval t1_range{0.02, 0.19};   ///< [s]; t1_range.hi < t2_range.lo keeps t1 < t2
  Interval t2_range{0.21, 1.0};    ///< [s]
  Interval e_v_range{0.01, 20.0};  ///< [deg]
  Interval e_f_range{0.01, 20.0};  ///< [Nm s]
  /// c2_mode decay (the prior's mode; tau_r held at the prior's): a_min is searched as the
  /// ratio a_min / a in this range, so a_min <= a always holds [-]
  Interval a_min_ratio_range{0.05, 1.0};
  /// also tune the recognizer's dip and s, by an exact grid search after the surrogate stages
  /// (docs/tuning.md, "dip and s"); they are held at the prior's otherwise
  bool tune_window = true;
  Interval dip_range{0.3, 1.0};  ///< [-]; within (0, 1]
  Interval s_range{0.05, 0.2};   ///< [s]
  /// grid step of dip (s steps by the training logs' sample period) [-]; in (0, 1)
  double dip_step = 0.05;
  /// scoring rules of every exact evaluation
  scoring::ScoreOptions score;
  /// after the surrogate stages, move every free threshold into the interval over which the
  /// exact training result does not get worse (docs/tuning.md, "Safe margin")
  bool margin = true;
  /// where in that interval: this fraction of its width (log width for c1, a, e_v, e_f) from the
  /// permissive edge, where false activations appear; in (0, 1), 0.5 = the middle
  double margin_fraction = 0.75;
  /// coordinate rounds of the margin stage; >= 1
  int margin_rounds = 3;

  /// ConfigError naming the field, its value and the violated constraint (also: unknown or
  /// contradictory fixes, a fixed value outside its range, nothing left to tune).
  void validate() const;
};

/// Labelled logs in memory with their identity (file, log name, file hash).
struct TuneData {
  struct Entry {
    log::JointLog log;
    std::string file;
    std::string name;
    scoring::StateTimeline timeline;
    double duration_s = 0.0;
  };
  std::vector<Entry> logs;
  /// (file, SHA-256 hex) of every input file, in input order
  std::vector<std::pair<std::string, std::string>> files;
};

/// Reads every log of the paths (log::list_logs order) and hashes the files. InputError /
/// IoError naming the file.
[[nodiscard]] TuneData load_data(std::span<const std::filesystem::path> paths,
                                 const log::ReadOptions& read = {});
/// Wraps logs already in memory (e.g. generated): file names "memory", no hashes.
[[nodiscard]] TuneData make_data(std::vector<log::JointLog> logs);

/// Log indices of each side of the split: by log, never by sample.
struct Split {
  std::vector<std::size_t> train;
  std::vector<std::size_t> val;
};
/// Seeded split: a permutation of the logs, the first round(val_fraction * n) (clamped to
/// [1, n - 1]) for validation, both sides in index order. InputError for fewer than two logs.
[[nodiscard]] Split make_split(std::size_t logs, double val_fraction, std::uint64_t seed);

/// Exact figures of one parameter set on one side of the split.
struct Metrics {
  scoring::Tally total;
  long long fa_locked = 0;  ///< false activations while locked (unintended unlocks)
  /// fn + fp + (fa_weight - 1) * fa_locked: what the tuner minimises exactly
  double cost = 0.0;
};

/// Runs the real recognizer over the logs `which` of `data` and scores them with libs/scoring.
[[nodiscard]] Metrics evaluate(const TuneData& data, std::span<const std::size_t> which,
                               const recognizer::Params& params, const TuneOptions& options);
/// Strict order of exact results: lower cost, then higher F1. Ties are not better.
[[nodiscard]] bool better(const Metrics& x, const Metrics& y) noexcept;

/// The tuned coordinates: x = [log c1_1..log c1_n, log a, t1, t2, log e_v, log e_f], and in
/// c2_mode decay also log(a_min / a).
struct Space {
  int dof = 0;
  bool decay = false;  ///< the prior's c2_mode is decay: one more coordinate
  std::vector<double> lower, upper;  ///< bounds per coordinate
  std::vector<bool> fixed;           ///< held coordinates
  std::vector<double> origin;        ///< the prior (with fixed values applied), as coordinates
  [[nodiscard]] int size() const noexcept { return dof + (decay ? 6 : 5); }
  [[nodiscard]] int free_count() const noexcept;
  [[nodiscard]] std::vector<double> to_x(const recognizer::Params& p) const;
  /// Params of coordinates `x` (other fields, s and dip, from `base`).
  [[nodiscard]] recognizer::Params to_params(std::span<const double> x,
                                             const recognizer::Params& base) const;
  /// Name of coordinate i ("c1[3]", "a", ...).
  [[nodiscard]] std::string name(int i) const;
};
/// The box and fixed mask of `options` for a `dof`-joint arm (ConfigError as validate()).
[[nodiscard]] Space make_space(const TuneOptions& options, int dof);

enum class Status : std::uint8_t {
  ok,
  no_improvement,  ///< nothing beat the prior exactly on the training split: the prior is kept
};
[[nodiscard]] std::string_view to_string(Status s) noexcept;

/// One solve at one temperature of one start, and its exact re-score on the training split.
struct Stage {
  int start = 0;
  double temperature = 0.0;
  double surrogate_initial = 0.0;  ///< surrogate cost (Ceres' 1/2 sum r^2) before
  double surrogate_final = 0.0;    ///< ... and after
  int iterations = 0;
  recognizer::Params params;
  Metrics train;
};

/// A start that stopped early because it matched another (docs/tuning.md, "Duplicate starts").
struct DroppedStart {
  int start = 0;
  double temperature = 0.0;  ///< the last temperature it ran
  int kept = 0;              ///< the start it matched, which goes on
  friend bool operator==(const DroppedStart&, const DroppedStart&) = default;
};

/// Where one tuned threshold sits in its acceptable interval (the margin stage's report): the
/// nearest values below and above at which the exact training result gets worse, the other
/// thresholds held, bisected to 0.1 % (log coordinates) or 0.1 ms (t1, t2).
struct ThresholdMargin {
  std::string name;     ///< "c1[1]", "a", "t1", "t2", "e_v", "e_f"
  std::string unit;     ///< "Nm", "" (a), "s", "deg", "Nm s"
  double before = 0.0;  ///< after the surrogate stages, before the margin stage
  double value = 0.0;   ///< tuned
  /// first failing value below / above `value`; NaN when the box edge still does not fail
  double fails_below = 0.0, fails_above = 0.0;
  double box_below = 0.0, box_above = 0.0;  ///< the search box
  bool permissive_above = false;            ///< raising it lets more through (t2, e_v, e_f)
  /// value - fails_below and fails_above - value in the threshold's unit (NaN: none in the box)
  [[nodiscard]] double margin_below() const noexcept { return value - fails_below; }
  [[nodiscard]] double margin_above() const noexcept { return fails_above - value; }
};

/// Result of Tune(), shaped like Ceres' Solver::Summary.
struct TuneSummary {
  Status status = Status::ok;
  std::string message;
  TuneOptions options;
  recognizer::Params tuned;  ///< the best exact result on the training split (or the prior)
  std::vector<std::string> train_logs, val_logs;  ///< "file:log"
  Metrics prior_train, prior_val, tuned_train, tuned_val;
  long long episodes = 0, positive_episodes = 0, unreachable_double_taps = 0;
  /// recognizer passes over the training split made by the search (the prior's included)
  long long exact_evaluations = 0;
  std::vector<Stage> stages;  ///< start after start, each in temperature order
  std::vector<DroppedStart> dropped;  ///< in the order they were dropped
  /// the margin stage ran (options.margin) and its result is `tuned`
  bool margin_applied = false;
  Metrics margin_before;                 ///< exact training result before the margin stage
  std::vector<ThresholdMargin> margins;  ///< per free threshold, at `tuned`
  long long margin_evaluations = 0;      ///< exact evaluations of the margin stage
  /// the dip / s search ran (options.tune_window): its exact evaluations and the training
  /// result before it (docs/tuning.md, "dip and s")
  bool window_applied = false;
  long long window_evaluations = 0;
  Metrics window_before;
  /// wall time of Run [s]: terminal reports only, never in the calibration file or report_json()
  double wall_time_s = 0.0;

  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Tunes on `data` (options.validate(); InputError for fewer than two logs, no double-tap label
/// in the training split, or no candidate episode at all). `progress` is called with the solves
/// done so far and their count (starts x temperatures, less the temperatures dropped starts skip).
[[nodiscard]] TuneSummary Tune(const TuneOptions& options,  // NOLINT(readability-identifier-naming)
                              const TuneData& data, const Progress& progress = {});

/// Provenance of a tuned calibration file.
struct Provenance {
  std::string command;  ///< as typed
  std::string prior;    ///< prior calibration file ("" = built-in Table 2)
};
/// Calibration YAML: the `recognizer:` map of the tuned params, then a `tuning:` section (data
/// files and hashes, split, fixed parameters, options, metrics before/after, exact evaluations,
/// command) that params loaders ignore. No time-dependent content: same data + seed, same bytes.
[[nodiscard]] std::string calibration_yaml(const TuneSummary& summary, const TuneData& data,
                                           const Provenance& provenance);

/// Figures of one Metrics as JSON-ready numbers (for reports).
[[nodiscard]] std::string metrics_line(const Metrics& m);

}  // namespace dteach::tuning
