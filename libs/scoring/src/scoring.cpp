// Event-level scoring: matching detections to double_tap labels, attribution of the errors,
// and the reports. The matching rules are stated once, in scoring.hpp.
#include "dteach/scoring/scoring.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/scoring/recognize.hpp"

namespace dteach::scoring {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSecondsPerHour = 3600.0;

// Insertion-ordered, so documents read top-down (schema, options, totals, then per-log detail).
using Json = nlohmann::ordered_json;

std::string printf_number(const char* format, double v) {
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), format, v);
  return buf.data();
}

/// Fixed decimals for tables (NaN as n/a, infinities spelled out).
std::string fixed(double v, int decimals) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return buf.data();
}

Json json_number(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

std::string reason_name(recognizer::Reason r) { return std::string(recognizer::to_string(r)); }

/// Where-context of a log, for messages.
Where where_of(const log::LogRef& ref) {
  Where w;
  w.file = ref.file.string();
  w.log = ref.log;
  return w;
}

/// Forwards a LogReader and records the state channel of every block that passes through, so the
/// recognizer and the timeline see the log in one read (reading twice would double the I/O, and
/// driving the Recognizer here would duplicate recognize()'s choices, e.g. its window sizing).
class TimelineTap final : public log::LogReader {
 public:
  TimelineTap(log::LogReader& inner, StateTimeline& timeline)
      : inner_(inner), timeline_(timeline), where_(where_of(inner.header().ref)) {}

  [[nodiscard]] const log::LogHeader& header() const noexcept override { return inner_.header(); }
  bool next(log::SampleBlock& block, log::Index max_rows) override {
    const bool more = inner_.next(block, max_rows);
    if (more && inner_.header().layout.has_state) {
      try {
        timeline_.add(block);
      } catch (const InputError& e) {
        throw InputError(context_message(where_, e.what()));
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
  Where where_;
};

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

// ------------------------------------------------------------------ table rendering

/// Aligned text table: first row is the header; the first `left` columns are left-aligned (names),
/// the rest right-aligned (numbers), so columns of figures line up on their last digit.
std::string render_table(const std::vector<std::vector<std::string>>& rows, std::size_t left,
                         const std::string& indent) {
  if (rows.empty()) return {};
  std::size_t cols = 0;
  for (const auto& r : rows) cols = std::max(cols, r.size());
  std::vector<std::size_t> width(cols, 0);
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], r[i].size());
  }
  std::string out;
  for (const auto& r : rows) {
    std::string line = indent;
    for (std::size_t i = 0; i < cols; ++i) {
      const std::string cell = i < r.size() ? r[i] : std::string();
      const std::string pad(width[i] - cell.size(), ' ');
      if (i > 0) line += "  ";
      line += i < left ? cell + pad : pad + cell;
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  return out;
}

std::string seconds_cell(double v) { return std::isnan(v) ? "n/a" : fixed(v, 3); }

/// The figures of a Tally as table cells, shared by the per-log and per-state tables.
std::vector<std::string> tally_cells(const Tally& t) {
  const LatencyStats lat = t.latency();
  return {fixed(t.duration_s, 1),
          std::to_string(t.detections()),
          std::to_string(t.tp),
          std::to_string(t.fp),
          std::to_string(t.positives()),
          std::to_string(t.tp_labels),
          std::to_string(t.fn),
          fixed(t.precision(), 3),
          fixed(t.recall(), 3),
          fixed(t.f1(), 3),
          t.joint_named == 0 ? "n/a"
                             : fixed(t.joint_accuracy(), 3) + " (" + std::to_string(t.joint_correct) +
                                   "/" + std::to_string(t.joint_named) + ")",
          seconds_cell(lat.median),
          seconds_cell(lat.p95),
          seconds_cell(lat.max),
          fixed(t.fp_per_hour(), 2)};
}

const std::vector<std::string>& tally_header() {
  static const std::vector<std::string> h = {
      "dur [s]", "det", "TP", "FP", "labels", "TP(lab)", "FN", "prec", "recall", "F1",
      "joint acc", "lat med [s]", "lat p95 [s]", "lat max [s]", "FP/h"};
  return h;
}

std::string map_summary(const std::map<std::string, long long>& m) {
  std::string s;
  for (const auto& [k, n] : m) {
    if (n == 0) continue;
    s += (s.empty() ? "" : ", ") + k + " " + std::to_string(n);
  }
  return s.empty() ? "-" : s;
}

/// Breakdown table of a count map (FP by kind, FN by reason): count and share of the total.
std::string breakdown_table(const std::map<std::string, long long>& m, const std::string& head,
                            long long total) {
  std::vector<std::vector<std::string>> rows{{head, "count", "share"}};
  for (const auto& [k, n] : m) {
    rows.push_back({k, std::to_string(n),
                    total > 0 ? fixed(100.0 * static_cast<double>(n) / static_cast<double>(total), 1) + " %"
                              : "n/a"});
  }
  if (rows.size() == 1) return "  (none)\n";
  return render_table(rows, 1, "  ");
}

Json tally_json(const Tally& t) {
  const LatencyStats lat = t.latency();
  Json o;
  o["tp"] = t.tp;
  o["fp"] = t.fp;
  o["tp_labels"] = t.tp_labels;
  o["fn"] = t.fn;
  o["detections"] = t.detections();
  o["positives"] = t.positives();
  o["precision"] = json_number(t.precision());
  o["recall"] = json_number(t.recall());
  o["f1"] = json_number(t.f1());
  o["joint_named"] = t.joint_named;
  o["joint_correct"] = t.joint_correct;
  o["joint_accuracy"] = json_number(t.joint_accuracy());
  o["latency"] = {{"count", lat.count},
                  {"median_s", json_number(lat.median)},
                  {"p95_s", json_number(lat.p95)},
                  {"max_s", json_number(lat.max)}};
  o["duration_s"] = json_number(t.duration_s);
  o["fp_per_hour"] = json_number(t.fp_per_hour());
  o["fp_by_kind"] = t.fp_by_kind;
  o["fn_by_reason"] = t.fn_by_reason;
  return o;
}

Json by_state_json(const std::map<std::string, Tally>& m) {
  Json o = Json::object();
  for (const auto& [state, t] : m) o[state] = tally_json(t);
  return o;
}

std::string params_line(const recognizer::Params& p) {
  std::string c1;
  for (double v : p.c1) c1 += (c1.empty() ? "" : ",") + format_number(v);
  return "c1 " + c1 + " Nm, a " + format_number(p.a) + ", t1 " + format_number(p.t1) + " s, t2 " +
         format_number(p.t2) + " s, s " + format_number(p.s) + " s, e_v " + format_number(p.e_v) +
         " deg, e_f " + format_number(p.e_f) + " Nm s, dip " + format_number(p.dip);
}

}  // namespace

// ------------------------------------------------------------------ options

void ScoreOptions::validate() const {
  const Validator v("score option");
  if (!Validator::within(tol, at_least(0.0), unbounded())) {
    v.fail("tol", tol, Validator::rule(at_least(0.0), unbounded()) + " [s]");
  }
  if (block_rows < 1) v.fail("block_rows", std::to_string(block_rows), "must be >= 1");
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
  return static_cast<double>(fp) / (duration_s / kSecondsPerHour);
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

LogScore score_log(const log::LogRef& ref, const recognizer::Params& params,
                   const ScoreOptions& options) {
  options.validate();
  log::ReadOptions read_options;
  read_options.allow_nan = options.allow_nan;
  read_options.columns = options.columns;
  read_options.bag = options.bag;
  const auto reader = log::open_log(ref, read_options);
  const log::LogHeader& h = reader->header();
  scoring::require_recognizable(h, params);

  StateTimeline timeline;
  TimelineTap tap(*reader, timeline);
  const recognizer::Result run = scoring::recognize(tap, params, options.block_rows);

  const double duration = h.samples > 0 ? h.t_last - h.t_first : 0.0;
  LogScore s;
  try {
    s = score_events(run.events, h.labels, duration, h.layout.has_state ? &timeline : nullptr,
                     options);
  } catch (const InputError& e) {
    throw InputError(context_message(where_of(ref), e.what()));
  }
  s.file = ref.file.string();
  s.log = ref.log;
  s.samples = static_cast<long long>(h.samples);
  s.labels = static_cast<long long>(h.labels.size());
  return s;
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

ScoreSummary score(std::span<const std::filesystem::path> paths, const recognizer::Params& params,
                   const ScoreOptions& options, const Progress& progress) {
  options.validate();
  params.validate();
  ScoreSummary summary;
  summary.params = params;
  summary.options = options;
  const auto report = [&](std::size_t done, std::size_t total) {
    if (progress) progress(static_cast<std::int64_t>(done), static_cast<std::int64_t>(total));
  };
  if (!options.keep_going) {
    const std::vector<log::LogRef> refs = log::list_logs(paths);
    report(0, refs.size());
    for (std::size_t i = 0; i < refs.size(); ++i) {
      accumulate(summary, score_log(refs[i], params, options));
      report(i + 1, refs.size());
    }
    return summary;
  }
  // File by file, so a corrupt file in a directory costs only its own logs. Only input errors
  // are skipped: a bad parameter or an I/O failure would fail every log alike.
  const std::vector<std::filesystem::path> files = log::list_log_files(paths);
  report(0, files.size());
  for (std::size_t f = 0; f < files.size(); ++f) {
    std::vector<log::LogRef> refs;  // stays empty when the file cannot be listed
    try {
      const std::filesystem::path one[] = {files[f]};
      refs = log::list_logs(one);
    } catch (const InputError& e) {
      summary.skipped.emplace_back(e.what());
    }
    for (const log::LogRef& ref : refs) {
      try {
        accumulate(summary, score_log(ref, params, options));
      } catch (const InputError& e) {
        summary.skipped.emplace_back(e.what());
      }
    }
    report(f + 1, files.size());
  }
  if (summary.logs.empty()) {
    throw InputError("no log could be scored: " + std::to_string(summary.skipped.size()) +
                     " skipped, the first: " + summary.skipped.front());
  }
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

// ------------------------------------------------------------------ reports

std::string ScoreSummary::brief_report() const {
  const Tally& t = total;
  return "score: " + std::to_string(logs.size()) + (logs.size() == 1 ? " log, " : " logs, ") +
         fixed(t.duration_s / kSecondsPerHour, 3) + " h: TP " + std::to_string(t.tp) + " FP " +
         std::to_string(t.fp) + " FN " + std::to_string(t.fn) + ", P " + fixed(t.precision(), 3) +
         " R " + fixed(t.recall(), 3) + " F1 " + fixed(t.f1(), 3) + ", " +
         fixed(t.fp_per_hour(), 2) + " FP/h" +
         (skipped.empty() ? "" : ", " + std::to_string(skipped.size()) + " skipped");
}

std::string ScoreSummary::full_report() const {
  std::string out;
  out += "dteach score: " + std::to_string(logs.size()) + (logs.size() == 1 ? " log" : " logs") +
         ", match tolerance " + format_number(options.tol) + " s after a label's end\n";
  if (!skipped.empty()) {
    out += "skipped (unreadable, --keep-going): " + std::to_string(skipped.size()) + "\n";
    for (const std::string& e : skipped) out += "  " + e + "\n";
  }
  out += "params: " + params_line(params) + "\n\n";

  out += "per log:\n";
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> head{"log", "file", "samples", "cand"};
  head.insert(head.end(), tally_header().begin(), tally_header().end());
  rows.push_back(std::move(head));
  long long samples = 0;
  long long candidates = 0;
  for (const LogScore& l : logs) {
    std::vector<std::string> r{l.log, l.file, std::to_string(l.samples), std::to_string(l.candidates)};
    const auto cells = tally_cells(l.total);
    r.insert(r.end(), cells.begin(), cells.end());
    rows.push_back(std::move(r));
    samples += l.samples;
    candidates += l.candidates;
  }
  std::vector<std::string> r{"total", "", std::to_string(samples), std::to_string(candidates)};
  const auto cells = tally_cells(total);
  r.insert(r.end(), cells.begin(), cells.end());
  rows.push_back(std::move(r));
  out += render_table(rows, 2, "  ");
  out += "  (det = detections, cand = all candidates incl. rejected; TP(lab) = matched labels;\n"
         "   latency = t_decided - label t_end over true positives)\n\n";

  out += "false positives by kind (label holding the detection):\n";
  out += breakdown_table(total.fp_by_kind, "kind", total.fp);
  out += "\nfalse negatives by reason (first rejected candidate inside the label):\n";
  out += breakdown_table(total.fn_by_reason, "reason", total.fn);

  out += "\nby behaviour state (detections at t_decided, labels at t_start):\n";
  if (by_state.empty()) {
    out += "  (no log has a state channel)\n";
  } else {
    std::vector<std::vector<std::string>> srows;
    std::vector<std::string> shead{"state"};
    shead.insert(shead.end(), tally_header().begin(), tally_header().end());
    shead.emplace_back("FP kinds");
    shead.emplace_back("FN reasons");
    srows.push_back(std::move(shead));
    for (const auto& [state, t] : by_state) {
      std::vector<std::string> sr{state};
      const auto sc = tally_cells(t);
      sr.insert(sr.end(), sc.begin(), sc.end());
      sr.push_back(map_summary(t.fp_by_kind));
      sr.push_back(map_summary(t.fn_by_reason));
      srows.push_back(std::move(sr));
    }
    out += render_table(srows, 1, "  ");
    if (logs_without_state > 0) {
      out += "  (" + std::to_string(logs_without_state) +
             (logs_without_state == 1 ? " log has" : " logs have") +
             " no state channel and is not in this split)\n";
    }
  }
  out += "\n" + brief_report() + "\n";
  return out;
}

std::string ScoreSummary::to_json() const {
  Json o;
  o["schema"] = "dteach.score/1";
  o["options"] = {{"tol_s", options.tol},
                  {"block_rows", static_cast<long long>(options.block_rows)},
                  {"allow_nan", options.allow_nan}};
  o["params"] = {{"c1", params.c1}, {"a", params.a},     {"t1", params.t1},   {"t2", params.t2},
                 {"s", params.s},   {"e_v", params.e_v}, {"e_f", params.e_f}, {"dip", params.dip}};
  o["total"] = tally_json(total);
  o["by_state"] = by_state_json(by_state);
  o["logs_without_state"] = logs_without_state;
  // Only when something was left out, so the document of a complete run is unchanged.
  if (!skipped.empty()) o["skipped"] = skipped;
  Json arr = Json::array();
  for (const LogScore& l : logs) {
    Json j;
    j["file"] = l.file;
    j["log"] = l.log;
    j["samples"] = l.samples;
    j["candidates"] = l.candidates;
    j["has_state"] = l.has_state;
    j["total"] = tally_json(l.total);
    j["by_state"] = by_state_json(l.by_state);
    Json misses = Json::array();
    for (const Miss& m : l.misses) {
      Json mj;
      mj["type"] = m.false_positive ? "fp" : "fn";
      mj["t_s"] = m.t;
      if (!m.false_positive) mj["t_end_s"] = m.t_end;
      mj["joint"] = m.joint;
      mj["cause"] = m.cause;
      if (!m.state.empty()) mj["state"] = m.state;
      misses.push_back(std::move(mj));
    }
    j["misses"] = std::move(misses);
    arr.push_back(std::move(j));
  }
  o["logs"] = std::move(arr);
  return o.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace dteach::scoring
