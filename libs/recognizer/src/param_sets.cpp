// Per-state recognizer parameter sets <-> `recognizer.locked:` / `recognizer.force_free:`.
#include "dteach/recognizer/param_sets.hpp"

#include <yaml-cpp/yaml.h>

#include <optional>
#include <sstream>
#include <string_view>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "params_fields.hpp"
#include "params_map.hpp"

namespace dteach::recognizer {

void ParamSets::validate() const {
  locked.validate();
  force_free.validate();
  if (locked.c1.size() != force_free.c1.size()) {
    throw ConfigError("recognizer force_free c1 = " + std::to_string(force_free.c1.size()) +
                      " joints: must have as many joints as the locked set's c1 (" +
                      std::to_string(locked.c1.size()) + ")");
  }
}

ParamSets parse_param_sets(const std::string& text, const std::string& origin) {
  // The base map, its keys and values: exactly what every other reader of the file sees.
  const Params base = parse_params(text, origin);
  ParamSets sets = same_sets(base);
  const YAML::Node root = yaml::parse(text, origin);
  const YAML::Node rec = *yaml::find(root, "recognizer", origin, "");
  for (std::string_view name : detail::kStateSections) {
    const std::string key(name);
    const std::string path = "recognizer." + key;
    const std::optional<YAML::Node> section = yaml::find(rec, key, origin, "recognizer");
    if (!section) continue;
    if (!section->IsMap()) {
      yaml::fail(origin, *section, path,
                 "must be a map of parameters overriding the base 'recognizer:' map for that "
                 "state (e.g. {a: 0.8})");
    }
    yaml::only_keys(*section, origin, path, detail::kKeys);
    Params& p = key == "locked" ? sets.locked : sets.force_free;
    detail::apply_params(*section, origin, path, p);
    try {
      p.validate();
      if (p.c1.size() != base.c1.size()) {
        throw ConfigError(path + ".c1 has " + std::to_string(p.c1.size()) +
                          " joints: must have as many as recognizer.c1 (" +
                          std::to_string(base.c1.size()) + ")");
      }
    } catch (const ConfigError& e) {
      throw InputError(yaml::where(origin, *section) + ": " + path + ": " + e.what());
    }
  }
  return sets;
}

ParamSets load_param_sets(const std::filesystem::path& file) {
  return parse_param_sets(read_text_file(file, "calibration file"), "file '" + file.string() + "'");
}

std::string to_yaml(const ParamSets& sets, const std::string& comment) {
  std::string out = to_yaml(sets.locked, comment);
  if (!sets.per_state()) return out;
  // The force-free set in full, from the one writer of a set (every field it writes, with its
  // comment), indented one level under `recognizer:`. Its decay keys are written whenever either
  // set uses them: left out, the section would inherit the locked set's from the base map.
  const std::string body = detail::params_yaml(
      sets.force_free, "",
      detail::uses_decay_keys(sets.force_free) || detail::uses_decay_keys(sets.locked));
  out += "  force_free:  # the set used in force-free teaching (the base map: every other state)\n";
  std::istringstream lines(body.substr(body.find("recognizer:\n") + 12));
  for (std::string line; std::getline(lines, line);) out += "  " + line + "\n";
  return out;
}

}  // namespace dteach::recognizer
