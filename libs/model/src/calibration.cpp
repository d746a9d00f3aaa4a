// Joint calibration: validation, friction, and the `model:` section of calibration YAML files.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <tuple>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/types.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/model/model.hpp"
#include "inertia_check.hpp"
#include "inertia_keys.hpp"
#include "payload_yaml.hpp"

namespace dteach::model {

namespace {

/// One check with its unit in the rule ("must be a finite number > 0 [Nm/rad]"): the calibration
/// documents every quantity's unit, and the rule text is Validator's own.
void check(const Validator& v, const char* field, double x, Bound lo, Bound hi,
           const std::string& unit) {
  if (!Validator::within(x, lo, hi)) v.fail(field, x, Validator::rule(lo, hi) + " " + unit);
}
void positive(const Validator& v, const char* field, double x, const std::string& unit) {
  check(v, field, x, above(0.0), unbounded(), unit);
}
void non_negative(const Validator& v, const char* field, double x, const std::string& unit) {
  check(v, field, x, at_least(0.0), unbounded(), unit);
}
void finite(const Validator& v, const char* field, double x, const std::string& unit) {
  check(v, field, x, unbounded(), unbounded(), unit);
}

/// "calibration joint 2 'b'": the owner of that joint's messages (joints are numbered from 1).
Validator item(const char* what, std::size_t i, const std::string& name) {
  return Validator("calibration " + std::string(what) + " " + std::to_string(i + 1) + " '" +
                   display_value(name) + "'");
}

}  // namespace

void Calibration::validate() const {
  const Validator cal("calibration");
  if (joints.empty()) cal.fail("joints", "none given (model.joints is empty)");
  if (joints.size() > static_cast<std::size_t>(kMaxJoints)) {
    // Per-sample state elsewhere has fixed capacity kMaxJoints (dteach/core/types.hpp).
    cal.fail("joints", std::to_string(joints.size()) + " given, at most " +
                           std::to_string(kMaxJoints) + " supported");
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointCalibration& j = joints[i];
    const Validator numbered("calibration joint " + std::to_string(i + 1));
    if (j.name.empty()) numbered.fail("name", "''", "must not be empty");
    if (!names.insert(j.name).second) {
      numbered.fail("name", "'" + display_value(j.name) + "'",
                    "is used by an earlier joint (names must be unique)");
    }
    const Validator v = item("joint", i, j.name);
    positive(v, "motor_inertia", j.motor_inertia, "[kg m^2]");
    positive(v, "stiffness", j.stiffness, "[Nm/rad]");
    non_negative(v, "damping", j.damping, "[Nm s/rad]");
    // Friction must dissipate energy: every coefficient that scales with |v| is >= 0.
    non_negative(v, "friction.coulomb", j.coulomb, "[Nm]");
    non_negative(v, "friction.viscous", j.viscous, "[Nm s/rad]");
    finite(v, "friction.offset", j.offset, "[Nm]");
    non_negative(v, "friction.stribeck_torque", j.stribeck_torque, "[Nm]");
    if (j.stribeck_torque != 0.0) {
      positive(v, "friction.stribeck_velocity", j.stribeck_velocity,
               "[rad/s] (when stribeck_torque != 0)");
    } else {
      finite(v, "friction.stribeck_velocity", j.stribeck_velocity, "[rad/s]");
    }
    non_negative(v, "friction.phi1", j.phi1, "[Nm]");
    finite(v, "friction.phi2", j.phi2, "[s/rad]");
    finite(v, "friction.phi3", j.phi3, "[rad/s]");
    if (j.phi1 != 0.0) {
      positive(v, "friction.phi2", j.phi2, "[s/rad] (when phi1 != 0)");
      // The sigmoid replaces the Coulomb/viscous/Stribeck model; refusing both at once avoids
      // silently ignoring numbers the user wrote.
      if (j.coulomb != 0.0) v.fail("friction.coulomb", j.coulomb, "must be 0 when phi1 != 0");
      if (j.viscous != 0.0) v.fail("friction.viscous", j.viscous, "must be 0 when phi1 != 0");
      if (j.stribeck_torque != 0.0) {
        v.fail("friction.stribeck_torque", j.stribeck_torque, "must be 0 when phi1 != 0");
      }
    }
    // A share outside [0, 1] would put negative friction (energy gain) on one side.
    check(v, "friction.link_share", j.friction_link_share, at_least(0.0), at_most(1.0), "[-]");
    finite(v, "limits.q_min", j.q_min, "[rad]");
    finite(v, "limits.q_max", j.q_max, "[rad]");
    if (!(j.q_min < j.q_max)) {
      v.fail("limits.q_min", j.q_min, "must be < q_max = " + format_shortest(j.q_max));
    }
    positive(v, "limits.dq_max", j.dq_max, "[rad/s]");
    positive(v, "limits.tau_max", j.tau_max, "[Nm]");
    non_negative(v, "torque_noise", j.torque_noise, "[Nm]");
  }
  std::set<std::string> link_names;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const LinkInertial& l = links[i];
    const Validator numbered("calibration link " + std::to_string(i + 1));
    if (l.name.empty()) numbered.fail("name", "''", "must not be empty");
    if (!link_names.insert(l.name).second) {
      numbered.fail("name", "'" + display_value(l.name) + "'",
                    "is used by an earlier link (each link at most once)");
    }
    const Validator v = item("link", i, l.name);
    positive(v, "mass", l.mass, "[kg]");
    static constexpr const char* kCom[] = {"com[1]", "com[2]", "com[3]"};
    for (int k = 0; k < 3; ++k) finite(v, kCom[k], l.com(k), "[m]");
    detail::check_inertia(v, l.inertia, "inertia.");
  }
  if (payload) payload->validate();
}

double friction(const JointCalibration& j, double v) noexcept {
  if (j.phi1 != 0.0) {
    // Gaz et al. 2019, eq. of Table IX; the second term makes tau_f(0) = 0.
    return j.phi1 / (1.0 + std::exp(-j.phi2 * (v + j.phi3))) -
           j.phi1 / (1.0 + std::exp(-j.phi2 * j.phi3)) + j.offset;
  }
  const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
  double stribeck = 0.0;
  if (j.stribeck_torque != 0.0) {
    const double r = v / j.stribeck_velocity;
    stribeck = j.stribeck_torque * std::exp(-r * r);
  }
  return (j.coulomb + stribeck) * sign + j.viscous * v + j.offset;
}

double link_friction(const JointCalibration& j, double dq) noexcept {
  return j.friction_link_share == 0.0 ? 0.0 : j.friction_link_share * friction(j, dq);
}

double motor_friction(const JointCalibration& j, double dtheta) noexcept {
  const double share = 1.0 - j.friction_link_share;
  return share == 0.0 ? 0.0 : share * friction(j, dtheta);
}

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

// The keys of each map of the `model:` section, in the order messages list them.
constexpr std::array<std::string_view, 5> kModelKeys{"robot", "source", "joints", "links",
                                                     "payload"};
constexpr std::array<std::string_view, 7> kJointKeys{
    "name", "motor_inertia", "stiffness", "damping", "friction", "limits", "torque_noise"};
constexpr std::array<std::string_view, 4> kLinkKeys{"name", "mass", "com", "inertia"};

/// A number-valued key and the JointCalibration field it sets.
struct JointNumber {
  std::string_view key;
  double JointCalibration::*member;
};
constexpr std::array<JointNumber, 4> kJointNumbers{{
    {"motor_inertia", &JointCalibration::motor_inertia},
    {"stiffness", &JointCalibration::stiffness},
    {"damping", &JointCalibration::damping},
    {"torque_noise", &JointCalibration::torque_noise},
}};
constexpr std::array<JointNumber, 9> kFriction{{
    {"coulomb", &JointCalibration::coulomb},
    {"viscous", &JointCalibration::viscous},
    {"offset", &JointCalibration::offset},
    {"stribeck_torque", &JointCalibration::stribeck_torque},
    {"stribeck_velocity", &JointCalibration::stribeck_velocity},
    {"phi1", &JointCalibration::phi1},
    {"phi2", &JointCalibration::phi2},
    {"phi3", &JointCalibration::phi3},
    {"link_share", &JointCalibration::friction_link_share},
}};
constexpr std::array<JointNumber, 4> kLimits{{
    {"q_min", &JointCalibration::q_min},
    {"q_max", &JointCalibration::q_max},
    {"dq_max", &JointCalibration::dq_max},
    {"tau_max", &JointCalibration::tau_max},
}};
using detail::InertiaEntry;
using detail::kInertia;

template <class Table>
constexpr auto keys_of(const Table& table) {
  std::array<std::string_view, std::tuple_size_v<Table>> keys{};
  for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = table[i].key;
  return keys;
}

/// No silent defaults for physical parameters: a forgotten stiffness must not become 0.
void require(const std::string& origin, const YAML::Node& map, const std::string& path,
             std::span<const std::string_view> required) {
  for (std::string_view k : required) {
    if (!yaml::find(map, std::string(k), origin, path)) {
      yaml::fail(origin, map, path, "missing '" + std::string(k) + "'");
    }
  }
}

/// The field of `table` named `key` (nullptr when none is).
template <std::size_t N>
double JointCalibration::*field(const std::array<JointNumber, N>& table, std::string_view key) {
  for (const JointNumber& f : table) {
    if (f.key == key) return f.member;
  }
  return nullptr;
}

/// The map `map` of numbers into `j`, every key one of `table`.
template <std::size_t N>
void read_numbers(const std::string& origin, const YAML::Node& map, const std::string& path,
                  const std::array<JointNumber, N>& table, JointCalibration& j) {
  yaml::only_keys(map, origin, path, keys_of(table));
  for (const auto& [k, v] : yaml::entries(map, origin, path)) {
    j.*field(table, k) = yaml::number(v, origin, path + "." + k);
  }
}

JointCalibration parse_joint(const std::string& origin, const YAML::Node& n,
                             const std::string& key) {
  yaml::only_keys(n, origin, key, kJointKeys);
  JointCalibration j;
  for (const auto& [k, v] : yaml::entries(n, origin, key)) {
    const std::string kk = key + "." + k;
    if (k == "name") {
      j.name = yaml::scalar(v, origin, kk, "a string");
    } else if (k == "friction") {
      // Every friction term is optional: an absent one is 0 (no such friction), and
      // stribeck_velocity and link_share keep their defaults.
      read_numbers(origin, v, kk, kFriction, j);
    } else if (k == "limits") {
      read_numbers(origin, v, kk, kLimits, j);
      require(origin, v, kk, keys_of(kLimits));
    } else {
      j.*field(kJointNumbers, k) = yaml::number(v, origin, kk);
    }
  }
  require(origin, n, key, kJointKeys);
  return j;
}

LinkInertial parse_link(const std::string& origin, const YAML::Node& n, const std::string& key) {
  yaml::only_keys(n, origin, key, kLinkKeys);
  LinkInertial l;
  for (const auto& [k, v] : yaml::entries(n, origin, key)) {
    const std::string kk = key + "." + k;
    if (k == "name") {
      l.name = yaml::scalar(v, origin, kk, "a string");
    } else if (k == "mass") {
      l.mass = yaml::number(v, origin, kk);
    } else if (k == "com") {
      const std::vector<double> com = yaml::numbers(v, origin, kk, "[x, y, z] [m]");
      if (com.size() != 3) {
        yaml::fail(origin, v, kk,
                   "expected [x, y, z] [m], found " + std::to_string(com.size()) + " numbers");
      }
      l.com = Eigen::Vector3d(com[0], com[1], com[2]);
    } else if (k == "inertia") {
      yaml::only_keys(v, origin, kk, keys_of(kInertia));
      for (const auto& [e, ev] : yaml::entries(v, origin, kk)) {
        for (const InertiaEntry& f : kInertia) {
          if (f.key == e) {
            const double x = yaml::number(ev, origin, kk + "." + e);
            l.inertia(f.row, f.col) = l.inertia(f.col, f.row) = x;
          }
        }
      }
      require(origin, v, kk, keys_of(kInertia));
    }
  }
  require(origin, n, key, kLinkKeys);
  return l;
}

}  // namespace

Calibration parse_calibration(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = yaml::parse(yaml_text, origin);
  // Other top-level sections (recognizer:, ...) belong to other components and are ignored.
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'model:' map");
  const std::optional<YAML::Node> model = yaml::find(root, "model", origin, "");
  if (!model) yaml::fail(origin, root, "", "expected a top-level 'model:' map");
  yaml::only_keys(*model, origin, "model", kModelKeys);
  Calibration c;
  for (const auto& [k, v] : yaml::entries(*model, origin, "model")) {
    if (k == "robot") {
      c.robot = yaml::scalar(v, origin, "model.robot", "a string");
    } else if (k == "source") {
      c.source = yaml::scalar(v, origin, "model.source", "a string");
    } else if (k == "joints") {
      const std::vector<YAML::Node> joints =
          yaml::items(v, origin, "model.joints", "a list of joints");
      for (std::size_t i = 0; i < joints.size(); ++i) {
        c.joints.push_back(
            parse_joint(origin, joints[i], "model.joints[" + std::to_string(i + 1) + "]"));
      }
    } else if (k == "links") {
      const std::vector<YAML::Node> links =
          yaml::items(v, origin, "model.links", "a list of links");
      for (std::size_t i = 0; i < links.size(); ++i) {
        c.links.push_back(
            parse_link(origin, links[i], "model.links[" + std::to_string(i + 1) + "]"));
      }
    } else if (k == "payload") {
      c.payload = detail::parse_payload_map(origin, v, "model.payload");
    }
  }
  constexpr std::array<std::string_view, 2> kRequired{"robot", "joints"};
  require(origin, *model, "model", kRequired);
  try {
    c.validate();
  } catch (const ConfigError& e) {
    throw InputError(origin + ": " + e.what());
  }
  return c;
}

Calibration load_calibration(const std::filesystem::path& file) {
  return parse_calibration(read_text_file(file, "calibration file"),
                           "file '" + file.string() + "'");
}

std::string to_yaml(const Calibration& c) {
  std::ostringstream o;
  o << "model:\n";
  o << "  robot: " << yaml::quoted(c.robot) << "\n";
  o << "  source: " << yaml::quoted(c.source) << "\n";
  o << "  joints:\n";
  for (const JointCalibration& j : c.joints) {
    o << "    - name: " << yaml::quoted(j.name) << "\n";
    o << "      motor_inertia: " << format_shortest(j.motor_inertia) << "  # B [kg m^2]\n";
    o << "      stiffness: " << format_shortest(j.stiffness) << "  # K [Nm/rad]\n";
    o << "      damping: " << format_shortest(j.damping) << "  # D [Nm s/rad]\n";
    o << "      friction:  # [Nm], [Nm s/rad], [rad/s]; phi1 [Nm], phi2 [s/rad], phi3 [rad/s]; "
         "link_share [-]\n";
    for (const JointNumber& f : kFriction) {
      o << "        " << f.key << ": " << format_shortest(j.*f.member) << "\n";
    }
    o << "      limits:  # [rad], [rad], [rad/s], [Nm]\n";
    for (const JointNumber& f : kLimits) {
      o << "        " << f.key << ": " << format_shortest(j.*f.member) << "\n";
    }
    o << "      torque_noise: " << format_shortest(j.torque_noise) << "  # [Nm]\n";
  }
  if (!c.links.empty()) {
    o << "  links:  # inertial overrides: mass [kg], CoM [m] and inertia about it [kg m^2], link "
         "frame\n";
    for (const LinkInertial& l : c.links) {
      o << "    - name: " << yaml::quoted(l.name) << "\n";
      o << "      mass: " << format_shortest(l.mass) << "\n";
      o << "      com: [" << format_shortest(l.com(0)) << ", " << format_shortest(l.com(1)) << ", "
        << format_shortest(l.com(2)) << "]\n";
      o << "      inertia: {";
      for (const InertiaEntry& e : kInertia) {
        o << (e.key == kInertia[0].key ? "" : ", ") << e.key << ": "
          << format_shortest(l.inertia(e.row, e.col));
      }
      o << "}\n";
    }
  }
  if (c.payload) {
    o << "  payload:  # on the flange (libfranka m_load, F_x_Cload, I_load), flange frame\n";
    detail::write_payload_map(o, *c.payload, "    ");
  }
  return o.str();
}

}  // namespace dteach::model
