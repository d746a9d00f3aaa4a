// Scripted closed-loop scenarios (see scenario.hpp and docs/simulator.md).
#include "dteach/core/number.hpp"
#include "dteach/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::sim {

namespace {

// Stream purposes (Rng::stream(seed, entry index + 1, purpose)).
constexpr std::uint64_t kDrawTiming = 1;
constexpr std::uint64_t kDrawShape = 2;
constexpr double kUnstableSpeed = 100.0;  // [rad/s]: a run faster than this has blown up

std::string num(double v) {
  return format_shortest(v);
}

std::string fmtp(double v, int precision = 3) {
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", precision, v);
  return buf.data();
}

std::string show(const Draw& d) {
  return d.lo == d.hi ? num(d.lo) : "[" + num(d.lo) + ", " + num(d.hi) + "]";
}

// ------------------------------------------------------------------------------- YAML reading

/// A YAML node with the key path that leads to it, for one-line errors.
class Node {
 public:
  Node(YAML::Node n, std::string path, const std::string* origin)
      : n_(std::move(n)), path_(std::move(path)), origin_(origin) {}

  [[noreturn]] void fail(const std::string& what) const {
    yaml::fail(*origin_, n_, path_.empty() ? "top level" : path_, what);
  }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] bool is_map() const { return n_.IsMap(); }
  [[nodiscard]] bool is_seq() const { return n_.IsSequence(); }
  [[nodiscard]] bool is_scalar() const { return n_.IsScalar(); }
  [[nodiscard]] std::size_t size() const { return n_.size(); }

  [[nodiscard]] Node at(std::size_t i) const {
    if (!n_.IsSequence() || i >= n_.size()) fail("must be a list");
    return {n_[i], path_ + "[" + std::to_string(i) + "]", origin_};
  }
  [[nodiscard]] std::optional<Node> get(const std::string& key) const {
    if (!n_.IsMap()) fail("must be a map");
    const std::optional<YAML::Node> c = yaml::find(n_, key, *origin_, path_);
    if (!c || c->IsNull()) return std::nullopt;
    return Node(*c, path_.empty() ? key : path_ + "." + key, origin_);
  }
  /// Keys of a map, refusing any not in `known`.
  void only(std::initializer_list<std::string_view> known) const {
    if (!n_.IsMap()) fail("must be a map");
    for (const auto& kv : yaml::entries(n_, *origin_, path_)) {
      const std::string& k = kv.first;
      if (std::find(known.begin(), known.end(), k) == known.end()) {
        std::string list;
        for (auto s : known) list += (list.empty() ? "" : ", ") + std::string(s);
        fail("unknown key '" + display_value(k) + "' (known: " + list + ")");
      }
    }
  }
  [[nodiscard]] std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (const auto& kv : yaml::entries(n_, *origin_, path_)) out.push_back(kv.first);
    return out;
  }

  [[nodiscard]] double number() const {
    if (!n_.IsScalar()) fail("must be a number");
    const std::string s = n_.Scalar();
    double v = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
      fail("'" + display_value(s) + "' is not a finite number");
    return v;
  }
  [[nodiscard]] std::string text() const {
    if (!n_.IsScalar()) fail("must be a string");
    return n_.Scalar();
  }
  [[nodiscard]] std::uint64_t unsigned_integer() const {
    const std::string s = text();
    std::uint64_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size()) fail("'" + display_value(s) + "' is not an unsigned integer");
    return v;
  }
  [[nodiscard]] std::vector<double> numbers() const {
    if (n_.IsScalar()) return {number()};
    if (!n_.IsSequence()) fail("must be a number or a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n_.size(); ++i) v.push_back(at(i).number());
    return v;
  }
  [[nodiscard]] Draw draw() const {
    if (n_.IsScalar()) {
      const double v = number();
      return {v, v};
    }
    if (!n_.IsSequence() || n_.size() != 2) fail("must be a number or a range [lo, hi]");
    const Draw d{at(0).number(), at(1).number()};
    if (d.lo > d.hi) fail("range " + show(d) + ": lo must be <= hi");
    return d;
  }
  [[nodiscard]] Eigen::Vector3d vec3() const {
    if (!n_.IsSequence() || n_.size() != 3) fail("must be a list of 3 numbers [x, y, z]");
    return {at(0).number(), at(1).number(), at(2).number()};
  }

 private:
  YAML::Node n_;
  std::string path_;
  const std::string* origin_;
};

controller::Mode parse_mode(const Node& n) {
  const std::string s = n.text();
  if (s == "position" || s == "locked") return controller::Mode::position;
  if (s == "compliant") return controller::Mode::compliant;
  if (s == "force_free") return controller::Mode::force_free;
  if (s == "emergency_stop") return controller::Mode::emergency_stop;
  n.fail("'" + display_value(s) + "' is not a mode (position, compliant, force_free, emergency_stop)");
}

Attachment parse_where(const Node& n) {
  Attachment a;
  const auto link = n.get("link");
  if (!link) n.fail("needs a link");
  a.link = link->text();
  if (auto p = n.get("point")) a.point = p->vec3();
  return a;
}

Entry parse_entry(const Node& e) {
  if (!e.is_map()) e.fail("must be a map with `at` and one of mode, move, tap, double_tap, push, teaching, release, obstacle");
  Entry en;
  const auto at = e.get("at");
  if (!at) e.fail("needs `at` (start time [s])");
  en.at = at->draw();
  int kinds = 0;
  for (const std::string& k : e.keys()) {
    if (k == "at") continue;
    ++kinds;
    // get() is empty for a key without a value (`{at: 0, mode}`): refused, never dereferenced
    // (fuzz finding: the empty optional's node was copied).
    const std::optional<Node> value = e.get(k);
    if (!value) e.fail("'" + display_value(k) + "' has no value");
    const Node& b = *value;
    if (k == "mode") {
      en.kind = EntryKind::mode;
      en.mode = parse_mode(b);
    } else if (k == "move") {
      en.kind = EntryKind::move;
      b.only({"q", "duration_s"});
      const auto q = b.get("q");
      if (!q) b.fail("needs q (target joint positions [rad])");
      en.q = q->numbers();
      if (auto d = b.get("duration_s")) en.move_s = d->draw();
    } else if (k == "tap" || k == "double_tap") {
      en.kind = k == "tap" ? EntryKind::tap : EntryKind::double_tap;
      if (k == "tap") {
        b.only({"link", "point", "direction", "duration_s", "peak_n", "label"});
      } else {
        b.only({"link", "point", "direction", "duration_s", "peak_n", "interval_s", "second_ratio",
                "second_duration_s", "label"});
      }
      en.where = parse_where(b);
      if (auto d = b.get("direction")) en.direction = d->vec3();
      if (auto d = b.get("duration_s")) en.tap_s = d->draw();
      if (auto d = b.get("peak_n")) en.peak_n = d->draw();
      if (auto d = b.get("interval_s")) en.interval_s = d->draw();
      if (auto d = b.get("second_ratio")) en.second_ratio = d->draw();
      if (auto d = b.get("second_duration_s")) en.second_tap_s = d->draw();
      if (auto d = b.get("label")) en.label = d->text();
    } else if (k == "push") {
      en.kind = EntryKind::push;
      b.only({"link", "point", "direction", "ramp_s", "plateau_s", "peak_n", "fluctuation", "label"});
      en.where = parse_where(b);
      if (auto d = b.get("direction")) en.direction = d->vec3();
      if (auto d = b.get("ramp_s")) en.ramp_s = d->draw();
      if (auto d = b.get("plateau_s")) en.plateau_s = d->draw();
      if (auto d = b.get("peak_n")) en.peak_n = d->draw();
      if (auto d = b.get("fluctuation")) en.fluctuation = d->number();
      if (auto d = b.get("label")) en.label = d->text();
    } else if (k == "teaching" || k == "release") {
      en.kind = k == "teaching" ? EntryKind::teaching : EntryKind::release;
      if (k == "teaching") {
        b.only({"link", "point", "grip_s", "path", "segment_s", "reversals", "hold_s", "release_s",
                "stiffness", "damping"});
      } else {
        b.only({"link", "point", "grip_s", "hold_s", "release_s", "stiffness", "damping"});
      }
      en.where = parse_where(b);
      if (auto d = b.get("grip_s")) en.grip_s = d->draw();
      if (auto d = b.get("hold_s")) en.hold_s = d->draw();
      if (auto d = b.get("release_s")) en.release_s = d->draw();
      if (auto d = b.get("stiffness")) en.stiffness = d->number();
      if (auto d = b.get("damping")) en.damping = d->number();
      if (auto p = b.get("path")) {
        if (!p->is_seq()) p->fail("must be a list of [dx, dy, dz] offsets [m]");
        for (std::size_t i = 0; i < p->size(); ++i) en.waypoints.push_back(p->at(i).vec3());
      }
      if (auto s = b.get("segment_s")) {
        if (s->is_scalar()) {
          en.segment_s.assign(en.waypoints.size(), s->draw());
        } else {
          for (std::size_t i = 0; i < s->size(); ++i) en.segment_s.push_back(s->at(i).draw());
        }
      }
      if (en.segment_s.size() != en.waypoints.size()) {
        b.fail("path has " + std::to_string(en.waypoints.size()) + " waypoints but segment_s " +
               std::to_string(en.segment_s.size()) + " durations");
      }
      if (auto r = b.get("reversals")) {
        if (!r->is_seq()) r->fail("must be a list of {at, duration_s, amplitude_m}");
        for (std::size_t i = 0; i < r->size(); ++i) {
          const Node rv = r->at(i);
          rv.only({"at", "duration_s", "amplitude_m"});
          Reversal x;
          const auto rat = rv.get("at");
          if (!rat) rv.fail("needs `at` (seconds after the entry's start)");
          x.t_start = rat->number();
          if (auto d = rv.get("duration_s")) x.duration = d->number();
          if (auto d = rv.get("amplitude_m")) x.amplitude = d->number();
          en.reversals.push_back(x);
        }
      }
    } else if (k == "obstacle") {
      en.kind = EntryKind::obstacle;
      b.only({"shape", "origin", "normal", "radius", "stiffness", "damping", "until", "touch", "label"});
      en.stiffness = 2e4;
      en.damping = 200.0;
      if (auto s = b.get("shape")) {
        const std::string sh = s->text();
        if (sh == "plane") {
          en.shape = ObstacleShape::plane;
        } else if (sh == "sphere") {
          en.shape = ObstacleShape::sphere;
        } else {
          s->fail("'" + display_value(sh) + "' is not a shape (plane, sphere)");
        }
      }
      if (auto d = b.get("origin")) en.origin = d->vec3();
      if (auto d = b.get("normal")) en.normal = d->vec3();
      if (auto d = b.get("radius")) en.radius = d->number();
      if (auto d = b.get("stiffness")) en.stiffness = d->number();
      if (auto d = b.get("damping")) en.damping = d->number();
      if (auto d = b.get("until")) en.until = d->number();
      if (auto d = b.get("label")) en.label = d->text();
      const auto touch = b.get("touch");
      if (!touch || !touch->is_seq()) b.fail("needs touch: a list of {link, point} that can hit it");
      for (std::size_t i = 0; i < touch->size(); ++i) {
        const Node t = touch->at(i);
        t.only({"link", "point"});
        en.touch.push_back(parse_where(t));
      }
    } else {
      e.fail("unknown key '" + k +
             "' (an entry has `at` and one of mode, move, tap, double_tap, push, teaching, "
             "release, obstacle)");
    }
  }
  if (kinds != 1) e.fail("needs exactly one of mode, move, tap, double_tap, push, teaching, release, obstacle");
  return en;
}

// ---------------------------------------------------------------------------------- checks

class Checker {
 public:
  explicit Checker(const Scenario& s) : name_(s.name) {}
  [[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& rule) const {
    throw ConfigError("scenario " + name_ + ": " + field + " = " + value + ": " + rule);
  }
  void positive(const std::string& f, double v) const {
    if (!(std::isfinite(v) && v > 0.0)) fail(f, num(v), "must be finite and > 0");
  }
  void non_negative(const std::string& f, double v) const {
    if (!(std::isfinite(v) && v >= 0.0)) fail(f, num(v), "must be finite and >= 0");
  }
  void positive(const std::string& f, const Draw& d) const {
    if (!(std::isfinite(d.lo) && std::isfinite(d.hi) && d.lo > 0.0 && d.lo <= d.hi))
      fail(f, show(d), "must be finite, > 0, lo <= hi");
  }
  void non_negative(const std::string& f, const Draw& d) const {
    if (!(std::isfinite(d.lo) && std::isfinite(d.hi) && d.lo >= 0.0 && d.lo <= d.hi))
      fail(f, show(d), "must be finite, >= 0, lo <= hi");
  }

 private:
  std::string name_;
};

std::optional<log::LabelKind> label_kind(const Entry& e) {
  if (!e.label.empty()) return log::parse_label_kind(e.label);
  switch (e.kind) {
    case EntryKind::tap: return log::LabelKind::single_tap;
    case EntryKind::double_tap: return log::LabelKind::double_tap;
    case EntryKind::push: return log::LabelKind::push;
    case EntryKind::teaching: return log::LabelKind::teaching;
    case EntryKind::release: return log::LabelKind::release;
    case EntryKind::obstacle: return log::LabelKind::collision;
    default: return std::nullopt;
  }
}

}  // namespace

std::string_view to_string(EntryKind k) noexcept {
  switch (k) {
    case EntryKind::mode: return "mode";
    case EntryKind::move: return "move";
    case EntryKind::tap: return "tap";
    case EntryKind::double_tap: return "double_tap";
    case EntryKind::push: return "push";
    case EntryKind::teaching: return "teaching";
    case EntryKind::release: return "release";
    case EntryKind::obstacle: return "obstacle";
  }
  return "unknown";
}

std::string_view to_string(ScenarioStatus s) noexcept {
  return s == ScenarioStatus::ok ? "ok" : "unstable";
}

Scenario parse_scenario(std::string_view yaml_text, std::string_view origin_view,
                        const std::filesystem::path& base_dir) {
  const std::string origin(origin_view);
  const Node r(yaml::parse(yaml_text, origin), "", &origin);
  r.only({"name", "description", "seed", "duration_s", "initial_q", "rates", "noise", "observer",
          "joint_limits", "controller", "labels", "timeline"});
  Scenario s;
  s.base_dir = base_dir;
  s.name = std::filesystem::path(origin).stem().string();  // unless the file names it
  if (s.name.empty()) s.name = "scenario";
  if (auto n = r.get("name")) s.name = n->text();
  if (auto n = r.get("description")) s.description = n->text();
  if (auto n = r.get("seed")) s.seed = n->unsigned_integer();
  if (auto n = r.get("duration_s")) s.duration_s = n->number();
  if (auto n = r.get("initial_q")) s.initial_q = n->numbers();
  if (auto n = r.get("rates")) {
    n->only({"physics_hz", "control_hz", "log_hz"});
    if (auto x = n->get("physics_hz")) s.physics_hz = x->number();
    if (auto x = n->get("control_hz")) s.control_hz = x->number();
    if (auto x = n->get("log_hz")) s.log_hz = x->number();
  }
  if (auto n = r.get("noise")) {
    n->only({"torque_scale", "encoder_resolution", "velocity_sd"});
    if (auto x = n->get("torque_scale")) s.torque_noise_scale = x->number();
    if (auto x = n->get("encoder_resolution")) s.encoder_resolution = x->number();
    if (auto x = n->get("velocity_sd")) s.velocity_noise = x->number();
  }
  if (auto n = r.get("joint_limits")) {
    n->only({"enabled", "stop_stiffness", "stop_damping_ratio"});
    if (auto x = n->get("enabled")) {
      const std::string v = x->text();
      if (v == "true") {
        s.joint_limits = true;
      } else if (v == "false") {
        s.joint_limits = false;
      } else {
        x->fail("'" + v + "' is not true or false");
      }
    }
    if (auto x = n->get("stop_stiffness")) s.stop_stiffness = x->number();
    if (auto x = n->get("stop_damping_ratio")) s.stop_damping_ratio = x->number();
  }
  if (auto n = r.get("observer")) {
    n->only({"gain", "method", "inertia_scale"});
    if (auto x = n->get("gain")) s.observer_gain = x->numbers();
    if (auto x = n->get("method")) {
      const std::string v = x->text();
      if (v == "momentum") {
        s.estimator = estimator::Method::momentum;
      } else if (v == "static") {
        s.estimator = estimator::Method::static_model;
      } else {
        x->fail("'" + v + "' is not an estimator (momentum, static)");
      }
    }
    if (auto x = n->get("inertia_scale")) s.inertia_scale = x->number();
  }
  if (auto n = r.get("controller")) s.controller_calibration = n->text();
  if (auto n = r.get("labels")) {
    n->only({"receptor_scale", "tail_s", "pseudo_margin_s"});
    if (auto x = n->get("receptor_scale")) s.receptor_scale = x->numbers();
    if (auto x = n->get("tail_s")) s.label_tail_s = x->number();
    if (auto x = n->get("pseudo_margin_s")) s.pseudo_margin_s = x->number();
  }
  if (auto n = r.get("timeline")) {
    if (!n->is_seq()) n->fail("must be a list of entries");
    for (std::size_t i = 0; i < n->size(); ++i) s.timeline.push_back(parse_entry(n->at(i)));
  }
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  return parse_scenario(read_text_file(file, "scenario file"), file.string(), file.parent_path());
}

void Scenario::validate(const model::RobotModel& model) const {
  const Checker c(*this);
  const int dof = model.dof();
  c.positive("duration_s", duration_s);
  if (duration_s > 3600.0) c.fail("duration_s", num(duration_s), "must be <= 3600 s");
  if (static_cast<int>(initial_q.size()) != dof)
    c.fail("initial_q", std::to_string(initial_q.size()) + " entries", "must have dof = " + std::to_string(dof));
  for (double v : initial_q) {
    if (!std::isfinite(v)) c.fail("initial_q", num(v), "must be finite");
  }
  c.positive("rates.physics_hz", physics_hz);
  c.positive("rates.control_hz", control_hz);
  c.positive("rates.log_hz", log_hz);
  const double sub = physics_hz / control_hz;
  if (std::abs(sub - std::round(sub)) > 1e-9 * sub || std::round(sub) < 1.0)
    c.fail("rates.physics_hz", num(physics_hz), "must be an integer multiple of control_hz = " + num(control_hz));
  const double dec = control_hz / log_hz;
  if (std::abs(dec - std::round(dec)) > 1e-9 * dec || std::round(dec) < 1.0)
    c.fail("rates.log_hz", num(log_hz), "must divide control_hz = " + num(control_hz));
  c.non_negative("noise.torque_scale", torque_noise_scale);
  c.non_negative("noise.encoder_resolution", encoder_resolution);
  if (encoder_resolution > 0.01) c.fail("noise.encoder_resolution", num(encoder_resolution), "must be <= 0.01 rad");
  c.non_negative("noise.velocity_sd", velocity_noise);
  if (velocity_noise > 1.0) c.fail("noise.velocity_sd", num(velocity_noise), "must be <= 1 rad/s");
  c.positive("joint_limits.stop_stiffness", stop_stiffness);
  c.non_negative("joint_limits.stop_damping_ratio", stop_damping_ratio);
  c.positive("observer.inertia_scale", inertia_scale);
  if (!observer_gain.empty() && static_cast<int>(observer_gain.size()) != dof && observer_gain.size() != 1)
    c.fail("observer.gain", std::to_string(observer_gain.size()) + " entries", "must have dof entries or one");
  for (double g : observer_gain) c.positive("observer.gain", g);
  if (static_cast<int>(receptor_scale.size()) != dof)
    c.fail("labels.receptor_scale", std::to_string(receptor_scale.size()) + " entries",
           "must have dof = " + std::to_string(dof));
  for (double v : receptor_scale) c.positive("labels.receptor_scale", v);
  c.non_negative("labels.tail_s", label_tail_s);
  c.non_negative("labels.pseudo_margin_s", pseudo_margin_s);
  auto check_link = [&](const std::string& f, const std::string& link) {
    const auto& names = model.link_names();
    if (std::find(names.begin(), names.end(), link) == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      c.fail(f, link, "is not a link of the model (" + known + ")");
    }
  };
  for (std::size_t i = 0; i < timeline.size(); ++i) {
    const Entry& e = timeline[i];
    const std::string p = "timeline[" + std::to_string(i) + "]." + std::string(to_string(e.kind)) + ".";
    c.non_negative("timeline[" + std::to_string(i) + "].at", e.at);
    if (!e.label.empty() && !log::parse_label_kind(e.label))
      c.fail(p + "label", e.label, "is not a label kind");
    switch (e.kind) {
      case EntryKind::mode:
        break;
      case EntryKind::move:
        if (static_cast<int>(e.q.size()) != dof)
          c.fail(p + "q", std::to_string(e.q.size()) + " entries", "must have dof entries");
        c.positive(p + "duration_s", e.move_s);
        break;
      case EntryKind::tap:
      case EntryKind::double_tap:
        check_link(p + "link", e.where.link);
        if (!(e.direction.norm() > 0.0)) c.fail(p + "direction", "[0, 0, 0]", "must be non-zero");
        c.positive(p + "duration_s", e.tap_s);
        c.non_negative(p + "peak_n", e.peak_n);
        if (e.kind == EntryKind::double_tap) {
          c.positive(p + "interval_s", e.interval_s);
          c.non_negative(p + "second_ratio", e.second_ratio);
          c.non_negative(p + "second_duration_s", e.second_tap_s);
          const double d2 = e.second_tap_s.hi > 0.0 ? e.second_tap_s.hi : e.tap_s.hi;
          if (e.interval_s.lo < 0.5 * (e.tap_s.hi + d2))
            c.fail(p + "interval_s", show(e.interval_s), "must leave the taps apart (>= half their durations)");
        }
        break;
      case EntryKind::push:
        check_link(p + "link", e.where.link);
        if (!(e.direction.norm() > 0.0)) c.fail(p + "direction", "[0, 0, 0]", "must be non-zero");
        c.non_negative(p + "ramp_s", e.ramp_s);
        c.non_negative(p + "plateau_s", e.plateau_s);
        c.non_negative(p + "peak_n", e.peak_n);
        if (!(e.fluctuation >= 0.0 && e.fluctuation < 0.5))
          c.fail(p + "fluctuation", num(e.fluctuation), "must be in [0, 0.5)");
        break;
      case EntryKind::teaching:
      case EntryKind::release: {
        check_link(p + "link", e.where.link);
        c.positive(p + "grip_s", e.grip_s);
        c.non_negative(p + "hold_s", e.hold_s);
        c.positive(p + "release_s", e.release_s);
        c.positive(p + "stiffness", e.stiffness);
        c.non_negative(p + "damping", e.damping);
        for (std::size_t k = 0; k < e.segment_s.size(); ++k)
          c.positive(p + "segment_s[" + std::to_string(k) + "]", e.segment_s[k]);
        for (std::size_t k = 0; k < e.reversals.size(); ++k) {
          const std::string rp = p + "reversals[" + std::to_string(k) + "].";
          c.non_negative(rp + "at", e.reversals[k].t_start);
          c.positive(rp + "duration_s", e.reversals[k].duration);
          c.non_negative(rp + "amplitude_m", e.reversals[k].amplitude);
        }
        break;
      }
      case EntryKind::obstacle:
        c.positive(p + "stiffness", e.stiffness);
        c.non_negative(p + "damping", e.damping);
        if (e.shape == ObstacleShape::plane && !(e.normal.norm() > 0.0))
          c.fail(p + "normal", "[0, 0, 0]", "must be non-zero");
        if (e.shape == ObstacleShape::sphere) c.positive(p + "radius", e.radius);
        if (e.touch.empty()) c.fail(p + "touch", "[]", "needs at least one point");
        for (std::size_t k = 0; k < e.touch.size(); ++k)
          check_link(p + "touch[" + std::to_string(k) + "].link", e.touch[k].link);
        // A contact much stiffer than the integrator's explicit bound (omega h < 2 with the
        // lightest Cartesian inertia, ~0.3 kg at the wrist) would blow up.
        if (e.stiffness > 0.3 * 0.25 * physics_hz * physics_hz)
          c.fail(p + "stiffness", num(e.stiffness),
                 "must be <= " + num(0.3 * 0.25 * physics_hz * physics_hz) +
                     " N/m at this physics rate (explicit contact: omega h < 1 for 0.3 kg)");
        break;
    }
  }
}

// ------------------------------------------------------------------------------------- run

std::filesystem::path controller_file(const Scenario& s) {
  if (s.controller_calibration.empty()) return {};
  std::filesystem::path p(s.controller_calibration);
  return p.is_relative() ? s.base_dir / p : p;
}

namespace {

/// One interaction after the draws, with its force law.
struct Active {
  std::size_t entry = 0;
  std::unique_ptr<ForceLaw> law;
  HandLaw* hand = nullptr;          // when the law is a hand (begin() at grip)
  const ObstacleSpec* obstacle = nullptr;
  std::vector<Contact> points;      // where it acts (obstacle: every touch point)
  double t_on = 0.0, t_off = 0.0;   // active window [s]
  // Receptor tracking windows (absolute times) and their running maxima per joint.
  std::vector<std::pair<double, double>> windows;
  std::vector<std::vector<double>> window_max;
  bool in_contact = false;
};

std::string mode_name(controller::Mode m) { return std::string(controller::to_string(m)); }

}  // namespace

ScenarioSummary Simulate(const Scenario& scenario, const model::RobotModel* model_in, Supervisor* supervisor) {
  if (model_in == nullptr) {
    static const model::RobotModel panda = model::RobotModel::panda();  // thread-safe init
    model_in = &panda;
  }
  const model::RobotModel& model = *model_in;
  scenario.validate(model);
  const auto wall0 = std::chrono::steady_clock::now();
  const int n = model.dof();
  const Scenario& s = scenario;

  ClosedLoopOptions o;
  o.substeps = static_cast<int>(std::lround(s.physics_hz / s.control_hz));
  o.arm.dt = 1.0 / s.physics_hz;
  o.arm.seed = s.seed;
  o.arm.noise_scale = s.torque_noise_scale;
  o.arm.encoder_resolution = s.encoder_resolution;
  o.arm.velocity_noise = s.velocity_noise;
  o.arm.joint_limits = s.joint_limits;
  o.arm.stop_stiffness = s.stop_stiffness;
  o.arm.stop_damping_ratio = s.stop_damping_ratio;
  o.observer.method = s.estimator;
  o.observer.inertia_scale = s.inertia_scale;
  o.log_rate_hz = s.log_hz;
  if (!s.controller_calibration.empty()) o.controller = controller::load_params(controller_file(s));
  if (!s.observer_gain.empty()) {
    o.observer.gain = s.observer_gain.size() == 1
                          ? JointVector::Constant(n, s.observer_gain[0])
                          : Eigen::Map<const JointVector>(s.observer_gain.data(), n).eval();
  }
  ClosedLoop cl(model, o);
  const double h = cl.options().control_period();
  JointVector q0 = Eigen::Map<const JointVector>(s.initial_q.data(), n);
  cl.reset(q0);

  ScenarioSummary out;
  out.scenario = s;
  out.truth.resize(s.timeline.size());

  // Draw every entry's parameters and build its force law.
  struct Timed {
    double t;
    std::size_t entry;
  };
  std::vector<Timed> modes, moves;
  std::vector<Active> act;
  std::vector<double> move_s(s.timeline.size(), 0.0);
  for (std::size_t i = 0; i < s.timeline.size(); ++i) {
    const Entry& e = s.timeline[i];
    Rng rt = Rng::stream(s.seed, i + 1, kDrawTiming);
    Rng rs = Rng::stream(s.seed, i + 1, kDrawShape);
    const double t0 = draw_unless_fixed(rt, e.at);
    EntryTruth& tr = out.truth[i];
    tr.kind = e.kind;
    tr.t_start = t0;
    tr.t_end = t0;
    Active a;
    a.entry = i;
    const int link = (e.kind == EntryKind::mode || e.kind == EntryKind::move || e.kind == EntryKind::obstacle)
                         ? -1
                         : model.link_index(e.where.link);
    switch (e.kind) {
      case EntryKind::mode:
        modes.push_back({t0, i});
        continue;
      case EntryKind::move:
        move_s[i] = draw_unless_fixed(rs, e.move_s);
        tr.t_end = t0 + move_s[i];
        moves.push_back({t0, i});
        continue;
      case EntryKind::tap:
      case EntryKind::double_tap: {
        TapPulse p1{t0, draw_unless_fixed(rs, e.tap_s), draw_unless_fixed(rs, e.peak_n)};
        tr.pulses.push_back(p1);
        if (e.kind == EntryKind::double_tap) {
          tr.interval_s = draw_unless_fixed(rs, e.interval_s);
          tr.second_ratio = draw_unless_fixed(rs, e.second_ratio);
          const double d2 = e.second_tap_s.hi > 0.0 ? draw_unless_fixed(rs, e.second_tap_s) : p1.duration;
          tr.pulses.push_back({p1.t_peak() + tr.interval_s - 0.5 * d2, d2, p1.peak * tr.second_ratio});
        }
        tr.t_end = tr.pulses.back().t_end();
        a.law = std::make_unique<TapLaw>(tr.pulses, e.direction);
        a.t_on = t0;
        a.t_off = tr.t_end;
        a.windows.push_back({a.t_on, a.t_off});
        break;
      }
      case EntryKind::push: {
        PushProfile pp;
        pp.t_start = t0;
        pp.ramp_up = draw_unless_fixed(rs, e.ramp_s);
        pp.plateau = draw_unless_fixed(rs, e.plateau_s);
        pp.ramp_down = draw_unless_fixed(rs, e.ramp_s);
        pp.peak = draw_unless_fixed(rs, e.peak_n);
        pp.fluctuation = e.fluctuation;
        pp.fluctuation_hz = rs.uniform(1.0, 3.0);
        pp.phase = rs.uniform(0.0, 6.283185307179586);
        tr.t_end = pp.t_end();
        a.law = std::make_unique<PushLaw>(pp, e.direction);
        a.t_on = t0;
        a.t_off = tr.t_end;
        a.windows.push_back({a.t_on, a.t_off});
        break;
      }
      case EntryKind::teaching:
      case EntryKind::release: {
        HandPlan hp;
        hp.t_grip = t0;
        hp.grip_s = draw_unless_fixed(rs, e.grip_s);
        hp.t_move = t0 + hp.grip_s;
        hp.waypoints = e.waypoints;
        for (const Draw& d : e.segment_s) hp.segment_s.push_back(draw_unless_fixed(rs, d));
        for (Reversal r : e.reversals) {
          r.t_start += t0;
          hp.reversals.push_back(r);
        }
        hp.hold_s = draw_unless_fixed(rs, e.hold_s);
        hp.release_s = draw_unless_fixed(rs, e.release_s);
        hp.stiffness = e.stiffness;
        hp.damping = e.damping;
        tr.t_end = hp.t_end();
        auto law = std::make_unique<HandLaw>(hp);
        a.hand = law.get();
        a.law = std::move(law);
        a.t_on = t0;
        a.t_off = tr.t_end;
        for (const Reversal& r : hp.reversals) {
          a.windows.push_back({r.t_start - s.pseudo_margin_s, r.t_end() + s.pseudo_margin_s});
        }
        break;
      }
      case EntryKind::obstacle: {
        ObstacleSpec os;
        os.shape = e.shape;
        os.origin = e.origin;
        os.normal = e.normal;
        os.radius = e.radius;
        os.stiffness = e.stiffness;
        os.damping = e.damping;
        os.t_appear = t0;
        os.t_vanish = e.until;
        auto law = std::make_unique<ObstacleLaw>(os);
        a.obstacle = &law->spec();
        a.law = std::move(law);
        a.t_on = t0;
        a.t_off = std::min(e.until, s.duration_s + 1.0);
        for (const Attachment& w : e.touch)
          a.points.push_back({model.link_index(w.link), w.point, Eigen::Vector3d::Zero(), nullptr});
        tr.t_end = t0;
        break;
      }
    }
    if (link >= 0) a.points.push_back({link, e.where.point, Eigen::Vector3d::Zero(), nullptr});
    for (Contact& c : a.points) c.law = a.law.get();
    a.window_max.assign(a.windows.size(), std::vector<double>(static_cast<std::size_t>(n), 0.0));
    act.push_back(std::move(a));
  }
  std::stable_sort(modes.begin(), modes.end(), [](const Timed& x, const Timed& y) { return x.t < y.t; });
  std::stable_sort(moves.begin(), moves.end(), [](const Timed& x, const Timed& y) { return x.t < y.t; });

  std::size_t total_points = 0;
  for (const Active& a : act) total_points += a.points.size();
  if (total_points > static_cast<std::size_t>(o.arm.max_contacts)) {
    // More simultaneous points than the arm's list holds: enlarge it (rebuild the loop).
    throw ConfigError("scenario " + s.name + ": " + std::to_string(total_points) +
                      " interaction points exceed the arm's contact capacity " +
                      std::to_string(o.arm.max_contacts));
  }

  // Run.
  if (supervisor != nullptr) supervisor->begin(cl);
  cl.start_log(s.duration_s);
  std::vector<Contact> live;
  live.reserve(total_points);
  std::size_t next_mode = 0;
  const Timed* move = nullptr;
  std::size_t next_move = 0;
  JointVector move_from = q0, move_to = q0, qs = q0, dqs = JointVector::Zero(n);
  JointVector jt(n);
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, n);
  const long long periods = std::llround(s.duration_s / h);
  for (long long k = 0; k <= periods; ++k) {
    const double t = static_cast<double>(k) * h;
    while (next_mode < modes.size() && modes[next_mode].t <= t + 1e-12) {
      cl.set_mode(s.timeline[modes[next_mode].entry].mode);
      ++next_mode;
    }
    while (next_move < moves.size() && moves[next_move].t <= t + 1e-12) {
      move = &moves[next_move++];
      move_from = cl.q_set();
      const auto& q = s.timeline[move->entry].q;
      move_to = Eigen::Map<const JointVector>(q.data(), n);
    }
    if (move != nullptr) {
      const double d = move_s[move->entry];
      const double u = (t - move->t) / d;
      qs = move_from + (move_to - move_from) * minimum_jerk(u);
      dqs = (move_to - move_from) * (minimum_jerk_rate(u) / d);
      cl.set_setpoint(qs, dqs);
      if (u >= 1.0) move = nullptr;
    }
    live.clear();
    for (Active& a : act) {
      if (t < a.t_on - 1e-12 || t > a.t_off + h) continue;
      if (a.hand != nullptr && !a.hand->begun()) {
        a.hand->begin(cl.arm().point_position(a.points[0].link, a.points[0].point));
      }
      for (const Contact& c : a.points) live.push_back(c);
      // Receptor tracking: this interaction's own joint torque at the current state.
      for (std::size_t w = 0; w < a.windows.size(); ++w) {
        if (t < a.windows[w].first || t > a.windows[w].second) continue;
        const Contact& c = a.points[0];
        Eigen::Vector3d x;
        if (!cl.arm().point_jacobian(c.link, c.point, x, jac)) continue;
        const Eigen::Vector3d v = jac * cl.arm().dq();
        jt.noalias() = jac.transpose() * c.law->force(t, x, v);
        for (int j = 0; j < n; ++j) {
          auto& m = a.window_max[w][static_cast<std::size_t>(j)];
          m = std::max(m, std::abs(jt[j]));
        }
      }
      if (a.obstacle != nullptr && t >= a.obstacle->t_appear && t < a.obstacle->t_vanish) {
        bool touching = false;
        for (const Contact& c : a.points) {
          const Eigen::Vector3d x = cl.arm().point_position(c.link, c.point);
          Eigen::Vector3d nrm;
          if (a.obstacle->depth(x, nrm) > 0.0) {
            touching = true;
            const Eigen::Vector3d v = cl.arm().point_velocity(c.link, c.point);
            const double f = a.law->force(t, x, v).norm();
            EntryTruth& tr = out.truth[a.entry];
            tr.max_force_n = std::max(tr.max_force_n, f);
          }
        }
        EntryTruth& tr = out.truth[a.entry];
        if (touching) {
          if (!a.in_contact && tr.contact_s == 0.0) tr.t_start = t;
          tr.t_end = t;
          tr.contact_s += h;
        }
        a.in_contact = touching;
      }
    }
    cl.set_contacts(live);
    if (supervisor != nullptr) supervisor->period(t, cl);
    cl.step();
    if (k % cl.options().log_decimation() == 0) {
      const JointVector& dq = cl.arm().dq();
      if (!dq.allFinite() || !cl.arm().q().allFinite() || dq.cwiseAbs().maxCoeff() > kUnstableSpeed) {
        out.status = ScenarioStatus::unstable;
        out.message = "the simulation became unstable at t = " + fmtp(t) +
                      " s (|dq| > " + num(kUnstableSpeed) + " rad/s or non-finite): check contact stiffness and gains";
        break;
      }
    }
  }
  out.steps = cl.periods() * o.substeps;

  // Labels.
  std::vector<log::Label> labels;
  auto receptor = [&](const std::vector<double>& m, double& ratio) {
    int best = 0;
    ratio = 0.0;
    for (int j = 0; j < n; ++j) {
      const double r = m[static_cast<std::size_t>(j)] / s.receptor_scale[static_cast<std::size_t>(j)];
      if (r > ratio) ratio = r, best = j + 1;
    }
    return best;
  };
  for (Active& a : act) {
    const Entry& e = s.timeline[a.entry];
    EntryTruth& tr = out.truth[a.entry];
    const log::LabelKind kind = *label_kind(e);
    switch (e.kind) {
      case EntryKind::tap:
      case EntryKind::double_tap:
        tr.joint = receptor(a.window_max[0], tr.peak_ratio);
        tr.labels.push_back({kind, tr.t_start, tr.t_end + s.label_tail_s, tr.joint});
        break;
      case EntryKind::push:
        tr.joint = receptor(a.window_max[0], tr.peak_ratio);
        tr.labels.push_back({kind, tr.t_start, tr.t_end, tr.joint});
        break;
      case EntryKind::teaching: {
        const HandPlan& hp = a.hand->plan();
        double cursor = hp.t_grip;
        for (std::size_t w = 0; w < a.windows.size(); ++w) {
          double ratio = 0.0;
          const int j = receptor(a.window_max[w], ratio);
          if (a.windows[w].first > cursor) tr.labels.push_back({kind, cursor, a.windows[w].first, 0});
          tr.labels.push_back({log::LabelKind::pseudo_double_tap, a.windows[w].first, a.windows[w].second, j});
          tr.joint = std::max(tr.joint, j);
          tr.peak_ratio = std::max(tr.peak_ratio, ratio);
          cursor = a.windows[w].second;
        }
        if (hp.t_release() > cursor) tr.labels.push_back({kind, cursor, hp.t_release(), 0});
        tr.labels.push_back({log::LabelKind::release, hp.t_release(), hp.t_end(), 0});
        break;
      }
      case EntryKind::release:
        tr.labels.push_back({kind, tr.t_start, tr.t_end, 0});
        break;
      case EntryKind::obstacle:
        if (tr.contact_s > 0.0) tr.labels.push_back({kind, tr.t_start, tr.t_end, 0});
        break;
      default:
        break;
    }
  }
  const double t_last = out.status == ScenarioStatus::ok ? static_cast<double>(periods) * h : cl.time() - h;
  for (EntryTruth& tr : out.truth) {
    for (log::Label l : tr.labels) {
      l.t_start = std::clamp(l.t_start, 0.0, t_last);
      l.t_end = std::clamp(l.t_end, l.t_start, t_last);
      labels.push_back(l);
      ++out.label_counts[static_cast<std::size_t>(l.kind)];
    }
  }
  std::stable_sort(labels.begin(), labels.end(),
                   [](const log::Label& x, const log::Label& y) { return x.t_start < y.t_start; });

  log::Metadata meta;
  meta.name = s.name;
  meta.robot = model.calibration().robot.empty() ? "robot" : model.calibration().robot;
  meta.nominal_rate_hz = s.log_hz;
  meta.source = std::string(kScenarioGenerator) + " v" + std::to_string(kScenarioVersion) +
                " seed=" + std::to_string(s.seed) + ": " + s.name + ", " + fmtp(s.duration_s, 1) +
                " s, physics " + num(s.physics_hz) + " Hz, control " + num(s.control_hz) + " Hz";
  meta.extra["synth_generator"] = std::string(kScenarioGenerator);
  meta.extra["synth_version"] = std::to_string(kScenarioVersion);
  meta.extra["synth_seed"] = std::to_string(s.seed);
  meta.extra["synth_scenario"] = s.name;
  if (s.estimator == estimator::Method::static_model) {
    meta.extra["tau_ext_estimator"] = "static g - tau_J (in the loop, " + num(1.0 / h) + " Hz)";
  } else {
    std::string how = "momentum (in the loop, " + num(1.0 / h) + " Hz";
    if (!s.observer_gain.empty()) how += ", K " + num(s.observer_gain[0]) + (s.observer_gain.size() > 1 ? ".." : "") + " 1/s";
    if (s.inertia_scale != 1.0) how += ", inertia x" + num(s.inertia_scale);
    meta.extra["tau_ext_estimator"] = how + ")";
  }
  if (s.encoder_resolution > 0.0 || s.velocity_noise > 0.0) {
    meta.extra["sim_encoder"] = "resolution " + num(s.encoder_resolution) + " rad, velocity noise " +
                                num(s.velocity_noise) + " rad/s";
  }
  out.log = cl.finish_log(meta, labels);
  if (out.status == ScenarioStatus::ok) {
    out.message = "simulated " + fmtp(s.duration_s, 1) + " s (" + std::to_string(out.steps) +
                  " steps), " + std::to_string(out.log.size()) + " samples, " +
                  std::to_string(labels.size()) + " labels";
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

std::string ScenarioSummary::brief_report() const {
  std::string r = std::string(kScenarioGenerator) + " v" + std::to_string(kScenarioVersion) + " '" +
                  scenario.name + "' seed " + std::to_string(scenario.seed) + ": " +
                  std::string(to_string(status)) + ": " + message + "\n  labels:";
  for (int k = 0; k < log::kLabelKindCount; ++k) {
    const long long c = label_counts[static_cast<std::size_t>(k)];
    if (c > 0) r += " " + std::string(log::to_string(static_cast<log::LabelKind>(k))) + " " + std::to_string(c);
  }
  r += "\n  wall time " + fmtp(wall_s, 2) + " s (" +
       fmtp(wall_s > 0.0 ? static_cast<double>(steps) / wall_s : 0.0, 0) + " steps/s)\n";
  return r;
}

std::string ScenarioSummary::full_report() const {
  std::string r = brief_report();
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const EntryTruth& t = truth[i];
    const Entry& e = scenario.timeline[i];
    r += "  [" + std::to_string(i) + "] " + fmtp(t.t_start) + ".." + fmtp(t.t_end) + " s " +
         std::string(to_string(t.kind));
    if (t.kind == EntryKind::mode) r += " " + mode_name(e.mode);
    if (!e.where.link.empty()) r += " on " + e.where.link;
    if (t.joint > 0) r += ", receptor joint " + std::to_string(t.joint) + " (" + fmtp(t.peak_ratio, 2) + " x scale)";
    for (std::size_t p = 0; p < t.pulses.size(); ++p) {
      r += ", tap" + std::to_string(p + 1) + " " + fmtp(t.pulses[p].peak, 1) + " N/" +
           fmtp(1000.0 * t.pulses[p].duration, 0) + " ms at " + fmtp(t.pulses[p].t_peak());
    }
    if (t.kind == EntryKind::double_tap)
      r += ", interval " + fmtp(t.interval_s) + " s, ratio " + fmtp(t.second_ratio, 3);
    if (t.kind == EntryKind::obstacle)
      r += ", contact " + fmtp(t.contact_s) + " s, max force " + fmtp(t.max_force_n, 1) + " N";
    r += "\n";
  }
  return r;
}

}  // namespace dteach::sim
