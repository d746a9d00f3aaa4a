#include "dteach/recognizer/report.hpp"

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

#include "dteach/core/number.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::recognizer {

namespace {
// CSV cells: empty for "no value" (NaN), else the shortest round-trip form.
std::string num(double v) { return std::isnan(v) ? std::string() : format_shortest(v); }
nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
}  // namespace

std::string events_text(const std::vector<LogEvents>& logs) {
  std::string out;
  for (const auto& l : logs) {
    std::array<size_t, kReasonCount> counts{};
    out += "== " + l.file + (l.log.empty() ? "" : " [" + l.log + "]") + ": " +
           std::to_string(l.result.samples) + " samples\n";
    for (const Event& e : l.result.events) {
      out += "  " + describe(e) + "\n";
      ++counts[static_cast<size_t>(e.reason)];
    }
    out += "  candidates: " + std::to_string(l.result.events.size());
    for (int r = 0; r < kReasonCount; ++r) {
      out += ", " + std::string(to_string(static_cast<Reason>(r))) + " " +
             std::to_string(counts[static_cast<size_t>(r)]);
    }
    if (l.result.skipped > 0) out += ", skipped samples " + std::to_string(l.result.skipped);
    out += "\n";
  }
  return out;
}

std::string events_csv(const std::vector<LogEvents>& logs) {
  std::string out =
      "file,log,outcome,reason,joint,t_start,t_p1,p1,ratio,c2,t_p2,p2,t_v,t_decided,int_v,int_f\n";
  for (const auto& l : logs) {
    for (const Event& e : l.result.events) {
      out += l.file + "," + l.log + "," + (e.recognized ? "recognized" : "rejected") + "," +
             std::string(to_string(e.reason)) + "," + std::to_string(e.joint + 1) + "," +
             num(e.t_start) + "," + num(e.t_p1) + "," + num(e.p1) + "," + num(e.ratio) + "," +
             num(e.c2) + "," + num(e.t_p2) + "," + num(e.p2) + "," + num(e.t_v) + "," +
             num(e.t_decided) + "," + num(e.int_v) + "," + num(e.int_f) + "\n";
    }
  }
  return out;
}

namespace {
/// Json: nlohmann::ordered_json keeps the order written (the tune and score reports keep it),
/// nlohmann::json sorts the keys (events_json's document).
template <typename Json>
Json params_object(const Params& p) {
  Json j{{"c1", p.c1}, {"a", p.a},     {"t1", p.t1},   {"t2", p.t2},
         {"s", p.s},   {"e_v", p.e_v}, {"e_f", p.e_f}, {"dip", p.dip}};
  if (p.c2_mode == C2Mode::decay) {  // beyond the paper: only when used
    j["c2_mode"] = "decay";
    j["a_min"] = p.a_min;
    j["tau_r"] = p.tau_r;
  }
  return j;
}
}  // namespace

std::string to_json(const Params& params) {
  return params_object<nlohmann::ordered_json>(params).dump();
}

std::string events_json(const std::vector<LogEvents>& logs, const Params& p) {
  nlohmann::json root;
  root["params"] = params_object<nlohmann::json>(p);
  root["logs"] = nlohmann::json::array();
  for (const auto& l : logs) {
    nlohmann::json jl = {{"file", l.file},
                         {"log", l.log},
                         {"samples", l.result.samples},
                         {"skipped", l.result.skipped}};
    jl["events"] = nlohmann::json::array();
    for (const Event& e : l.result.events) {
      jl["events"].push_back({{"outcome", e.recognized ? "recognized" : "rejected"},
                              {"reason", std::string(to_string(e.reason))},
                              {"joint", e.joint + 1},
                              {"t_start", jnum(e.t_start)},
                              {"t_p1", jnum(e.t_p1)},
                              {"p1", jnum(e.p1)},
                              {"ratio", jnum(e.ratio)},
                              {"c2", jnum(e.c2)},
                              {"t_p2", jnum(e.t_p2)},
                              {"p2", jnum(e.p2)},
                              {"t_v", jnum(e.t_v)},
                              {"t_decided", jnum(e.t_decided)},
                              {"int_v", jnum(e.int_v)},
                              {"int_f", jnum(e.int_f)}});
    }
    root["logs"].push_back(std::move(jl));
  }
  return root.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace dteach::recognizer
