// Recognizer parameters <-> the `recognizer:` map of calibration YAML files.
#include "dteach/core/number.hpp"
#include "dteach/recognizer/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <fstream>
#include <sstream>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"

namespace dteach::recognizer {

namespace {

std::string shortest(double v) {
  return format_shortest(v);
}

// yaml-cpp's as<double>() goes through iostreams; from_chars is exact and locale-free.
double scalar(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar()) throw InputError(origin + ": recognizer." + key + ": expected a number");
  const std::string& s = n.Scalar();
  double v = 0.0;
  auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    throw InputError(origin + ": recognizer." + key + ": '" + s + "' is not a number");
  }
  return v;
}

}  // namespace

Params parse_params(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(origin + ": not valid YAML (line " + std::to_string(e.mark.line + 1) +
                     "): " + e.msg);
  }
  if (!root.IsMap() || !root["recognizer"]) {
    throw InputError(origin + ": expected a top-level 'recognizer:' map");
  }
  const YAML::Node rec = root["recognizer"];
  if (!rec.IsMap()) throw InputError(origin + ": 'recognizer' must be a map of parameters");
  Params p;
  for (const auto& kv : rec) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (key == "c1") {
      if (!v.IsSequence() || v.size() == 0) {
        throw InputError(origin + ": recognizer.c1: expected a list of per-joint thresholds [Nm]");
      }
      p.c1.clear();
      for (size_t i = 0; i < v.size(); ++i) {
        p.c1.push_back(scalar(v[i], origin, "c1[" + std::to_string(i + 1) + "]"));
      }
    } else if (key == "a" || key == "t1" || key == "t2" || key == "s" || key == "e_v" ||
               key == "e_f" || key == "dip") {
      set_param(p, key, shortest(scalar(v, origin, key)));
    } else {
      throw InputError(origin + ": recognizer." + key +
                       ": unknown parameter (expected c1, a, t1, t2, s, e_v, e_f, dip)");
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

}  // namespace dteach::recognizer
