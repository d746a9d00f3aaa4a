// Event-level scoring: matching detections to double_tap labels and attribution of the errors
// (the reports are in score_report.cpp). The matching rules are stated once, in scoring.hpp.
#include "dteach/scoring/scoring.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/units.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/scoring/recognize_sets.hpp"
#include "in_order.hpp"

namespace dteach::scoring {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string printf_number(const char* format, double v) {
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), format, v);
  return buf.data();
}

std::string reason_name(recognizer::Reason r) { return std::string(recognizer::to_string(r)); }

/// Where-context of a log, for messages.
Where where_of(const log::LogRef& ref) {
  Where w;
  w.file = ref.file.string();
  w.log = ref.log;
  return w;
}

/// Indices 0..n-1 ordered by key(i), equal keys in index order.
template <class Key>
std::vector<std::size_t> stable_order(std::size_t n, Key key) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&key](std::size_t x, std::size_t y) { return key(x) < key(y); });
  return order;
}

std::string state_name(const StateTimeline* timeline, double t) {
  if (timeline == nullptr) return {};
  const auto s = timeline->at(t);
  return s ? std::string(log::to_string(*s)) : std::string();
}


}  // namespace

// ------------------------------------------------------------------ options

void ScoreOptions::validate() const {
  const Validator v("score option");
  if (!Validator::within(tol, at_least(0.0), unbounded())) {
    v.fail("tol", tol, Validator::rule(at_least(0.0), unbounded()) + " [s]");
  }
  if (block_rows < 1) v.fail("block_rows", std::to_string(block_rows), "must be >= 1");
  if (threads < 1) v.fail("threads", std::to_string(threads), "must be >= 1");
  offset.validate();
  if (force_free) force_free->validate();
}

void Thresholds::validate() const {
  const Validator v("score threshold");
  if (min_f1) v.in_range("min_f1", *min_f1, at_least(0.0), at_most(1.0));
  if (max_fp_per_hour) v.non_negative("max_fp_per_hour", *max_fp_per_hour);
}

std::string format_number(double v) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return printf_number("%.6g", v);
}

// ------------------------------------------------------------------ state timeline

void StateTimeline::add(double t, log::BehaviorState state) {
  if (!std::isfinite(t)) {
    throw InputError("state timeline: time " + format_number(t) + " s is not finite");
  }
  if (!runs_.empty() && !(t > t_last_)) {
    throw InputError("state timeline: time " + format_number(t) + " s is not after " +
                     format_number(t_last_) + " s");
  }
  if (runs_.empty() || runs_.back().state != state) runs_.push_back({t, state});
  t_last_ = t;
}

void StateTimeline::add(const log::SampleBlock& block) {
  if (block.state.size() == 0) return;
  if (block.state.size() != block.rows()) {
    throw InputError("state timeline: block has " + std::to_string(block.state.size()) +
                     " state rows for " + std::to_string(block.rows()) + " samples");
  }
  for (log::Index i = 0; i < block.rows(); ++i) {
    const int code = block.state[i];
    if (!log::is_behavior_state_code(code)) {
      throw InputError("state timeline: row " + std::to_string(block.first + i) + ": state code " +
                       std::to_string(code) + " is not a known behaviour state");
    }
    add(block.t[i], static_cast<log::BehaviorState>(code));
  }
}

std::optional<log::BehaviorState> StateTimeline::at(double t) const noexcept {
  if (runs_.empty()) return std::nullopt;
  // First run starting after t; the one before it holds t (or t precedes the log: first run).
  const auto it = std::upper_bound(runs_.begin(), runs_.end(), t,
                                   [](double value, const Run& r) { return value < r.t_start; });
  return it == runs_.begin() ? runs_.front().state : std::prev(it)->state;
}

std::map<std::string, double> StateTimeline::durations() const {
  std::map<std::string, double> out;
  for (std::size_t i = 0; i < runs_.size(); ++i) {
    const double end = i + 1 < runs_.size() ? runs_[i + 1].t_start : t_last_;
    out[std::string(log::to_string(runs_[i].state))] += end - runs_[i].t_start;
  }
  return out;
}

// ------------------------------------------------------------------ figures

LatencyStats latency_stats(std::vector<double> latencies) {
  LatencyStats s;
  s.count = static_cast<long long>(latencies.size());
  if (latencies.empty()) {
    s.median = s.p95 = s.max = kNaN;
    return s;
  }
  std::sort(latencies.begin(), latencies.end());
  const std::size_t n = latencies.size();
  s.median = n % 2 == 1 ? latencies[n / 2] : (latencies[n / 2 - 1] + latencies[n / 2]) / 2.0;
  // Nearest rank in integers: ceil(0.95 n) without floating-point rounding at exact multiples.
  const std::size_t rank = (95 * n + 99) / 100;
  s.p95 = latencies[rank - 1];
  s.max = latencies.back();
  return s;
}

double Tally::precision() const noexcept {
  const long long d = detections();
  return d == 0 ? 1.0 : static_cast<double>(tp) / static_cast<double>(d);
}

double Tally::recall() const noexcept {
  const long long p = positives();
  return p == 0 ? 1.0 : static_cast<double>(tp_labels) / static_cast<double>(p);
}

double Tally::f1() const noexcept {
  const double p = precision();
  const double r = recall();
  return p + r == 0.0 ? 0.0 : 2.0 * p * r / (p + r);
}

double Tally::joint_accuracy() const noexcept {
  return joint_named == 0 ? kNaN
                          : static_cast<double>(joint_correct) / static_cast<double>(joint_named);
}

double Tally::fp_per_hour() const noexcept {
  if (fp == 0) return 0.0;
  if (!(duration_s > 0.0)) return kInf;
  return static_cast<double>(fp) / (duration_s / units::kSecondsPerHour);
}

Tally& Tally::operator+=(const Tally& o) {
  tp += o.tp;
  fp += o.fp;
  tp_labels += o.tp_labels;
  fn += o.fn;
  joint_named += o.joint_named;
  joint_correct += o.joint_correct;
  duration_s += o.duration_s;
  for (const auto& [k, n] : o.fp_by_kind) fp_by_kind[k] += n;
  for (const auto& [k, n] : o.fn_by_reason) fn_by_reason[k] += n;
  latencies_s.insert(latencies_s.end(), o.latencies_s.begin(), o.latencies_s.end());
  return *this;
}

// ------------------------------------------------------------------ matching

LogScore score_events(std::span<const recognizer::Event> events, std::span<const log::Label> labels,
                      double duration_s, const StateTimeline* timeline, const ScoreOptions& options) {
  options.validate();
  if (timeline != nullptr && timeline->empty()) timeline = nullptr;
  const double tol = options.tol;

  // Malformed times would silently compare false everywhere and corrupt the sweeps below.
  for (std::size_t i = 0; i < events.size(); ++i) {
    const auto& e = events[i];
    if ((e.recognized && !std::isfinite(e.t_decided)) || (!e.recognized && !std::isfinite(e.t_p1))) {
      throw InputError("scoring: event " + std::to_string(i + 1) + ": " +
                       (e.recognized ? "t_decided" : "t_p1") + " is not finite");
    }
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const auto& l = labels[i];
    if (!std::isfinite(l.t_start) || !std::isfinite(l.t_end) || l.t_end < l.t_start) {
      throw InputError("scoring: label " + std::to_string(i + 1) + " (" +
                       std::string(log::to_string(l.kind)) + ", " + format_number(l.t_start) +
                       ".." + format_number(l.t_end) +
                       "): t_start and t_end must be finite with t_end >= t_start");
    }
  }
  if (!(duration_s >= 0.0) || !std::isfinite(duration_s)) {
    throw InputError("scoring: duration " + format_number(duration_s) +
                     " s must be finite and >= 0");
  }

  std::vector<std::size_t> detections;  // indices into events
  std::vector<std::size_t> rejected;
  for (std::size_t i = 0; i < events.size(); ++i) {
    (events[i].recognized ? detections : rejected).push_back(i);
  }
  std::stable_sort(detections.begin(), detections.end(), [&](std::size_t x, std::size_t y) {
    return events[x].t_decided < events[y].t_decided;
  });
  std::stable_sort(rejected.begin(), rejected.end(),
                   [&](std::size_t x, std::size_t y) { return events[x].t_p1 < events[y].t_p1; });

  const std::vector<std::size_t> by_start =
      stable_order(labels.size(), [&](std::size_t i) { return labels[i].t_start; });
  std::vector<std::size_t> taps;  // double_tap labels, by t_start
  for (std::size_t i : by_start) {
    if (labels[i].kind == log::LabelKind::double_tap) taps.push_back(i);
  }

  LogScore out;
  out.has_state = timeline != nullptr;
  out.total.duration_s = duration_s;
  if (timeline != nullptr) {
    for (const auto& [state, d] : timeline->durations()) out.by_state[state].duration_s = d;
  }
  auto state_tally = [&](const std::string& state) -> Tally* {
    return state.empty() ? nullptr : &out.by_state[state];
  };

  // Matching sweep. With detections in time order, [tap_front, tap_added) holds the double taps
  // that have started; every tap before tap_front is matched or expired (t_end + tol < t_d, so for
  // every later detection too). The first unexpired tap from tap_front is therefore the first
  // unmatched tap by t_start whose window holds t_d, and matching it only ever consumes the front:
  // O(detections + labels) after sorting.
  std::vector<char> tap_matched(taps.size(), 0);
  std::size_t tap_front = 0;
  std::size_t tap_added = 0;
  // FP attribution sweep over all labels: after dropping the prefix that ended before t_d (ended
  // for every later t_d too), the front is the first label by t_start whose interval holds t_d.
  std::size_t any_front = 0;
  std::size_t any_added = 0;

  for (std::size_t di : detections) {
    const recognizer::Event& e = events[di];
    const double t = e.t_decided;
    const std::string state = state_name(timeline, t);
    Tally* st = state_tally(state);

    while (tap_added < taps.size() && labels[taps[tap_added]].t_start <= t) ++tap_added;
    while (tap_front < tap_added && labels[taps[tap_front]].t_end + tol < t) ++tap_front;
    if (tap_front < tap_added) {
      const log::Label& l = labels[taps[tap_front]];
      tap_matched[tap_front] = 1;
      ++tap_front;
      const double latency = t - l.t_end;
      const std::string label_state = state_name(timeline, l.t_start);
      for (Tally* tally : {&out.total, st}) {
        if (tally == nullptr) continue;
        ++tally->tp;
        tally->latencies_s.push_back(latency);
        if (l.joint != 0) {
          ++tally->joint_named;
          if (e.joint + 1 == l.joint) ++tally->joint_correct;
        }
      }
      ++out.total.tp_labels;
      if (Tally* lt = state_tally(label_state)) ++lt->tp_labels;
      continue;
    }

    while (any_added < by_start.size() && labels[by_start[any_added]].t_start <= t) ++any_added;
    while (any_front < any_added && labels[by_start[any_front]].t_end < t) ++any_front;
    const std::string kind = any_front < any_added
                                 ? std::string(log::to_string(labels[by_start[any_front]].kind))
                                 : std::string(kBackground);
    for (Tally* tally : {&out.total, st}) {
      if (tally == nullptr) continue;
      ++tally->fp;
      ++tally->fp_by_kind[kind];
    }
    out.misses.push_back({true, t, t, e.joint + 1, kind, state});
  }

  for (std::size_t k = 0; k < taps.size(); ++k) {
    if (tap_matched[k] != 0) continue;
    const log::Label& l = labels[taps[k]];
    const auto it = std::lower_bound(rejected.begin(), rejected.end(), l.t_start,
                                     [&](std::size_t ei, double v) { return events[ei].t_p1 < v; });
    const std::string reason = it != rejected.end() && events[*it].t_p1 <= l.t_end
                                   ? reason_name(events[*it].reason)
                                   : std::string(kNoCandidate);
    const std::string state = state_name(timeline, l.t_start);
    for (Tally* tally : {&out.total, state_tally(state)}) {
      if (tally == nullptr) continue;
      ++tally->fn;
      ++tally->fn_by_reason[reason];
    }
    out.misses.push_back({false, l.t_start, l.t_end, l.joint, reason, state});
  }
  std::stable_sort(out.misses.begin(), out.misses.end(),
                   [](const Miss& x, const Miss& y) { return x.t < y.t; });
  out.candidates = static_cast<long long>(events.size());
  return out;
}

// ------------------------------------------------------------------ streaming entry points

namespace {

/// score_log on an opened log; `ref` names it in messages and in the score.
LogScore score_reader(log::LogReader& reader, const log::LogRef& ref,
                      const recognizer::Params& params, const ScoreOptions& options,
                      const Reopen& reopen) {
  const log::LogHeader& h = reader.header();
  scoring::require_recognizable(h, params);

  const StateRun run =
      recognize_by_state(reader, reopen, {params, options.force_free.value_or(params)},
                         options.block_rows, options.offset);
  const StateTimeline& timeline = run.timeline;

  const double duration = h.samples > 0 ? h.t_last - h.t_first : 0.0;
  LogScore s;
  try {
    s = score_events(run.result.events, h.labels, duration,
                     h.layout.has_state ? &timeline : nullptr, options);
  } catch (const InputError& e) {
    throw InputError(context_message(where_of(ref), e.what()));
  }
  s.file = ref.file.string();
  s.log = ref.log;
  s.samples = static_cast<long long>(h.samples);
  s.labels = static_cast<long long>(h.labels.size());
  return s;
}

}  // namespace

LogScore score_log(const log::LogRef& ref, const recognizer::Params& params,
                   const ScoreOptions& options) {
  options.validate();
  log::ReadOptions read_options;
  read_options.allow_nan = options.allow_nan;
  read_options.columns = options.columns;
  read_options.bag = options.bag;
  const auto reader = log::open_log(ref, read_options);
  return score_reader(*reader, ref, params, options,
                      [&] { return log::open_log(ref, read_options); });
}

LogScore score_log(const log::JointLog& log, const std::string& file,
                   const recognizer::Params& params, const ScoreOptions& options) {
  options.validate();
  const auto reader = log::open_memory_log(log, {.allow_nan = options.allow_nan}, file);
  return score_reader(*reader, {file, log.meta.name, log::Format::hdf5}, params, options, [&] {
    return log::open_memory_log(log, {.allow_nan = options.allow_nan}, file);
  });
}

std::vector<std::string> ScoreSummary::warnings() const {
  std::vector<std::string> out;
  for (const LogScore& l : logs) {
    if (l.labels > 0) continue;
    out.push_back("file '" + l.file + "', log '" + l.log + "': no labels (none in the file and no '" +
                  log::labels_sidecar_path(l.file).string() +
                  "' beside it): every detection counts as a false positive");
  }
  return out;
}

void accumulate(ScoreSummary& summary, LogScore log) {
  summary.total += log.total;
  if (log.has_state) {
    for (const auto& [state, t] : log.by_state) summary.by_state[state] += t;
  } else {
    ++summary.logs_without_state;
  }
  summary.logs.push_back(std::move(log));
}

namespace {
/// A log's score or, where a log may be skipped (keep_going), the one-line reason it was not.
using Scored = std::variant<LogScore, std::string>;

/// score_log(args...), or with keep_going its InputError's message.
template <class... Args>
Scored score_or_skip(bool keep_going, const Args&... args) {
  if (!keep_going) return score_log(args...);
  try {
    return score_log(args...);
  } catch (const InputError& e) {
    return std::string(e.what());
  }
}

void add(ScoreSummary& summary, Scored&& item) {
  if (auto* skipped = std::get_if<std::string>(&item)) {
    summary.skipped.push_back(std::move(*skipped));
  } else {
    accumulate(summary, std::move(std::get<LogScore>(item)));
  }
}

/// Nothing scored is no score: empty totals would read as a perfect F1.
void require_scored(const ScoreSummary& summary, const char* none) {
  if (!summary.logs.empty()) return;
  if (summary.skipped.empty()) throw InputError(std::string("score: ") + none);
  throw InputError("no log could be scored: " + std::to_string(summary.skipped.size()) +
                   " skipped, the first: " + summary.skipped.front());
}

ScoreSummary empty_summary(const recognizer::Params& params, const ScoreOptions& options) {
  options.validate();
  params.validate();
  ScoreSummary summary;
  summary.params = params;
  summary.options = options;
  return summary;
}
}  // namespace

ScoreSummary score(std::span<const std::filesystem::path> paths, const recognizer::Params& params,
                   const ScoreOptions& options, const Progress& progress) {
  ScoreSummary summary = empty_summary(params, options);
  if (paths.empty()) throw InputError("score: no file or directory given");
  const auto report = [&](std::size_t done, std::size_t total) {
    if (progress) progress(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
  };
  if (!options.keep_going) {
    const std::vector<log::LogRef> refs = log::list_logs(paths);
    report(0, refs.size());
    detail::run_in_order<LogScore>(
        refs.size(), options.threads,
        [&](std::size_t i) { return score_log(refs[i], params, options); },
        [&](std::size_t i, LogScore&& s) {
          accumulate(summary, std::move(s));
          report(i + 1, refs.size());
        });
  } else {
    // File by file, so a corrupt file in a directory costs only its own logs. Only input errors
    // are skipped: a bad parameter or an I/O failure would fail every log alike.
    const std::vector<std::filesystem::path> files = log::list_log_files(paths);
    report(0, files.size());
    // A file's logs in order, each scored or the reason it was skipped.
    detail::run_in_order<std::vector<Scored>>(
        files.size(), options.threads,
        [&](std::size_t f) {
          std::vector<Scored> out;
          std::vector<log::LogRef> refs;  // stays empty when the file cannot be listed
          try {
            const std::filesystem::path one[] = {files[f]};
            refs = log::list_logs(one);
          } catch (const InputError& e) {
            out.emplace_back(std::string(e.what()));
          }
          for (const log::LogRef& ref : refs)
            out.push_back(score_or_skip(true, ref, params, options));
          return out;
        },
        [&](std::size_t f, std::vector<Scored>&& items) {
          for (Scored& item : items) add(summary, std::move(item));
          report(f + 1, files.size());
        });
  }
  require_scored(summary, "the given paths hold no log");
  return summary;
}

ScoreSummary score(std::span<const MemoryLog> logs, const recognizer::Params& params,
                   const ScoreOptions& options, const Progress& progress) {
  ScoreSummary summary = empty_summary(params, options);
  if (logs.empty()) throw InputError("score: no log given");
  for (std::size_t i = 0; i < logs.size(); ++i) {
    if (logs[i].log == nullptr) {
      throw ConfigError("score: log " + std::to_string(i) + " of " + std::to_string(logs.size()) +
                        " is null");
    }
  }
  const auto report = [&](std::size_t done) {
    if (progress) progress(static_cast<std::int64_t>(done), static_cast<std::int64_t>(logs.size()));
  };
  report(0);
  detail::run_in_order<Scored>(
      logs.size(), options.threads,
      [&](std::size_t i) {
        return score_or_skip(options.keep_going, *logs[i].log, logs[i].file, params, options);
      },
      [&](std::size_t i, Scored&& item) {
        add(summary, std::move(item));
        report(i + 1);
      });
  require_scored(summary, "no log given");
  return summary;
}

// ------------------------------------------------------------------ thresholds

std::string ThresholdFailure::message() const {
  return figure + " " + format_number(measured) + " " + relation + " " + key + " " +
         format_number(limit);
}

std::vector<ThresholdFailure> check(const Tally& total, const Thresholds& thresholds) {
  thresholds.validate();
  std::vector<ThresholdFailure> failed;
  if (thresholds.min_f1 && total.f1() < *thresholds.min_f1) {
    failed.push_back({"min_f1", "F1", total.f1(), "<", *thresholds.min_f1});
  }
  // fp_per_hour() may be +inf (FPs in a zero-length log): that fails any finite limit, as it should.
  if (thresholds.max_fp_per_hour && total.fp_per_hour() > *thresholds.max_fp_per_hour) {
    failed.push_back({"max_fp_per_hour", "FP/h", total.fp_per_hour(), ">",
                      *thresholds.max_fp_per_hour});
  }
  return failed;
}

}  // namespace dteach::scoring
