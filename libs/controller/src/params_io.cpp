// Controller gains <-> the `controller:` map of calibration YAML files.
#include "dteach/controller/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <optional>
#include <fstream>
#include <sstream>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "number.hpp"

namespace dteach::controller {

namespace {

using detail::shortest;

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

std::string expected_keys() {
  std::string s;
  for (const auto& f : kVectorFields) s += std::string(f.key) + ", ";
  return s + "estop_speed, estop_band";
}

}  // namespace

Params parse_params(const std::string& text, const std::string& origin) {
  const YAML::Node root = yaml::parse(text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'controller:' map");
  const std::optional<YAML::Node> sec = yaml::find(root, "controller", origin, "");
  if (!sec) yaml::fail(origin, root, "", "expected a top-level 'controller:' map");
  if (!sec->IsMap()) yaml::fail(origin, *sec, "controller", "must be a map of parameters");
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
    bool known = false;
    for (size_t f = 0; f < kVectorFields.size(); ++f) {
      if (key != kVectorFields[f].key) continue;
      known = true;
      seen[f] = true;
      const std::string expected =
          std::string("a list of per-joint values [") + kVectorFields[f].unit + "]";
      const std::vector<YAML::Node> items = yaml::items(v, origin, path, expected);
      if (items.empty()) yaml::fail(origin, v, path, "expected " + expected);
      JointVector& out = p.*(kVectorFields[f].member);
      out.resize(static_cast<Eigen::Index>(items.size()));
      for (size_t i = 0; i < items.size(); ++i) {
        out[static_cast<Eigen::Index>(i)] =
            yaml::number(items[i], origin, path + "[" + std::to_string(i + 1) + "]");
      }
    }
    if (!known) {
      yaml::fail(origin, v, path, "unknown parameter (expected " + expected_keys() + ")");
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
    for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? ", " : "") << shortest(v[i]);
    o << "]  # " << f.what << " [" << f.unit << "]\n";
  }
  o << "  estop_speed: " << shortest(p.estop_speed)
    << "  # e-stop hands over to compliant below this ||dq|| [rad/s]\n";
  o << "  estop_band: " << shortest(p.estop_band) << "  # e-stop smooth-sign half-width [rad/s]\n";
  return o.str();
}

Params panda_params() {
  return parse_params(panda_params_yaml(), "calibration/panda-controller.yaml (built in)");
}

}  // namespace dteach::controller
