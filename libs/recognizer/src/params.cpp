// Params validation and text overrides.
#include <cmath>
#include <optional>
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
  kCheck.positive("a_min", a_min);
  kCheck.positive("tau_r", tau_r);
  if (c2_mode == C2Mode::decay && !(a_min <= a)) {
    kCheck.fail("a_min", a_min,
                "must be <= a = " + format_shortest(a) + " in c2_mode decay (the floor of a)");
  }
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
  if (key == "c2_mode") {
    std::string_view text = value;
    while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
    while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
    const std::optional<C2Mode> mode = detail::parse_c2_mode(text);
    if (!mode) {
      kCheck.fail("c2_mode",
                  "'" + display_value(text) + "' is not a mode (expected constant or decay)");
    }
    p.c2_mode = *mode;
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

std::string_view to_string(C2Mode m) noexcept {
  return m == C2Mode::decay ? "decay" : "constant";
}

double decay_time_constant(double stiffness, double damping, double inertia) {
  const Validator check("transmission");
  check.positive("K", stiffness);
  check.positive("D", damping);
  check.positive("B", inertia);
  const double zeta = damping / (2.0 * std::sqrt(stiffness * inertia));
  if (!(zeta < 1.0)) {
    check.fail("D", damping,
               "gives zeta = D / (2 sqrt(K B)) = " + format_shortest(zeta) +
                   " >= 1: the joint does not ring, no ringing envelope to follow");
  }
  return 2.0 * inertia / damping;
}

double decay_time_constant_from_attenuation(double ratio, double period) {
  const Validator check("ringing");
  check.in_range("attenuation", ratio, above(0.0), below(1.0));
  check.positive("period", period);
  return -period / std::log(ratio);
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
