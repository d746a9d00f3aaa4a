// Reports of a tuning run and the tuned calibration file.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dteach/core/number.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/tuning/tune.hpp"

namespace dteach::tuning {

namespace {

std::string fixed3(double v) {
  if (std::isnan(v)) return "n/a";
  return format_fixed(v, 3);
}

/// The tuned parameters: a_min in c2_mode decay, s and dip when they are tuned (`window`).
std::string params_text(const recognizer::Params& p, bool window) {
  std::string c1;
  for (double v : p.c1) c1 += (c1.empty() ? "" : ",") + scoring::format_number(v);
  std::string out = "c1 [" + c1 + "] Nm, a " + scoring::format_number(p.a);
  if (p.c2_mode == recognizer::C2Mode::decay) out += ", a_min " + scoring::format_number(p.a_min);
  out += ", t1 " + scoring::format_number(p.t1) + " s, t2 " + scoring::format_number(p.t2) +
         " s, e_v " + scoring::format_number(p.e_v) + " deg, e_f " + scoring::format_number(p.e_f) +
         " Nm s";
  if (window) {
    out += ", s " + scoring::format_number(p.s) + " s, dip " + scoring::format_number(p.dip);
  }
  return out;
}

/// A YAML flow map of the figures of `m` (shortest round-trip numbers: deterministic text).
std::string metrics_yaml(const Metrics& m) {
  const scoring::Tally& t = m.total;
  return "{tp: " + std::to_string(t.tp) + ", fp: " + std::to_string(t.fp) +
         ", fn: " + std::to_string(t.fn) + ", precision: " + format_shortest(t.precision()) +
         ", recall: " + format_shortest(t.recall()) + ", f1: " + format_shortest(t.f1()) +
         ", fp_per_hour: " + format_shortest(t.fp_per_hour()) +
         ", fa_locked: " + std::to_string(m.fa_locked) +
         ", duration_s: " + format_shortest(t.duration_s) + "}";
}

/// "a 0.452: 0.031 below, 0.089 above" (a side without failure in the box: "none down to 0.1").
std::string margin_text(const ThresholdMargin& m) {
  const std::string u = m.unit.empty() ? "" : " " + m.unit;
  auto side = [&](double d, double box, const char* where, const char* to) {
    return std::isnan(d) ? std::string("none ") + to + " " + scoring::format_number(box) + u
                         : scoring::format_number(d) + u + " " + where;
  };
  return m.name + " " + scoring::format_number(m.value) + u + ": " +
         side(m.margin_below(), m.box_below, "below", "down to") + ", " +
         side(m.margin_above(), m.box_above, "above", "up to") + " (" +
         (m.permissive_above ? "above" : "below") + " lets more through)";
}

}  // namespace

std::string metrics_line(const Metrics& m) {
  const scoring::Tally& t = m.total;
  return "TP " + std::to_string(t.tp) + " FP " + std::to_string(t.fp) + " FN " +
         std::to_string(t.fn) + ", P " + fixed3(t.precision()) + " R " + fixed3(t.recall()) +
         " F1 " + fixed3(t.f1()) + ", " + fixed3(t.fp_per_hour()) + " FP/h (" +
         std::to_string(m.fa_locked) + " while locked), cost " + format_shortest(m.cost);
}

std::string TuneSummary::brief_report() const {
  return "tune: " + std::string(to_string(status)) + ", validation F1 " +
         fixed3(prior_val.total.f1()) + " -> " + fixed3(tuned_val.total.f1()) + ", FP/h " +
         fixed3(prior_val.total.fp_per_hour()) + " -> " + fixed3(tuned_val.total.fp_per_hour()) +
         ", " + std::to_string(exact_evaluations) + " exact evaluations, " +
         fixed3(wall_time_s) + " s";
}

std::string TuneSummary::full_report() const {
  std::ostringstream o;
  o << "dteach tune: " << train_logs.size() << " training logs, " << val_logs.size()
    << " validation logs (split by log, seed " << options.seed << ")\n";
  o << "  train:";
  for (const auto& l : train_logs) o << " " << l;
  o << "\n  validation:";
  for (const auto& l : val_logs) o << " " << l;
  o << "\nepisodes (training split): " << episodes << ", of which " << positive_episodes
    << " double taps; " << unreachable_double_taps
    << " double taps have no episode (missed at any threshold)\n";
  o << "prior: " << params_text(options.prior, options.tune_window) << "\n";
  o << "tuned: " << params_text(tuned, options.tune_window) << "\n\n";
  o << "stages (start, temperature, Ceres iterations, surrogate cost, exact training result):\n";
  for (const Stage& s : stages) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "  start %d  T %-6g  it %3d  surrogate %10.4f -> %10.4f  ",
                  s.start, s.temperature, s.iterations, s.surrogate_initial, s.surrogate_final);
    o << buf << metrics_line(s.train) << "\n";
  }
  for (const DroppedStart& d : dropped) {
    o << "  start " << d.start << " dropped after T " << format_shortest(d.temperature)
      << ": the same point as start " << d.kept << " (exact result and coordinates)\n";
  }
  o << "\n                 before (prior, fixes applied)        after (tuned)\n";
  o << "  train:      " << metrics_line(prior_train) << "\n";
  o << "              " << metrics_line(tuned_train) << "\n";
  o << "  validation: " << metrics_line(prior_val) << "\n";
  o << "              " << metrics_line(tuned_val) << "\n";
  o << "exact evaluations (training split): " << exact_evaluations << "; wall time "
    << fixed3(wall_time_s) << " s\n";
  if (window_applied) {
    o << "dip and s (exact grid search, s in [" << format_shortest(options.s_range.lo) << ", "
      << format_shortest(options.s_range.hi) << "] s, dip in ["
      << format_shortest(options.dip_range.lo) << ", " << format_shortest(options.dip_range.hi)
      << "], " << window_evaluations << " exact evaluations): training before "
      << metrics_line(window_before) << "\n";
  }
  if (margin_applied) {
    o << "safe margin (fraction " << format_shortest(options.margin_fraction)
      << " from the permissive edge, " << margin_evaluations
      << " exact evaluations): training before " << metrics_line(margin_before) << "\n"
      << "  distance to the nearest failing value, the others held:\n";
    for (const ThresholdMargin& m : margins) {
      o << "  " << margin_text(m) << " (was " << scoring::format_number(m.before) << ")\n";
    }
  }
  o << message << "\n" << brief_report() << "\n";
  return o.str();
}

std::string calibration_yaml(const TuneSummary& s, const TuneData& data,
                             const Provenance& provenance) {
  std::string comment =
      "Recognizer thresholds tuned by `dteach tune` (docs/tuning.md) from labelled logs.\n"
      "The `tuning:` section records the data, split, options and exact metrics; the\n"
      "recognizer parameter loader ignores it.";
  if (s.margin_applied) {
    comment +=
        "\nSafe margin: distance to the nearest value at which the exact training result gets"
        "\nworse, the other thresholds held (docs/tuning.md, \"Safe margin\"):";
    for (const ThresholdMargin& m : s.margins) comment += "\n  " + margin_text(m);
  }
  std::ostringstream o;
  o << recognizer::to_yaml(s.tuned, comment);
  o << "tuning:\n";
  o << "  schema: dteach.tune/1\n";
  o << "  command: " << yaml::quoted(provenance.command) << "\n";
  o << "  prior: "
    << yaml::quoted(provenance.prior.empty() ? "built-in (paper Table 2)" : provenance.prior)
    << "\n";
  o << "  status: " << to_string(s.status) << "\n";
  o << "  data:\n";
  for (const auto& [file, hash] : data.files) {
    o << "    - {file: " << yaml::quoted(file) << ", sha256: " << hash << "}\n";
  }
  o << "  split:\n    seed: " << s.options.seed
    << "\n    val_fraction: " << format_shortest(s.options.val_fraction) << "\n    train: [";
  for (std::size_t i = 0; i < s.train_logs.size(); ++i) {
    o << (i ? ", " : "") << yaml::quoted(s.train_logs[i]);
  }
  o << "]\n    validation: [";
  for (std::size_t i = 0; i < s.val_logs.size(); ++i) {
    o << (i ? ", " : "") << yaml::quoted(s.val_logs[i]);
  }
  o << "]\n";
  o << "  fixed: [";
  for (std::size_t i = 0; i < s.options.fixed.size(); ++i) {
    const auto& f = s.options.fixed[i];
    o << (i ? ", " : "") << f.name << (f.value ? "=" + format_shortest(*f.value) : "");
  }
  o << "]\n";
  o << "  options: {fa_weight: " << format_shortest(s.options.fa_weight)
    << ", prior_weight: " << format_shortest(s.options.prior_weight)
    << ", shape_weight: " << format_shortest(s.options.shape_weight)
    << ", starts: " << s.options.starts
    << ", dedup_tolerance: " << format_shortest(s.options.dedup_tolerance)
    << ", max_iterations: " << s.options.max_iterations
    << ", c1_factor: " << format_shortest(s.options.c1_factor)
    << ", tol: " << format_shortest(s.options.score.tol) << ", temperatures: [";
  for (std::size_t i = 0; i < s.options.temperatures.size(); ++i) {
    o << (i ? ", " : "") << format_shortest(s.options.temperatures[i]);
  }
  o << "]";
  if (s.options.tune_window) {
    // Only when on, so that a calibration tuned without it keeps its bytes.
    o << ", tune_window: true, dip_range: [" << format_shortest(s.options.dip_range.lo) << ", "
      << format_shortest(s.options.dip_range.hi) << "], dip_step: "
      << format_shortest(s.options.dip_step) << ", s_range: ["
      << format_shortest(s.options.s_range.lo) << ", " << format_shortest(s.options.s_range.hi)
      << "]";
  }
  o << "}\n";
  o << "  metrics:\n";
  o << "    train: {before: " << metrics_yaml(s.prior_train) << ", after: " << metrics_yaml(s.tuned_train)
    << "}\n";
  o << "    validation: {before: " << metrics_yaml(s.prior_val)
    << ", after: " << metrics_yaml(s.tuned_val) << "}\n";
  o << "  exact_evaluations: " << s.exact_evaluations << "\n";
  if (s.window_applied) {
    o << "  window:\n    exact_evaluations: " << s.window_evaluations
      << "\n    train_before: " << metrics_yaml(s.window_before) << "\n";
  }
  if (s.margin_applied) {
    o << "  margin:\n    fraction: " << format_shortest(s.options.margin_fraction)
      << "\n    rounds: " << s.options.margin_rounds
      << "\n    exact_evaluations: " << s.margin_evaluations
      << "\n    train_before: " << metrics_yaml(s.margin_before) << "\n    thresholds:\n";
    auto num = [](double v) { return std::isnan(v) ? std::string("null") : format_shortest(v); };
    for (const ThresholdMargin& m : s.margins) {
      o << "      - {name: " << yaml::quoted(m.name) << ", before: " << format_shortest(m.before)
        << ", value: " << format_shortest(m.value) << ", fails_below: " << num(m.fails_below)
        << ", fails_above: " << num(m.fails_above) << ", margin_below: " << num(m.margin_below())
        << ", margin_above: " << num(m.margin_above()) << "}\n";
    }
  }
  o << "  episodes: {total: " << s.episodes << ", double_taps: " << s.positive_episodes
    << ", unreachable_double_taps: " << s.unreachable_double_taps << "}\n";
  return o.str();
}

}  // namespace dteach::tuning

#include <nlohmann/json.hpp>

#include "dteach/tuning/tune_search.hpp"

namespace dteach::tuning {

namespace {
using Json = nlohmann::ordered_json;
Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json metrics_json(const Metrics& m) {
  const scoring::Tally& t = m.total;
  return Json{{"tp", t.tp},
              {"fp", t.fp},
              {"fn", t.fn},
              {"precision", num(t.precision())},
              {"recall", num(t.recall())},
              {"f1", num(t.f1())},
              {"fp_per_hour", num(t.fp_per_hour())},
              {"fa_locked", m.fa_locked},
              {"duration_s", num(t.duration_s)},
              {"cost", num(m.cost)}};
}
Json params_json(const recognizer::Params& p) { return Json::parse(recognizer::to_json(p)); }
}  // namespace

std::string report_json(const TuneSummary& s, const SearchResult* search) {
  Json o;
  o["schema"] = "dteach.tune-report/1";
  o["status"] = std::string(to_string(s.status));
  o["message"] = s.message;
  o["seed"] = s.options.seed;
  o["val_fraction"] = s.options.val_fraction;
  o["fa_weight"] = s.options.fa_weight;
  o["split"] = {{"train", s.train_logs}, {"validation", s.val_logs}};
  o["prior"] = params_json(s.options.prior);
  o["tuned"] = params_json(s.tuned);
  o["train"] = {{"before", metrics_json(s.prior_train)}, {"after", metrics_json(s.tuned_train)}};
  o["validation"] = {{"before", metrics_json(s.prior_val)}, {"after", metrics_json(s.tuned_val)}};
  o["exact_evaluations"] = s.exact_evaluations;
  if (s.window_applied) {
    o["window"] = {{"dip_range", {s.options.dip_range.lo, s.options.dip_range.hi}},
                   {"dip_step", s.options.dip_step},
                   {"s_range", {s.options.s_range.lo, s.options.s_range.hi}},
                   {"exact_evaluations", s.window_evaluations},
                   {"train_before", metrics_json(s.window_before)}};
  }
  o["episodes"] = {{"total", s.episodes},
                   {"double_taps", s.positive_episodes},
                   {"unreachable_double_taps", s.unreachable_double_taps}};
  Json stages = Json::array();
  for (const Stage& st : s.stages) {
    stages.push_back({{"start", st.start},
                      {"temperature", st.temperature},
                      {"iterations", st.iterations},
                      {"surrogate_initial", st.surrogate_initial},
                      {"surrogate_final", st.surrogate_final},
                      {"params", params_json(st.params)},
                      {"train", metrics_json(st.train)}});
  }
  o["stages"] = std::move(stages);
  Json dropped = Json::array();
  for (const DroppedStart& d : s.dropped) {
    dropped.push_back({{"start", d.start}, {"temperature", d.temperature}, {"kept", d.kept}});
  }
  o["dropped_starts"] = std::move(dropped);
  if (s.margin_applied) {
    Json th = Json::array();
    for (const ThresholdMargin& m : s.margins) {
      th.push_back({{"name", m.name},
                    {"unit", m.unit},
                    {"before", m.before},
                    {"value", m.value},
                    {"fails_below", num(m.fails_below)},
                    {"fails_above", num(m.fails_above)},
                    {"margin_below", num(m.margin_below())},
                    {"margin_above", num(m.margin_above())},
                    {"permissive_above", m.permissive_above}});
    }
    o["margin"] = {{"fraction", s.options.margin_fraction},
                   {"rounds", s.options.margin_rounds},
                   {"exact_evaluations", s.margin_evaluations},
                   {"train_before", metrics_json(s.margin_before)},
                   {"thresholds", std::move(th)}};
  }
  if (search != nullptr) {
    o["search"] = {{"kind", search->kind == SearchKind::grid ? "grid" : "random"},
                   {"evaluations", search->evaluations},
                   {"val_evaluations", search->val_evaluations},
                   {"best", params_json(search->best)},
                   {"train", metrics_json(search->train)},
                   {"validation", metrics_json(search->val)},
                   {"evaluations_to_train_target", search->evaluations_to_train_target},
                   {"evaluations_to_val_target", search->evaluations_to_val_target}};
  }
  return o.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace dteach::tuning
