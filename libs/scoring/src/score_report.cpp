// Event-level scoring's reports: the text tables and the JSON document of a ScoreSummary.
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dteach/core/number.hpp"
#include "dteach/core/units.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::scoring {

namespace {


// Insertion-ordered, so documents read top-down (schema, options, totals, then per-log detail).
using Json = nlohmann::ordered_json;

/// Fixed decimals for tables (NaN as n/a, infinities spelled out).
std::string fixed(double v, int decimals) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return format_fixed(v, decimals);
}

Json json_number(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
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
         " deg, e_f " + format_number(p.e_f) + " Nm s, dip " + format_number(p.dip) +
         (p.c2_mode == recognizer::C2Mode::decay
              ? ", c2_mode decay, a_min " + format_number(p.a_min) + ", tau_r " +
                    format_number(p.tau_r) + " s"
              : std::string());
}

}  // namespace

std::string ScoreSummary::brief_report() const {
  const Tally& t = total;
  return "score: " + std::to_string(logs.size()) + (logs.size() == 1 ? " log, " : " logs, ") +
         fixed(t.duration_s / units::kSecondsPerHour, 3) + " h: TP " + std::to_string(t.tp) + " FP " +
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
  if (per_state()) {
    // Which set scored which state: the by-state table below is then per set.
    out += "params (locked and every state but force_free): " + params_line(params) + "\n";
    out += "params (force_free, candidates that began in it): " +
           params_line(*options.force_free) + "\n\n";
  } else {
    out += "params: " + params_line(params) + "\n\n";
  }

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
  const auto params_json = [](const recognizer::Params& p) {
    return Json::parse(recognizer::to_json(p));
  };
  o["params"] = params_json(params);
  // Only with per-state sets, so the document of a run without them is unchanged.
  if (per_state()) o["params_force_free"] = params_json(*options.force_free);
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
