// Controller gains <-> the `controller:` map of calibration YAML files.
#include "dteach/controller/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::controller {

namespace {

struct VectorField {
  const char* key;
  JointVector Params::*member;
  const char* unit;
  const char* what;
};

// The single list of per-joint fields, shared by the reader and the writer.
constexpr std::array<VectorField, 6> kVectorFields{{
    {"kp_position", &Params::kp_position, "Nm/rad", "outer-loop stiffness, position mode"},
    {"kp_compliant", &Params::kp_compliant, "Nm/rad", "outer-loop stiffness, compliant mode"},
    {"kd", &Params::kd, "Nm s/rad", "outer-loop damping"},
    {"k_torque", &Params::k_torque, "-", "inner torque-loop gain"},
    {"k_velocity", &Params::k_velocity, "Nm s/rad", "inner-loop motor-velocity feedback"},
    {"tau_max", &Params::tau_max, "Nm", "motor torque limit"},
}};

// Every key of the `controller:` map: the per-joint lists, then the scalars.
constexpr auto kKeys = [] {
  std::array<std::string_view, kVectorFields.size() + 2> keys{};
  for (size_t f = 0; f < kVectorFields.size(); ++f) keys[f] = kVectorFields[f].key;
  keys[kVectorFields.size()] = "estop_speed";
  keys[kVectorFields.size() + 1] = "estop_band";
  return keys;
}();

}  // namespace

Params parse_params(const std::string& text, const std::string& origin) {
  const YAML::Node root = yaml::parse(text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'controller:' map");
  const std::optional<YAML::Node> sec = yaml::find(root, "controller", origin, "");
  if (!sec) yaml::fail(origin, root, "", "expected a top-level 'controller:' map");
  if (!sec->IsMap()) yaml::fail(origin, *sec, "controller", "must be a map of parameters");
  yaml::only_keys(*sec, origin, "controller", kKeys);
  Params p;
  std::array<bool, kVectorFields.size()> seen{};
  for (const auto& [key, v] : yaml::entries(*sec, origin, "controller")) {
    const std::string path = "controller." + key;
    if (key == "estop_speed") {
      p.estop_speed = yaml::number(v, origin, path);
      continue;
    }
    if (key == "estop_band") {
      p.estop_band = yaml::number(v, origin, path);
      continue;
    }
    for (size_t f = 0; f < kVectorFields.size(); ++f) {
      if (key != kVectorFields[f].key) continue;
      seen[f] = true;
      const std::vector<double> values =
          yaml::numbers(v, origin, path,
                        std::string("a list of per-joint values [") + kVectorFields[f].unit + "]");
      p.*(kVectorFields[f].member) =
          Eigen::Map<const JointVector>(values.data(), static_cast<Eigen::Index>(values.size()));
    }
  }
  for (size_t f = 0; f < kVectorFields.size(); ++f) {
    if (!seen[f]) {
      throw InputError(origin + ": controller." + kVectorFields[f].key +
                       ": missing (a list of per-joint values [" + kVectorFields[f].unit + "])");
    }
  }
  try {
    p.validate(static_cast<int>(p.kp_position.size()));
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
  o << "controller:\n";
  for (const auto& f : kVectorFields) {
    const JointVector& v = p.*(f.member);
    o << "  " << f.key << ": [";
    for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? ", " : "") << format_shortest(v[i]);
    o << "]  # " << f.what << " [" << f.unit << "]\n";
  }
  o << "  estop_speed: " << format_shortest(p.estop_speed)
    << "  # e-stop hands over to compliant below this ||dq|| [rad/s]\n";
  o << "  estop_band: " << format_shortest(p.estop_band)
    << "  # e-stop smooth-sign half-width [rad/s]\n";
  return o.str();
}

Params panda_params() {
  return parse_params(panda_params_yaml(), "calibration/panda-controller.yaml (built in)");
}

}  // namespace dteach::controller
