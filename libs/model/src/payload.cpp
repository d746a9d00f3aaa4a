// Payload on the flange: validation, the shipped presets, payload files and the merge of a
// payload into the last link's inertia (RecursiveDynamics applies it).
#include <array>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/model/model.hpp"
#include "inertia_check.hpp"
#include "inertia_keys.hpp"
#include "payload_yaml.hpp"

namespace dteach::model {

namespace {

constexpr std::array<std::string_view, 4> kPayloadKeys{"name", "mass", "com", "inertia"};
constexpr std::array<std::string_view, 2> kPayloadRequired{"mass", "com"};
using detail::InertiaEntry;
using detail::kInertia;
using detail::kInertiaKeys;

/// The Franka Hand, as franka_description (frankaemika/franka_ros,
/// franka_description/robots/common/inertial.yaml, entry `hand`) gives it in the panda_hand
/// frame: 0.73 kg, CoM (-0.01, 0, 0.03) m, inertia diag(0.001, 0.0025, 0.0017) kg m^2 about the
/// CoM. The same package mounts panda_hand on panda_link8 (the flange) with rpy (0, 0, -pi/4), so
/// in the flange frame: CoM = Rz(-pi/4) (-0.01, 0, 0.03) = (-0.01/sqrt2, 0.01/sqrt2, 0.03) and
/// I = Rz I_hand Rz^T: ixx = iyy = (0.001 + 0.0025) / 2, ixy = -(1/2)(0.001 - 0.0025) = 0.00075.
/// calibration/payloads/franka-hand.yaml holds the same numbers (tests/model/payload_test.cpp).
Payload franka_hand() {
  Payload p;
  p.name = "franka-hand";
  p.mass = 0.73;
  p.com = Eigen::Vector3d(-0.007071067811865475, 0.007071067811865475, 0.03);
  p.inertia << 0.00175, 0.00075, 0.0, 0.00075, 0.00175, 0.0, 0.0, 0.0, 0.0017;
  return p;
}

/// The Validator owner of payload messages ("payload 'name'"), shared by validate() and the file
/// reader that locates its refusals.
std::string owner_of(const Payload& p) {
  return "payload" + (p.name.empty() ? std::string() : " '" + display_value(p.name) + "'");
}

std::string vec_text(const Eigen::Vector3d& v) {
  return "(" + format_shortest(v(0)) + ", " + format_shortest(v(1)) + ", " + format_shortest(v(2)) +
         ")";
}

}  // namespace

void Payload::validate() const {
  const Validator v(owner_of(*this));
  if (!Validator::within(mass, at_least(0.0), unbounded())) {
    v.fail("mass", mass, Validator::rule(at_least(0.0), unbounded()) + " [kg]");
  }
  static constexpr const char* kCom[] = {"com[1]", "com[2]", "com[3]"};
  for (int k = 0; k < 3; ++k) {
    if (!Validator::within(com(k), unbounded(), unbounded())) {
      v.fail(kCom[k], com(k), Validator::rule(unbounded(), unbounded()) + " [m]");
    }
  }
  detail::check_inertia(v, inertia, "inertia.");
}

std::string Payload::describe() const {
  std::string s = (name.empty() ? std::string("payload") : name) + ": " + format_shortest(mass) +
                  " kg, CoM " + vec_text(com) + " m in the flange frame";
  if (!inertia.isZero(0.0)) {
    s += ", inertia (ixx, iyy, izz) " + vec_text(inertia.diagonal()) + " kg m^2";
  }
  return s;
}

std::optional<Payload> payload_preset(std::string_view name) {
  if (name == "franka-hand") return franka_hand();
  return std::nullopt;
}

std::vector<std::string> payload_presets() { return {"franka-hand"}; }

namespace detail {

Payload parse_payload_map(const std::string& origin, const YAML::Node& n, const std::string& path) {
  yaml::only_keys(n, origin, path, kPayloadKeys);
  Payload p;
  for (const auto& [k, v] : yaml::entries(n, origin, path)) {
    const std::string kk = path + "." + k;
    if (k == "name") {
      p.name = yaml::scalar(v, origin, kk, "a string");
    } else if (k == "mass") {
      p.mass = yaml::number(v, origin, kk);
    } else if (k == "com") {
      const std::vector<double> c = yaml::numbers(v, origin, kk, "[x, y, z] [m]");
      if (c.size() != 3) {
        yaml::fail(origin, v, kk,
                   "expected [x, y, z] [m], found " + std::to_string(c.size()) + " numbers");
      }
      p.com = Eigen::Vector3d(c[0], c[1], c[2]);
    } else if (k == "inertia") {
      yaml::only_keys(v, origin, kk, kInertiaKeys);
      for (const auto& [e, ev] : yaml::entries(v, origin, kk)) {
        for (const InertiaEntry& f : kInertia) {
          if (f.key == e) {
            p.inertia(f.row, f.col) = p.inertia(f.col, f.row) = yaml::number(ev, origin, kk + "." + e);
          }
        }
      }
      // All six or none: a forgotten product of inertia must not silently become 0.
      for (std::string_view key : kInertiaKeys) {
        if (!yaml::find(v, std::string(key), origin, kk)) {
          yaml::fail(origin, v, kk, "missing '" + std::string(key) + "' (give all six or omit inertia)");
        }
      }
    }
  }
  for (std::string_view key : kPayloadRequired) {
    if (!yaml::find(n, std::string(key), origin, path)) {
      yaml::fail(origin, n, path, "missing '" + std::string(key) + "'");
    }
  }
  validate_at(p, origin, n);
  return p;
}

void validate_at(const Payload& p, const std::string& origin, const YAML::Node& n) {
  try {
    p.validate();
  } catch (const ConfigError& e) {
    // Validator's "payload['name'] <field> = ...": the field's node when it was given (com[k] at
    // its element, inertia.<key> at its entry, "inertia principal moments" at the inertia map).
    std::vector<std::pair<std::string, YAML::Node>> at;
    for (const auto& [k, v] : yaml::entries(n, origin, "")) {
      if (k == "mass") at.emplace_back("mass", v);
      if (k == "com" && v.IsSequence()) {
        for (std::size_t i = 0; i < v.size(); ++i) {
          at.emplace_back("com[" + std::to_string(i + 1) + "]", v[i]);
        }
      }
      if (k == "inertia" && v.IsMap()) {
        at.emplace_back("inertia", v);
        for (const auto& [ek, ev] : yaml::entries(v, origin, "")) at.emplace_back("inertia." + ek, ev);
      }
    }
    yaml::fail_at_field(origin, e.what(), owner_of(p) + " ", at, n);
  }
}

void write_payload_map(std::ostream& o, const Payload& p, const std::string& indent) {
  if (!p.name.empty()) o << indent << "name: " << yaml::quoted(p.name) << "\n";
  o << indent << "mass: " << format_shortest(p.mass) << "  # [kg]\n";
  o << indent << "com: [" << format_shortest(p.com(0)) << ", " << format_shortest(p.com(1)) << ", "
    << format_shortest(p.com(2)) << "]  # centre of mass, flange frame [m]\n";
  o << indent << "inertia: {";
  for (const InertiaEntry& e : kInertia) {
    o << (e.key == kInertia[0].key ? "" : ", ") << e.key << ": "
      << format_shortest(p.inertia(e.row, e.col));
  }
  o << "}  # about the CoM, flange axes [kg m^2]\n";
}

}  // namespace detail

Payload parse_payload(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = yaml::parse(yaml_text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'payload:' map");
  const std::optional<YAML::Node> n = yaml::find(root, "payload", origin, "");
  if (!n) yaml::fail(origin, root, "", "expected a top-level 'payload:' map");
  return detail::parse_payload_map(origin, *n, "payload");
}

Payload load_payload(const std::filesystem::path& file) {
  return parse_payload(read_text_file(file, "payload file"), "file '" + file.string() + "'");
}

std::string to_yaml(const Payload& p) {
  std::ostringstream o;
  o << "payload:  # rigidly attached to the flange (libfranka m_load, F_x_Cload, I_load)\n";
  detail::write_payload_map(o, p, "  ");
  return o.str();
}

LinkInertial with_payload(const LinkInertial& link, const Payload& p,
                          const Eigen::Isometry3d& flange) {
  // Both bodies about the link frame's origin, then summed: h = m c, I_o = I_c + m ([c]^T [c]).
  const auto about_origin = [](double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& ic) {
    return Eigen::Matrix3d(ic + m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose()));
  };
  const Eigen::Matrix3d r = flange.linear();
  const Eigen::Vector3d c2 = flange * p.com;
  const Eigen::Matrix3d i2 = r * p.inertia * r.transpose();
  LinkInertial out = link;
  out.mass = link.mass + p.mass;
  const Eigen::Vector3d h = link.mass * link.com + p.mass * c2;
  out.com = out.mass > 0.0 ? Eigen::Vector3d(h / out.mass) : Eigen::Vector3d::Zero();
  const Eigen::Matrix3d io =
      about_origin(link.mass, link.com, link.inertia) + about_origin(p.mass, c2, i2);
  out.inertia = io - (about_origin(out.mass, out.com, Eigen::Matrix3d::Zero()));
  out.inertia = 0.5 * (out.inertia + out.inertia.transpose()).eval();
  return out;
}

}  // namespace dteach::model
