#pragma once
/// A log recognized with per-state parameter sets (recognizer/param_sets.hpp, paper Section
/// III.B): the one rule `score`, `recognize`, `report` and the Python module share for which set
/// decides a candidate.
#include <functional>
#include <memory>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::scoring {

/// Opens the log being recognized once more (the force-free set's pass).
using Reopen = std::function<std::unique_ptr<log::LogReader>()>;

/// What recognize_by_state() returns.
struct StateRun {
  /// The events (each from the set of the state at its t_start), in t_decided order; samples and
  /// skipped of the locked set's pass (both passes read the same samples).
  recognizer::Result result;
  /// The log's state channel (empty when it has none).
  StateTimeline timeline;
  /// Two passes were merged: the sets differ and the log has a state channel.
  bool per_state = false;
};

/// The events of per-state recognition: those of `locked` whose candidate began outside
/// force_free and those of `free` whose candidate began in force_free (timeline.at(t_start)),
/// in t_decided order (stable: locked first at equal times).
[[nodiscard]] std::vector<recognizer::Event> merge_by_state(
    const std::vector<recognizer::Event>& locked, const std::vector<recognizer::Event>& free,
    const StateTimeline& timeline);

/// Recognizes `reader`'s log with `sets.locked` (as recognize()) while recording its state
/// channel; when sets.per_state() and the log has a state channel, recognizes `reopen()`'s copy
/// with `sets.force_free` too and merges the two (merge_by_state). A log without a state channel
/// is recognized with the locked set alone. Errors as require_recognizable() (for each set used)
/// and InputError naming the log for non-increasing times in the state channel.
[[nodiscard]] StateRun recognize_by_state(log::LogReader& reader, const Reopen& reopen,
                                          const recognizer::ParamSets& sets,
                                          log::Index block_rows = 65536,
                                          const recognizer::OffsetParams& offset = {});
/// Same on a log in memory (as recognize() on a JointLog: every sample, NaN ones skipped).
[[nodiscard]] StateRun recognize_by_state(const log::JointLog& log,
                                          const recognizer::ParamSets& sets,
                                          const recognizer::OffsetParams& offset = {});

}  // namespace dteach::scoring
