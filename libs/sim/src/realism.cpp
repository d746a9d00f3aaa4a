// Realistic simulation (realism.hpp, docs/simulator.md "Realistic simulation"): the profile and
// its YAML, the per-run draw of the plant and the sensor, and the estimator's per-period view.
#include "dteach/sim/realism.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::sim {

namespace detail {
const std::string& panda_realism_text();
}  // namespace detail

namespace {

// Rng::stream(seed, 0, purpose): beside the sensor noise (101) and the encoders (102).
constexpr std::uint64_t kStreamLinks = 111;
constexpr std::uint64_t kStreamPayload = 112;
constexpr std::uint64_t kStreamFriction = 113;
constexpr std::uint64_t kStreamOffsets = 114;

constexpr std::array<std::string_view, 4> kSections = {"name", "model_error", "sensor", "estimate"};
constexpr std::array<std::string_view, 6> kModelKeys = {"link_mass",    "link_com",
                                                         "link_inertia", "payload_mass",
                                                         "payload_com",  "friction_scale"};
constexpr std::array<std::string_view, 4> kSensorKeys = {"offset", "drift", "encoder_resolution",
                                                          "velocity_noise"};
constexpr std::array<std::string_view, 2> kEstimateKeys = {"gain", "filter_hz"};

/// `x` or `[lo, hi]`.
Range range(const YAML::Node& n, const std::string& origin, const std::string& path) {
  if (n.IsSequence()) {
    const std::vector<double> v = yaml::numbers(n, origin, path, "a number or [lo, hi]");
    if (v.size() != 2) {
      yaml::fail(origin, n, path, "expected a number or [lo, hi], found " +
                                      std::to_string(v.size()) + " numbers");
    }
    if (v[0] > v[1]) yaml::fail(origin, n, path, "range [" + format_shortest(v[0]) + ", " + format_shortest(v[1]) + "]: lo must be <= hi");
    return {v[0], v[1]};
  }
  const double x = yaml::number(n, origin, path);
  return {x, x};
}

/// The Validator owner of a profile's messages: its name comes from the file, so it is escaped
/// and shortened as other quoted values are (a newline in it would split the one-line error).
std::string owner_of(const RealismProfile& r) { return "realism " + display_value(r.name, 120); }

}  // namespace

bool RealismProfile::enabled() const noexcept {
  const RealismProfile none;
  return link_mass != none.link_mass || link_com != none.link_com ||
         link_inertia != none.link_inertia || payload_mass != none.payload_mass ||
         friction_scale != none.friction_scale || offset != none.offset || drift != none.drift ||
         encoder_resolution != none.encoder_resolution ||
         velocity_noise != none.velocity_noise || gain != none.gain ||
         filter_hz != none.filter_hz;
}

void RealismProfile::validate() const {
  const Validator v(owner_of(*this));
  v.in_range("link_mass", link_mass, at_least(0.0), at_most(0.5));
  v.in_range("link_com", link_com, at_least(0.0), at_most(0.5));
  v.in_range("link_inertia", link_inertia, at_least(0.0), at_most(0.5));
  auto ordered = [&](std::string_view f, const Range& r, Bound lo, Bound hi) {
    v.in_range(std::string(f) + " lo", r.lo, lo, hi);
    v.in_range(std::string(f) + " hi", r.hi, lo, hi);
    if (r.lo > r.hi) v.fail(f, r.lo, "lo must be <= hi");
  };
  ordered("payload_mass", payload_mass, at_least(0.0), at_most(5.0));
  ordered("payload_com", payload_com, at_least(-0.5), at_most(0.5));
  ordered("friction_scale", friction_scale, above(0.0), at_most(3.0));
  ordered("offset", offset, at_least(0.0), at_most(10.0));
  v.in_range("drift", drift, at_least(0.0), at_most(1.0));
  v.in_range("encoder_resolution", encoder_resolution, at_least(0.0), at_most(0.01));
  v.in_range("velocity_noise", velocity_noise, at_least(0.0), at_most(1.0));
  v.in_range("gain", gain, at_least(0.0), at_most(1e4));
  v.in_range("filter_hz", filter_hz, at_least(0.0), at_most(1e4));
}

RealismProfile parse_realism(std::string_view text, const std::string& origin) {
  const YAML::Node root = yaml::parse(text, origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a top-level 'realism:' map");
  const std::optional<YAML::Node> top = yaml::find(root, "realism", origin, "");
  if (!top) yaml::fail(origin, root, "", "expected a top-level 'realism:' map");
  const std::string p0 = "realism";
  yaml::only_keys(*top, origin, p0, kSections);
  RealismProfile r;
  r.name = origin;
  // Each field's node, so that a value validate() refuses is reported at its line.
  std::vector<std::pair<std::string, YAML::Node>> at;
  for (const auto& [k, n] : yaml::entries(*top, origin, p0)) {
    const std::string p = p0 + "." + k;
    if (k == "name") {
      r.name = yaml::scalar(n, origin, p, "a string");
      // It goes into every log's metadata (sim_realism), which is one line of text.
      const auto bad = std::find_if(r.name.begin(), r.name.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 || c == '\x7f';
      });
      if (bad != r.name.end() || r.name.empty() || r.name.front() == ' ' || r.name.back() == ' ') {
        yaml::fail(origin, n, p,
                   "'" + display_value(r.name, 60) +
                       "': expected one line of text without control characters or leading / "
                       "trailing spaces (it is recorded in each log's metadata)");
      }
    } else if (k == "model_error") {
      yaml::only_keys(n, origin, p, kModelKeys);
      for (const auto& [kk, x] : yaml::entries(n, origin, p)) {
        const std::string q = p + "." + kk;
        at.emplace_back(kk, x);
        if (kk == "link_mass") r.link_mass = yaml::number(x, origin, q);
        if (kk == "link_com") r.link_com = yaml::number(x, origin, q);
        if (kk == "link_inertia") r.link_inertia = yaml::number(x, origin, q);
        if (kk == "payload_mass") r.payload_mass = range(x, origin, q);
        if (kk == "payload_com") r.payload_com = range(x, origin, q);
        if (kk == "friction_scale") r.friction_scale = range(x, origin, q);
      }
    } else if (k == "sensor") {
      yaml::only_keys(n, origin, p, kSensorKeys);
      for (const auto& [kk, x] : yaml::entries(n, origin, p)) {
        const std::string q = p + "." + kk;
        at.emplace_back(kk, x);
        if (kk == "offset") r.offset = range(x, origin, q);
        if (kk == "drift") r.drift = yaml::number(x, origin, q);
        if (kk == "encoder_resolution") r.encoder_resolution = yaml::number(x, origin, q);
        if (kk == "velocity_noise") r.velocity_noise = yaml::number(x, origin, q);
      }
    } else if (k == "estimate") {
      yaml::only_keys(n, origin, p, kEstimateKeys);
      for (const auto& [kk, x] : yaml::entries(n, origin, p)) {
        const std::string q = p + "." + kk;
        at.emplace_back(kk, x);
        if (kk == "gain") r.gain = yaml::number(x, origin, q);
        if (kk == "filter_hz") r.filter_hz = yaml::number(x, origin, q);
      }
    }
  }
  try {
    r.validate();
  } catch (const ConfigError& e) {
    // Validator's "realism <name> <field>[ lo|hi] = ...": the field's line when it was given.
    yaml::fail_at_field(origin, e.what(), owner_of(r) + " ", at, *top);
  }
  return r;
}

const std::string& panda_realism_yaml() { return detail::panda_realism_text(); }

const RealismProfile& panda_realism() {
  static const RealismProfile p =
      parse_realism(panda_realism_yaml(), "calibration/realism/panda.yaml (built in)");
  return p;
}

RealismProfile load_realism(const std::string& name_or_file) {
  if (name_or_file == "none") return RealismProfile{};
  if (name_or_file == "panda") return panda_realism();
  const std::filesystem::path f(name_or_file);
  const std::string origin = "file '" + f.string() + "'";
  RealismProfile r = parse_realism(read_text_file(f, "realism file"), origin);
  if (r.name == origin) r.name = f.string();  // no `name:` in the file
  return r;
}

std::string Realism::describe() const {
  std::string s = "profile " + profile.name;
  if (payload.mass > 0.0) {
    std::array<char, 96> b{};
    std::snprintf(b.data(), b.size(), ", unmodelled payload %.3f kg at z %.3f m", payload.mass,
                  payload.com.z());
    s += b.data();
  }
  auto list = [](const JointVector& v) {
    std::string o = "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i > 0) o += ", ";
      std::array<char, 32> b{};
      std::snprintf(b.data(), b.size(), "%.3f", v[i]);
      o += b.data();
    }
    return o + "]";
  };
  if (offset.size() > 0 && offset.cwiseAbs().maxCoeff() > 0.0) s += ", tau_ext offset " + list(offset) + " Nm";
  if (drift.size() > 0 && drift.cwiseAbs().maxCoeff() > 0.0) s += ", drift " + list(drift) + " Nm/s";
  if (friction_scale.size() > 0 && (friction_scale.array() != 1.0).any())
    s += ", friction x" + list(friction_scale);
  return s;
}

std::shared_ptr<const Realism> draw_realism(const RealismProfile& profile,
                                            const model::RobotModel& nominal, std::uint64_t seed) {
  profile.validate();
  auto r = std::make_shared<Realism>();
  r->profile = profile;
  const int n = nominal.dof();
  model::Calibration cal = nominal.calibration();
  // Per-link inertial errors, each link's three scales drawn in link order.
  Rng rl = Rng::stream(seed, 0, kStreamLinks);
  r->mass_scale.resize(n);
  r->com_scale.resize(n);
  r->inertia_scale.resize(n);
  cal.links.clear();
  for (int i = 0; i < n; ++i) {
    r->mass_scale[i] = 1.0 + profile.link_mass * rl.uniform(-1.0, 1.0);
    r->com_scale[i] = 1.0 + profile.link_com * rl.uniform(-1.0, 1.0);
    r->inertia_scale[i] = 1.0 + profile.link_inertia * rl.uniform(-1.0, 1.0);
    model::LinkInertial li = nominal.link_inertial(i);
    li.name = nominal.link_names()[static_cast<std::size_t>(i)];
    li.mass *= r->mass_scale[i];
    li.com *= r->com_scale[i];
    li.inertia *= r->inertia_scale[i];
    cal.links.push_back(std::move(li));
  }
  // The unmodelled load, merged into the last moving link (a modelled payload stays as it is).
  Rng rp = Rng::stream(seed, 0, kStreamPayload);
  r->payload.name = "unmodelled";
  r->payload.mass = draw_unless_fixed(rp, profile.payload_mass);
  r->payload.com = Eigen::Vector3d(0.0, 0.0, draw_unless_fixed(rp, profile.payload_com));
  if (r->payload.mass > 0.0 && n > 0) {
    model::LinkInertial& last = cal.links.back();
    const std::string name = last.name;
    last = model::with_payload(last, r->payload, nominal.flange());
    last.name = name;
  }
  // Friction: every friction torque of a joint scaled alike (wherever the model applies it).
  Rng rf = Rng::stream(seed, 0, kStreamFriction);
  r->friction_scale.resize(n);
  for (int j = 0; j < n; ++j) {
    const double f = draw_unless_fixed(rf, profile.friction_scale);
    r->friction_scale[j] = f;
    model::JointCalibration& jc = cal.joints[static_cast<std::size_t>(j)];
    jc.coulomb *= f;
    jc.viscous *= f;
    jc.offset *= f;
    jc.stribeck_torque *= f;
    jc.phi1 *= f;
  }
  // Offsets with random sign and a linear drift.
  Rng ro = Rng::stream(seed, 0, kStreamOffsets);
  r->offset.resize(n);
  r->drift.resize(n);
  for (int j = 0; j < n; ++j) {
    const double mag = draw_unless_fixed(ro, profile.offset);
    r->offset[j] = ro.uniform() < 0.5 ? -mag : mag;
    r->drift[j] = profile.drift > 0.0 ? profile.drift * ro.uniform(-1.0, 1.0) : 0.0;
  }
  cal.source = cal.source + " (realism " + profile.name + ": plant drawn from seed " +
               std::to_string(seed) + ")";
  r->plant = std::make_shared<const model::RobotModel>(
      nominal.with_calibration(std::move(cal), "realism " + profile.name));
  return r;
}

RealisticSensing::RealisticSensing(const model::RobotModel& nominal,
                                   std::shared_ptr<const Realism> realism, double period)
    : r_(std::move(realism)), dyn_(nominal) {
  const auto n = static_cast<Eigen::Index>(nominal.dof());
  for (JointVector* v : {&tau_, &q_prev_, &dq_prev_, &q_mid_, &v_mid_, &b_, &g_, &y_}) v->setZero(n);
  m_.setZero(n, n);
  const double fc = r_->profile.filter_hz;
  alpha_ = fc > 0.0 ? 1.0 - std::exp(-2.0 * std::numbers::pi * fc * period) : 1.0;
}

void RealisticSensing::reset() noexcept {
  started_ = false;
  y_.setZero();
}

const JointVector& RealisticSensing::sensed_tau_J(double t, const JointVector& tau_J) noexcept {
  // The reading carries minus the estimate's offset: tau_ext = model - tau_J.
  tau_ = tau_J - r_->offset - t * r_->drift;
  return tau_;
}

void RealisticSensing::observer_terms(const JointVector& q, const JointVector& dq) noexcept {
  if (!started_) {
    q_prev_ = q;
    dq_prev_ = dq;
    started_ = true;
  }
  q_mid_ = 0.5 * (q + q_prev_);
  v_mid_ = 0.5 * (dq + dq_prev_);
  dyn_.mass_and_bias(q_mid_, v_mid_, m_, b_, true);
  q_prev_ = q;
  dq_prev_ = dq;
}

const JointVector& RealisticSensing::gravity(const JointVector& q) noexcept {
  dyn_.gravity(q, g_);
  return g_;
}

const JointVector& RealisticSensing::filter(const JointVector& tau_ext) noexcept {
  y_ += alpha_ * (tau_ext - y_);
  return y_;
}

}  // namespace dteach::sim
