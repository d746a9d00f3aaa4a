// Joint calibration: validation, friction, and the `model:` section of calibration YAML files.
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/types.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/model/model.hpp"

namespace dteach::model {

namespace {

// Shortest representation that from_chars reads back to the same double: the YAML round trip is
// bit-exact.
std::string num(double v) { return format_shortest(v); }

std::string joint_label(std::size_t i, const std::string& name) {
  return "calibration joint " + std::to_string(i + 1) + " '" + display_value(name) + "'";
}

[[noreturn]] void bad(const std::string& where, const char* field, double value,
                      const std::string& rule) {
  throw ConfigError(where + ": " + field + " = " + num(value) + ": " + rule);
}

void positive(const std::string& where, const char* field, double v, const char* unit) {
  if (!std::isfinite(v) || !(v > 0.0)) {
    bad(where, field, v, std::string("must be a finite number > 0 ") + unit);
  }
}

void non_negative(const std::string& where, const char* field, double v, const char* unit) {
  if (!std::isfinite(v) || !(v >= 0.0)) {
    bad(where, field, v, std::string("must be a finite number >= 0 ") + unit);
  }
}

void finite(const std::string& where, const char* field, double v, const char* unit) {
  if (!std::isfinite(v)) bad(where, field, v, std::string("must be finite ") + unit);
}

}  // namespace

void Calibration::validate() const {
  if (joints.empty()) throw ConfigError("calibration: no joints (model.joints is empty)");
  if (joints.size() > static_cast<std::size_t>(kMaxJoints)) {
    // Per-sample state elsewhere has fixed capacity kMaxJoints (dteach/core/types.hpp).
    throw ConfigError("calibration: " + std::to_string(joints.size()) + " joints, at most " +
                      std::to_string(kMaxJoints) + " supported");
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointCalibration& j = joints[i];
    const std::string w = joint_label(i, j.name);
    if (j.name.empty()) {
      throw ConfigError("calibration joint " + std::to_string(i + 1) + ": name is empty");
    }
    if (!names.insert(j.name).second) {
      throw ConfigError(w + ": name is used by an earlier joint (names must be unique)");
    }
    positive(w, "motor_inertia", j.motor_inertia, "[kg m^2]");
    positive(w, "stiffness", j.stiffness, "[Nm/rad]");
    non_negative(w, "damping", j.damping, "[Nm s/rad]");
    // Friction must dissipate energy: every coefficient that scales with |v| is >= 0.
    non_negative(w, "friction.coulomb", j.coulomb, "[Nm]");
    non_negative(w, "friction.viscous", j.viscous, "[Nm s/rad]");
    finite(w, "friction.offset", j.offset, "[Nm]");
    non_negative(w, "friction.stribeck_torque", j.stribeck_torque, "[Nm]");
    if (j.stribeck_torque != 0.0) {
      positive(w, "friction.stribeck_velocity", j.stribeck_velocity,
               "[rad/s] (when stribeck_torque != 0)");
    } else {
      finite(w, "friction.stribeck_velocity", j.stribeck_velocity, "[rad/s]");
    }
    non_negative(w, "friction.phi1", j.phi1, "[Nm]");
    finite(w, "friction.phi2", j.phi2, "[s/rad]");
    finite(w, "friction.phi3", j.phi3, "[rad/s]");
    if (j.phi1 != 0.0) {
      positive(w, "friction.phi2", j.phi2, "[s/rad] (when phi1 != 0)");
      // The sigmoid replaces the Coulomb/viscous/Stribeck model; refusing both at once avoids
      // silently ignoring numbers the user wrote.
      if (j.coulomb != 0.0) bad(w, "friction.coulomb", j.coulomb, "must be 0 when phi1 != 0");
      if (j.viscous != 0.0) bad(w, "friction.viscous", j.viscous, "must be 0 when phi1 != 0");
      if (j.stribeck_torque != 0.0) {
        bad(w, "friction.stribeck_torque", j.stribeck_torque, "must be 0 when phi1 != 0");
      }
    }
    finite(w, "limits.q_min", j.q_min, "[rad]");
    finite(w, "limits.q_max", j.q_max, "[rad]");
    if (!(j.q_min < j.q_max)) bad(w, "limits.q_min", j.q_min, "must be < q_max = " + num(j.q_max));
    positive(w, "limits.dq_max", j.dq_max, "[rad/s]");
    positive(w, "limits.tau_max", j.tau_max, "[Nm]");
    non_negative(w, "torque_noise", j.torque_noise, "[Nm]");
  }
  std::set<std::string> link_names;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const LinkInertial& l = links[i];
    const std::string w =
        "calibration link " + std::to_string(i + 1) + " '" + display_value(l.name) + "'";
    if (l.name.empty()) {
      throw ConfigError("calibration link " + std::to_string(i + 1) + ": name is empty");
    }
    if (!link_names.insert(l.name).second) {
      throw ConfigError(w + ": name is used by an earlier link (each link at most once)");
    }
    positive(w, "mass", l.mass, "[kg]");
    static constexpr const char* kCom[] = {"com[1]", "com[2]", "com[3]"};
    for (int k = 0; k < 3; ++k) finite(w, kCom[k], l.com(k), "[m]");
    const Eigen::Matrix3d& ic = l.inertia;
    static constexpr const char* kI[3][3] = {{"inertia.ixx", "inertia.ixy", "inertia.ixz"},
                                             {"inertia.ixy", "inertia.iyy", "inertia.iyz"},
                                             {"inertia.ixz", "inertia.iyz", "inertia.izz"}};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) finite(w, kI[r][c], ic(r, c), "[kg m^2]");
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = r + 1; c < 3; ++c) {
        if (ic(r, c) != ic(c, r)) bad(w, kI[r][c], ic(r, c), "the inertia must be symmetric");
      }
    }
    // Physical consistency (same rule as the URDF loader): principal moments >= 0 and each <= the
    // sum of the other two; otherwise M(q) can lose positive definiteness.
    const Eigen::Vector3d p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(ic).eigenvalues();
    const double tol = 1e-9 * std::max(1.0, p.cwiseAbs().maxCoeff());
    if (p.minCoeff() < -tol || p(2) > p(0) + p(1) + tol) {
      throw ConfigError(w + ": inertia principal moments (" + num(p(0)) + ", " + num(p(1)) + ", " +
                        num(p(2)) +
                        ") [kg m^2] are not physically consistent (need >= 0 and each <= the sum "
                        "of the other two)");
    }
  }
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

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& what) const {
    yaml::fail(origin_, at, key, what);
  }

  double number(const YAML::Node& n, const std::string& key) const {
    return yaml::number(n, origin_, key);
  }

  std::string text(const YAML::Node& n, const std::string& key) const {
    return yaml::scalar(n, origin_, key, "a string");
  }

  // A map's entries (plain keys, each once: yaml::entries).
  template <class F>
  void each(const YAML::Node& map, const std::string& key, F&& f) const {
    for (const auto& [k, v] : yaml::entries(map, origin_, key)) f(k, v);
  }

  std::vector<YAML::Node> items(const YAML::Node& n, const std::string& key,
                                const std::string& what) const {
    return yaml::items(n, origin_, key, what);
  }

 private:
  std::string origin_;
};

void require(const Reader& r, const YAML::Node& map, const std::set<std::string>& seen,
             const std::string& key, std::initializer_list<const char*> required) {
  for (const char* k : required) {
    if (!seen.count(k)) r.fail(map, key, std::string("missing '") + k + "'");
  }
}

JointCalibration parse_joint(const Reader& r, const YAML::Node& n, const std::string& key) {
  JointCalibration j;
  std::set<std::string> seen;
  r.each(n, key, [&](const std::string& k, const YAML::Node& v) {
    const std::string kk = key + "." + k;
    seen.insert(k);
    if (k == "name") {
      j.name = r.text(v, kk);
    } else if (k == "motor_inertia") {
      j.motor_inertia = r.number(v, kk);
    } else if (k == "stiffness") {
      j.stiffness = r.number(v, kk);
    } else if (k == "damping") {
      j.damping = r.number(v, kk);
    } else if (k == "torque_noise") {
      j.torque_noise = r.number(v, kk);
    } else if (k == "friction") {
      // Every friction term is optional: an absent one is 0 (no such friction), and
      // stribeck_velocity keeps its default.
      r.each(v, kk, [&](const std::string& f, const YAML::Node& fv) {
        const std::string fk = kk + "." + f;
        if (f == "coulomb") {
          j.coulomb = r.number(fv, fk);
        } else if (f == "viscous") {
          j.viscous = r.number(fv, fk);
        } else if (f == "offset") {
          j.offset = r.number(fv, fk);
        } else if (f == "stribeck_torque") {
          j.stribeck_torque = r.number(fv, fk);
        } else if (f == "stribeck_velocity") {
          j.stribeck_velocity = r.number(fv, fk);
        } else if (f == "phi1") {
          j.phi1 = r.number(fv, fk);
        } else if (f == "phi2") {
          j.phi2 = r.number(fv, fk);
        } else if (f == "phi3") {
          j.phi3 = r.number(fv, fk);
        } else {
          r.fail(fv, fk,
                 "unknown key (expected coulomb, viscous, offset, stribeck_torque, "
                 "stribeck_velocity, phi1, phi2, phi3)");
        }
      });
    } else if (k == "limits") {
      std::set<std::string> lseen;
      r.each(v, kk, [&](const std::string& l, const YAML::Node& lv) {
        const std::string lk = kk + "." + l;
        lseen.insert(l);
        if (l == "q_min") {
          j.q_min = r.number(lv, lk);
        } else if (l == "q_max") {
          j.q_max = r.number(lv, lk);
        } else if (l == "dq_max") {
          j.dq_max = r.number(lv, lk);
        } else if (l == "tau_max") {
          j.tau_max = r.number(lv, lk);
        } else {
          r.fail(lv, lk, "unknown key (expected q_min, q_max, dq_max, tau_max)");
        }
      });
      require(r, v, lseen, kk, {"q_min", "q_max", "dq_max", "tau_max"});
    } else {
      r.fail(v, kk,
             "unknown key (expected name, motor_inertia, stiffness, damping, friction, limits, "
             "torque_noise)");
    }
  });
  // No silent defaults for the physical parameters: a forgotten stiffness must not become 0.
  require(r, n, seen, key,
          {"name", "motor_inertia", "stiffness", "damping", "friction", "limits", "torque_noise"});
  return j;
}

LinkInertial parse_link(const Reader& r, const YAML::Node& n, const std::string& key) {
  LinkInertial l;
  std::set<std::string> seen;
  r.each(n, key, [&](const std::string& k, const YAML::Node& v) {
    const std::string kk = key + "." + k;
    seen.insert(k);
    if (k == "name") {
      l.name = r.text(v, kk);
    } else if (k == "mass") {
      l.mass = r.number(v, kk);
    } else if (k == "com") {
      if (!v.IsSequence() || v.size() != 3) r.fail(v, kk, "expected [x, y, z] [m]");
      for (std::size_t i = 0; i < 3; ++i) {
        l.com(static_cast<Eigen::Index>(i)) =
            r.number(v[i], kk + "[" + std::to_string(i + 1) + "]");
      }
    } else if (k == "inertia") {
      std::set<std::string> iseen;
      r.each(v, kk, [&](const std::string& e, const YAML::Node& ev) {
        const std::string ek = kk + "." + e;
        iseen.insert(e);
        const double x = r.number(ev, ek);
        if (e == "ixx") {
          l.inertia(0, 0) = x;
        } else if (e == "iyy") {
          l.inertia(1, 1) = x;
        } else if (e == "izz") {
          l.inertia(2, 2) = x;
        } else if (e == "ixy") {
          l.inertia(0, 1) = l.inertia(1, 0) = x;
        } else if (e == "ixz") {
          l.inertia(0, 2) = l.inertia(2, 0) = x;
        } else if (e == "iyz") {
          l.inertia(1, 2) = l.inertia(2, 1) = x;
        } else {
          r.fail(ev, ek, "unknown key (expected ixx, ixy, ixz, iyy, iyz, izz)");
        }
      });
      require(r, v, iseen, kk, {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"});
    } else {
      r.fail(v, kk, "unknown key (expected name, mass, com, inertia)");
    }
  });
  require(r, n, seen, key, {"name", "mass", "com", "inertia"});
  return l;
}

// YAML double-quoted scalar, so any robot/source/joint name survives the round trip.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

Calibration parse_calibration(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = yaml::parse(yaml_text, origin);
  // Other top-level sections (recognizer:, ...) belong to other components and are ignored.
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'model:' map");
  const std::optional<YAML::Node> model = yaml::find(root, "model", origin, "");
  if (!model) yaml::fail(origin, root, "", "expected a top-level 'model:' map");
  const Reader r(origin);
  Calibration c;
  std::set<std::string> seen;
  r.each(*model, "model", [&](const std::string& k, const YAML::Node& v) {
    seen.insert(k);
    if (k == "robot") {
      c.robot = r.text(v, "model.robot");
    } else if (k == "source") {
      c.source = r.text(v, "model.source");
    } else if (k == "joints") {
      if (!v.IsSequence()) r.fail(v, "model.joints", "expected a list of joints");
      for (std::size_t i = 0; i < v.size(); ++i) {
        c.joints.push_back(parse_joint(r, v[i], "model.joints[" + std::to_string(i + 1) + "]"));
      }
    } else if (k == "links") {
      if (!v.IsSequence()) r.fail(v, "model.links", "expected a list of links");
      for (std::size_t i = 0; i < v.size(); ++i) {
        c.links.push_back(parse_link(r, v[i], "model.links[" + std::to_string(i + 1) + "]"));
      }
    } else {
      r.fail(v, "model." + k, "unknown key (expected robot, source, joints, links)");
    }
  });
  require(r, *model, seen, "model", {"robot", "joints"});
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
  o << "  robot: " << quoted(c.robot) << "\n";
  o << "  source: " << quoted(c.source) << "\n";
  o << "  joints:\n";
  for (const JointCalibration& j : c.joints) {
    o << "    - name: " << quoted(j.name) << "\n";
    o << "      motor_inertia: " << num(j.motor_inertia) << "  # B [kg m^2]\n";
    o << "      stiffness: " << num(j.stiffness) << "  # K [Nm/rad]\n";
    o << "      damping: " << num(j.damping) << "  # D [Nm s/rad]\n";
    o << "      friction:  # [Nm], [Nm s/rad], [rad/s]; phi1 [Nm], phi2 [s/rad], phi3 [rad/s]\n";
    o << "        coulomb: " << num(j.coulomb) << "\n";
    o << "        viscous: " << num(j.viscous) << "\n";
    o << "        offset: " << num(j.offset) << "\n";
    o << "        stribeck_torque: " << num(j.stribeck_torque) << "\n";
    o << "        stribeck_velocity: " << num(j.stribeck_velocity) << "\n";
    o << "        phi1: " << num(j.phi1) << "\n";
    o << "        phi2: " << num(j.phi2) << "\n";
    o << "        phi3: " << num(j.phi3) << "\n";
    o << "      limits:  # [rad], [rad], [rad/s], [Nm]\n";
    o << "        q_min: " << num(j.q_min) << "\n";
    o << "        q_max: " << num(j.q_max) << "\n";
    o << "        dq_max: " << num(j.dq_max) << "\n";
    o << "        tau_max: " << num(j.tau_max) << "\n";
    o << "      torque_noise: " << num(j.torque_noise) << "  # [Nm]\n";
  }
  if (!c.links.empty()) {
    o << "  links:  # inertial overrides: mass [kg], CoM [m] and inertia about it [kg m^2], link "
         "frame\n";
    for (const LinkInertial& l : c.links) {
      o << "    - name: " << quoted(l.name) << "\n";
      o << "      mass: " << num(l.mass) << "\n";
      o << "      com: [" << num(l.com(0)) << ", " << num(l.com(1)) << ", " << num(l.com(2))
        << "]\n";
      const Eigen::Matrix3d& i = l.inertia;
      o << "      inertia: {ixx: " << num(i(0, 0)) << ", ixy: " << num(i(0, 1))
        << ", ixz: " << num(i(0, 2)) << ", iyy: " << num(i(1, 1)) << ", iyz: " << num(i(1, 2))
        << ", izz: " << num(i(2, 2)) << "}\n";
    }
  }
  return o.str();
}

}  // namespace dteach::model
