// Controller gains <-> the `controller:` map of calibration YAML files.
#include "dteach/controller/params_io.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <fstream>
#include <sstream>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "number.hpp"

namespace dteach::controller {

namespace {

using detail::shortest;

// yaml-cpp's as<double>() goes through iostreams; from_chars is exact and locale-free.
double scalar(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar()) throw InputError(origin + ": controller." + key + ": expected a number");
  const std::string& s = n.Scalar();
  double v = 0.0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    throw InputError(origin + ": controller." + key + ": '" + s + "' is not a number");
  }
  return v;
}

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
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(origin + ": not valid YAML (line " + std::to_string(e.mark.line + 1) +
                     "): " + e.msg);
  }
  if (!root.IsMap() || !root["controller"]) {
    throw InputError(origin + ": expected a top-level 'controller:' map");
  }
  const YAML::Node sec = root["controller"];
  if (!sec.IsMap()) throw InputError(origin + ": 'controller' must be a map of parameters");
  Params p;
  std::array<bool, kVectorFields.size()> seen{};
  for (const auto& kv : sec) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (key == "estop_speed") {
      p.estop_speed = scalar(v, origin, key);
      continue;
    }
    if (key == "estop_band") {
      p.estop_band = scalar(v, origin, key);
      continue;
    }
    bool known = false;
    for (size_t f = 0; f < kVectorFields.size(); ++f) {
      if (key != kVectorFields[f].key) continue;
      known = true;
      seen[f] = true;
      if (!v.IsSequence() || v.size() == 0) {
        throw InputError(origin + ": controller." + key +
                         ": expected a list of per-joint values [" + kVectorFields[f].unit + "]");
      }
      JointVector& out = p.*(kVectorFields[f].member);
      out.resize(static_cast<Eigen::Index>(v.size()));
      for (size_t i = 0; i < v.size(); ++i) {
        out[static_cast<Eigen::Index>(i)] =
            scalar(v[i], origin, key + "[" + std::to_string(i + 1) + "]");
      }
    }
    if (!known) {
      throw InputError(origin + ": controller." + key + ": unknown parameter (expected " +
                       expected_keys() + ")");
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
