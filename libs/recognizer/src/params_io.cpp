// Recognizer parameters <-> the `recognizer:` map of calibration YAML files.
#include "dteach/recognizer/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "params_fields.hpp"
#include "params_map.hpp"

namespace dteach::recognizer {

namespace detail {

void apply_params(const YAML::Node& node, const std::string& origin, const std::string& path,
                  Params& p) {
  for (const auto& [key, v] : yaml::entries(node, origin, path)) {
    if (key == kStateSections[0] || key == kStateSections[1]) continue;
    const std::string at = path + "." + key;
    if (key == "c1") {
      p.c1 = yaml::numbers(v, origin, at, "a list of per-joint thresholds [Nm]");
    } else if (key == "c2_mode") {
      const std::string name = yaml::scalar(v, origin, at, "constant or decay");
      const std::optional<C2Mode> mode = parse_c2_mode(name);
      if (!mode) {
        yaml::fail(origin, v, at,
                   "'" + display_value(name) + "' is not a mode (expected constant or decay)");
      }
      p.c2_mode = *mode;
    } else {
      *scalar_field(p, key) = yaml::number(v, origin, at);
    }
  }
}

}  // namespace detail

Params parse_params(const std::string& text, const std::string& origin) {
  const YAML::Node root = yaml::parse(text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'recognizer:' map");
  const std::optional<YAML::Node> rec = yaml::find(root, "recognizer", origin, "");
  if (!rec) yaml::fail(origin, root, "", "expected a top-level 'recognizer:' map");
  if (!rec->IsMap()) yaml::fail(origin, *rec, "recognizer", "must be a map of parameters");
  // The per-state sections are read by param_sets.cpp; here they are only allowed.
  std::vector<std::string_view> known(detail::kKeys.begin(), detail::kKeys.end());
  known.insert(known.end(), detail::kStateSections.begin(), detail::kStateSections.end());
  yaml::only_keys(*rec, origin, "recognizer", known);
  Params p;
  detail::apply_params(*rec, origin, "recognizer", p);
  try {
    p.validate();
  } catch (const ConfigError& e) {
    // Validator's "recognizer parameter <field>[...] = ...": the field's line when it was given.
    yaml::fail_at_field(origin, e.what(), "recognizer parameter ",
                        yaml::entries(*rec, origin, "recognizer"), *rec);
  }
  return p;
}

Params load_params(const std::filesystem::path& file) {
  return parse_params(read_text_file(file, "calibration file"), "file '" + file.string() + "'");
}

bool detail::uses_decay_keys(const Params& p) {
  const Params defaults;
  return p.c2_mode != C2Mode::constant || p.a_min != defaults.a_min || p.tau_r != defaults.tau_r;
}

std::string to_yaml(const Params& p, const std::string& comment) {
  return detail::params_yaml(p, comment, detail::uses_decay_keys(p));
}

std::string detail::params_yaml(const Params& p, const std::string& comment, bool decay_keys) {
  std::ostringstream o;
  if (!comment.empty()) {
    std::istringstream lines(comment);
    for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  }
  o << "recognizer:\n";
  o << "  c1: [";
  for (size_t i = 0; i < p.c1.size(); ++i) o << (i ? ", " : "") << format_shortest(p.c1[i]);
  o << "]  # first-peak threshold per joint [Nm]\n";
  o << "  a: " << format_shortest(p.a) << "  # second-peak scale, c2 = a * p1 [-]\n";
  o << "  t1: " << format_shortest(p.t1) << "  # earliest tap interval [s]\n";
  o << "  t2: " << format_shortest(p.t2) << "  # latest tap interval [s]\n";
  o << "  s: " << format_shortest(p.s) << "  # zero-speed / zero-force window [s]\n";
  o << "  e_v: " << format_shortest(p.e_v)
    << "  # zero-speed threshold, integral of |dq| over s [deg]\n";
  o << "  e_f: " << format_shortest(p.e_f)
    << "  # zero-force threshold, integral of |tau_ext| over s [Nm s]\n";
  o << "  dip: " << format_shortest(p.dip)
    << "  # |f_k| must fall below dip * c1_k between taps [-]\n";
  // Beyond the paper (docs/recognizer.md): written only when used, so that a constant-mode file
  // is the paper's keys alone, as before.
  if (decay_keys) {
    o << "  c2_mode: " << to_string(p.c2_mode)
      << "  # second threshold: constant (c2 = a p1, the paper's) or decay\n";
    o << "  a_min: " << format_shortest(p.a_min)
      << "  # decay: c2 = p1 max(a_min, a exp(-t_v / tau_r)) [-]\n";
    o << "  tau_r: " << format_shortest(p.tau_r) << "  # decay: ringing time constant [s]\n";
  }
  return o.str();
}

std::vector<std::string> advisories(const Params& params) {
  std::vector<std::string> out;
  if (params.c2_mode == C2Mode::decay) {
    // a >= 1 is fine here: the scale decays from a; only a floor at or over 1 is the same trap.
    if (params.a_min >= 1.0) {
      out.push_back("recognizer a_min = " + format_shortest(params.a_min) +
                    " >= 1 (c2_mode decay): c2 never falls below the first peak, so only a second "
                    "tap as hard as the first or harder is recognized");
    }
  } else if (params.a >= 1.0) {
    out.push_back("recognizer a = " + format_shortest(params.a) +
                  " >= 1: c2 = a p1 is at least the first peak, so only a double tap whose second "
                  "tap is as hard as the first or harder is recognized (Table 2 has a = 0.99)");
  }
  return out;
}

}  // namespace dteach::recognizer
