// Recognizer parameters <-> the `recognizer:` map of calibration YAML files.
#include "dteach/core/number.hpp"
#include "dteach/recognizer/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <optional>
#include <fstream>
#include <sstream>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::recognizer {

namespace {

std::string shortest(double v) {
  return format_shortest(v);
}

}  // namespace

Params parse_params(const std::string& text, const std::string& origin) {
  const YAML::Node root = yaml::parse(text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'recognizer:' map");
  const std::optional<YAML::Node> rec = yaml::find(root, "recognizer", origin, "");
  if (!rec) yaml::fail(origin, root, "", "expected a top-level 'recognizer:' map");
  if (!rec->IsMap()) yaml::fail(origin, *rec, "recognizer", "must be a map of parameters");
  Params p;
  for (const auto& [key, v] : yaml::entries(*rec, origin, "recognizer")) {
    const std::string path = "recognizer." + key;
    if (key == "c1") {
      const std::vector<YAML::Node> items =
          yaml::items(v, origin, path, "a list of per-joint thresholds [Nm]");
      if (items.empty()) yaml::fail(origin, v, path, "expected a list of per-joint thresholds [Nm]");
      p.c1.clear();
      for (size_t i = 0; i < items.size(); ++i) {
        p.c1.push_back(yaml::number(items[i], origin, "recognizer.c1[" + std::to_string(i + 1) + "]"));
      }
    } else if (key == "a" || key == "t1" || key == "t2" || key == "s" || key == "e_v" ||
               key == "e_f" || key == "dip") {
      set_param(p, key, shortest(yaml::number(v, origin, path)));
    } else {
      yaml::fail(origin, v, path, "unknown parameter (expected c1, a, t1, t2, s, e_v, e_f, dip)");
    }
  }
  try {
    p.validate();
  } catch (const ConfigError& e) {
    throw InputError(origin + ": " + e.what());
  }
  return p;
}

Params load_params(const std::filesystem::path& file) {
  return parse_params(read_text_file(file, "calibration file"), "file '" + file.string() + "'");
}

std::string to_yaml(const Params& p, const std::string& comment) {
  std::ostringstream o;
  if (!comment.empty()) {
    std::istringstream lines(comment);
    for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  }
  o << "recognizer:\n";
  o << "  c1: [";
  for (size_t i = 0; i < p.c1.size(); ++i) o << (i ? ", " : "") << shortest(p.c1[i]);
  o << "]  # first-peak threshold per joint [Nm]\n";
  o << "  a: " << shortest(p.a) << "  # second-peak scale, c2 = a * p1 [-]\n";
  o << "  t1: " << shortest(p.t1) << "  # earliest tap interval [s]\n";
  o << "  t2: " << shortest(p.t2) << "  # latest tap interval [s]\n";
  o << "  s: " << shortest(p.s) << "  # zero-speed / zero-force window [s]\n";
  o << "  e_v: " << shortest(p.e_v) << "  # zero-speed threshold, integral of |dq| over s [deg]\n";
  o << "  e_f: " << shortest(p.e_f)
    << "  # zero-force threshold, integral of |tau_ext| over s [Nm s]\n";
  o << "  dip: " << shortest(p.dip) << "  # |f_k| must fall below dip * c1_k between taps [-]\n";
  return o.str();
}

std::vector<std::string> advisories(const Params& params) {
  std::vector<std::string> out;
  if (params.a >= 1.0) {
    out.push_back("recognizer a = " + format_shortest(params.a) +
                  " >= 1: c2 = a p1 is at least the first peak, so only a double tap whose second "
                  "tap is as hard as the first or harder is recognized (Table 2 has a = 0.99)");
  }
  return out;
}

}  // namespace dteach::recognizer
