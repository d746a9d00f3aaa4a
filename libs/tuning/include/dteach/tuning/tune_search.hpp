#pragma once
/// Grid and random search over the same box as the tuner: the baseline of `dteach tune
/// --compare-search` (docs/tuning.md).
#include <cstdint>
#include <string>

#include "dteach/tuning/tune.hpp"

namespace dteach::tuning {

enum class SearchKind : std::uint8_t {
  grid,    ///< `levels` log-/linearly spaced values per free group (c1 as one common scale)
  random,  ///< `samples` uniform draws of the box (per-joint c1 included)
};

struct SearchOptions {
  SearchKind kind = SearchKind::grid;
  int levels = 4;          ///< grid values per free group, >= 2
  int samples = 1000;      ///< random draws, >= 1
  std::uint64_t seed = 0;  ///< random only
  /// F1 targets: the search reports after how many evaluations its incumbent first reaches them
  /// (incumbent F1 >= target; a NaN target is never reached, so its count stays -1, "never")
  double target_train_f1 = 0.0;
  double target_val_f1 = 0.0;
  /// ConfigError naming the field, its value and the violated constraint.
  void validate() const;
};

struct SearchResult {
  SearchKind kind = SearchKind::grid;
  recognizer::Params best;  ///< best exact result on the training split
  Metrics train, val;
  long long evaluations = 0;  ///< recognizer passes over the training split
  /// evaluations until the incumbent's train / validation F1 first reached the targets; -1: never
  long long evaluations_to_train_target = -1;
  long long evaluations_to_val_target = -1;
  long long val_evaluations = 0;  ///< passes over the validation split (incumbent changes)
  /// wall time of search() [s]: terminal reports only, never in report_json()
  double wall_time_s = 0.0;
  [[nodiscard]] std::string brief_report() const;
};

/// Searches with the box, fixes and split of `options` / `split`.
[[nodiscard]] SearchResult search(const TuneOptions& options, const SearchOptions& search_options,
                                  const TuneData& data, const Split& split);
/// The baseline of `dteach tune --compare-search` / dteach.tune(compare_search=True): search()
/// on the split Tune() made for `tuned` (make_split of the options' val_fraction and seed),
/// with the tuned train / validation F1 as its targets.
[[nodiscard]] SearchResult compare_search(const TuneOptions& options, SearchOptions search_options,
                                          const TuneData& data, const TuneSummary& tuned);

}  // namespace dteach::tuning

namespace dteach::tuning {
/// JSON report (schema "dteach.tune-report/1"): options, split, before/after on both splits,
/// exact evaluations, stages and the search baseline when given. No wall time: same data and
/// seed give the same bytes (wall times are printed on the terminal only).
[[nodiscard]] std::string report_json(const TuneSummary& summary, const SearchResult* search);
}  // namespace dteach::tuning
