// Params validation and text overrides.
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "params_fields.hpp"

namespace dteach::recognizer {

namespace {

const Validator kCheck("recognizer parameter");

double parse_value(std::string_view key, std::string_view text) {
  // Spaces are allowed around values, as in `--set c1="8, 8, 4"`.
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  const std::optional<double> v = parse_finite(text);
  if (!v) kCheck.fail(key, "'" + display_value(text) + "' is not a finite number");
  return *v;
}

}  // namespace

void Params::validate() const {
  if (c1.empty()) kCheck.fail("c1", "needs one threshold per joint, got none");
  if (c1.size() > static_cast<size_t>(kMaxJoints)) {
    kCheck.fail("c1", std::to_string(c1.size()) + " joints, at most " + std::to_string(kMaxJoints) +
                          " supported");
  }
  kCheck.positive_each("c1", c1);
  kCheck.positive("a", a);
  kCheck.non_negative("t1", t1);
  kCheck.finite("t2", t2);
  if (!(t1 < t2)) kCheck.fail("t1", t1, "must be < t2 = " + format_shortest(t2));
  kCheck.positive("s", s);
  kCheck.positive("e_v", e_v);
  kCheck.positive("e_f", e_f);
  kCheck.in_range("dip", dip, above(0.0), at_most(1.0));
}

void Params::validate(int dof) const {
  validate();
  if (static_cast<int>(c1.size()) != dof) {
    kCheck.fail("c1", "has " + std::to_string(c1.size()) + " thresholds but the log has " +
                          std::to_string(dof) + " joints");
  }
}

void set_param(Params& p, std::string_view key, std::string_view value) {
  if (key == "c1") {
    std::vector<double> c1;
    std::string_view rest = value;
    while (true) {
      const auto comma = rest.find(',');
      c1.push_back(parse_value("c1", rest.substr(0, comma)));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    p.c1 = std::move(c1);
    return;
  }
  double* field = detail::scalar_field(p, key);
  if (field == nullptr) {
    std::string known;
    for (std::string_view k : detail::kKeys) known += (known.empty() ? "" : ", ") + std::string(k);
    throw ConfigError("unknown recognizer parameter '" + display_value(key) +
                      "' (expected one of " + known + ")");
  }
  *field = parse_value(key, value);
}

void set_param(Params& p, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError("recognizer override '" + display_value(assignment) +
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
