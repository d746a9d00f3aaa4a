// Params validation and text overrides.
#include <charconv>
#include <cmath>
#include <string>

#include "dteach/core/number.hpp"
#include "dteach/core/error.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {

namespace {

std::string num(double v) {
  return format_shortest(v);
}

[[noreturn]] void bad(const std::string& field, double value, const std::string& rule) {
  throw ConfigError("recognizer parameter " + field + " = " + num(value) + ": " + rule);
}

void positive(const std::string& field, double v) {
  if (!std::isfinite(v) || !(v > 0.0)) bad(field, v, "must be a finite number > 0");
}

double parse_double(std::string_view key, std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  double v = 0.0;
  const char* end = text.data() + text.size();
  auto res = std::from_chars(text.data(), end, v);
  if (text.empty() || res.ec != std::errc() || res.ptr != end) {
    throw ConfigError("recognizer parameter " + std::string(key) + ": '" + std::string(text) +
                      "' is not a number");
  }
  return v;
}

}  // namespace

void Params::validate() const {
  if (c1.empty())
    throw ConfigError("recognizer parameter c1: needs one threshold per joint, got none");
  if (c1.size() > static_cast<size_t>(kMaxJoints)) {
    throw ConfigError("recognizer parameter c1: " + std::to_string(c1.size()) +
                      " joints, at most " + std::to_string(kMaxJoints) + " supported");
  }
  for (size_t i = 0; i < c1.size(); ++i) positive("c1[" + std::to_string(i + 1) + "]", c1[i]);
  positive("a", a);
  if (!std::isfinite(t1) || t1 < 0.0) bad("t1", t1, "must be a finite number >= 0");
  if (!std::isfinite(t2)) bad("t2", t2, "must be finite");
  if (!(t1 < t2)) bad("t1", t1, "must be < t2 = " + num(t2));
  positive("s", s);
  positive("e_v", e_v);
  positive("e_f", e_f);
  if (!std::isfinite(dip) || !(dip > 0.0) || dip > 1.0) bad("dip", dip, "must be in (0, 1]");
}

void Params::validate(int dof) const {
  validate();
  if (static_cast<int>(c1.size()) != dof) {
    throw ConfigError("recognizer parameter c1: has " + std::to_string(c1.size()) +
                      " thresholds but the log has " + std::to_string(dof) + " joints");
  }
}

void set_param(Params& p, std::string_view key, std::string_view value) {
  if (key == "c1") {
    std::vector<double> c1;
    std::string_view rest = value;
    while (true) {
      const auto comma = rest.find(',');
      c1.push_back(parse_double("c1", rest.substr(0, comma)));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    p.c1 = std::move(c1);
    return;
  }
  double* field = nullptr;
  if (key == "a")
    field = &p.a;
  else if (key == "t1")
    field = &p.t1;
  else if (key == "t2")
    field = &p.t2;
  else if (key == "s")
    field = &p.s;
  else if (key == "e_v")
    field = &p.e_v;
  else if (key == "e_f")
    field = &p.e_f;
  else if (key == "dip")
    field = &p.dip;
  if (field == nullptr) {
    throw ConfigError("unknown recognizer parameter '" + std::string(key) +
                      "' (expected one of c1, a, t1, t2, s, e_v, e_f, dip)");
  }
  *field = parse_double(key, value);
}

void set_param(Params& p, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError("recognizer override '" + std::string(assignment) +
                      "': expected key=value, e.g. a=0.8 or c1=8,8,4,4,2,2,1");
  }
  set_param(p, assignment.substr(0, eq), assignment.substr(eq + 1));
}

std::string_view to_string(Reason r) noexcept {
  switch (r) {
    case Reason::none:
      return "recognized";
    case Reason::moving:
      return "moving";
    case Reason::loaded:
      return "loaded";
    case Reason::too_early:
      return "too_early";
    case Reason::second_peak_too_small:
      return "second_peak_too_small";
    case Reason::timeout:
      return "timeout";
  }
  return "invalid";
}

}  // namespace dteach::recognizer
