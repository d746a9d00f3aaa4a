// Per-state recognition: one pass per parameter set, each candidate taken from the set of the
// state it began in (docs/behavior.md T10: the teaching machine's recognizer switches set there).
#include "dteach/scoring/recognize_sets.hpp"

#include <algorithm>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/scoring/recognize.hpp"

namespace dteach::scoring {

namespace {

/// Forwards a LogReader and records the state channel of every block that passes through, so the
/// recognizer and the timeline see the log in one read (reading twice would double the I/O, and
/// driving the Recognizer here would duplicate recognize()'s choices, e.g. its window sizing).
class StateTap final : public log::LogReader {
 public:
  StateTap(log::LogReader& inner, StateTimeline& timeline) : inner_(inner), timeline_(timeline) {}

  [[nodiscard]] const log::LogHeader& header() const noexcept override { return inner_.header(); }
  bool next(log::SampleBlock& block, log::Index max_rows) override {
    const bool more = inner_.next(block, max_rows);
    if (more && inner_.header().layout.has_state) {
      try {
        timeline_.add(block);
      } catch (const InputError& e) {
        const log::LogRef& ref = inner_.header().ref;
        throw InputError(context_message(Where{ref.file.string(), ref.log, -1, ""}, e.what()));
      }
    }
    return more;
  }
  [[nodiscard]] long long non_finite_count() const noexcept override {
    return inner_.non_finite_count();
  }

 private:
  log::LogReader& inner_;
  StateTimeline& timeline_;
};

}  // namespace

std::vector<recognizer::Event> merge_by_state(const std::vector<recognizer::Event>& locked,
                                              const std::vector<recognizer::Event>& free,
                                              const StateTimeline& timeline) {
  const auto in_free = [&](const recognizer::Event& e) {
    return timeline.at(e.t_start) == log::BehaviorState::force_free;
  };
  std::vector<recognizer::Event> out;
  for (const recognizer::Event& e : locked) {
    if (!in_free(e)) out.push_back(e);
  }
  for (const recognizer::Event& e : free) {
    if (in_free(e)) out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const recognizer::Event& x, const recognizer::Event& y) {
                     return x.t_decided < y.t_decided;
                   });
  return out;
}

StateRun recognize_by_state(log::LogReader& reader, const Reopen& reopen,
                            const recognizer::ParamSets& sets, log::Index block_rows,
                            const recognizer::OffsetParams& offset) {
  StateRun run;
  StateTap tap(reader, run.timeline);
  run.result = recognize(tap, sets.locked, block_rows, offset);
  if (sets.per_state() && reader.header().layout.has_state) {
    const auto again = reopen();
    require_recognizable(again->header(), sets.force_free);
    const recognizer::Result free = recognize(*again, sets.force_free, block_rows, offset);
    run.result.events = merge_by_state(run.result.events, free.events, run.timeline);
    run.per_state = true;
  }
  return run;
}

StateRun recognize_by_state(const log::JointLog& log, const recognizer::ParamSets& sets,
                            const recognizer::OffsetParams& offset) {
  StateRun run;
  run.result = recognize(log, sets.locked, offset);
  if (log.layout.has_state) {
    try {
      run.timeline.add(log.samples);
    } catch (const InputError& e) {
      throw InputError(context_message(Where{"", log.meta.name, -1, ""}, e.what()));
    }
  }
  if (sets.per_state() && log.layout.has_state) {
    const recognizer::Result free = recognize(log, sets.force_free, offset);
    run.result.events = merge_by_state(run.result.events, free.events, run.timeline);
    run.per_state = true;
  }
  return run;
}

}  // namespace dteach::scoring
