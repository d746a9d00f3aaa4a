// Scripted closed-loop scenarios, reading (see scenario.hpp and docs/simulator.md): the YAML
// text into a Scenario, and the files it names into the Scenario, so that a run reads none.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/sim/scenario.hpp"
#include "scenario_detail.hpp"

namespace dteach::sim {

namespace {

using detail::show_draw;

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
    const std::optional<double> v = parse_finite(s);
    if (!v) fail("'" + display_value(s) + "' is not a finite number");
    return *v;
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
    if (d.lo > d.hi) fail("range " + show_draw(d) + ": lo must be <= hi");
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

Scenario parse_scenario(std::string_view yaml_text, std::string_view origin_view) {
  const std::string origin(origin_view);
  const Node r(yaml::parse(yaml_text, origin), "", &origin);
  r.only({"name", "description", "seed", "duration_s", "initial_q", "rates", "noise", "observer",
          "joint_limits", "controller", "realism", "labels", "timeline"});
  Scenario s;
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
  if (auto n = r.get("realism")) {
    s.realism = n->text();
    if (s.realism.empty()) n->fail("expected none, panda or a realism file");
  }
  s.realism_profile.reset();
  if (s.realism == "none" || s.realism == "panda") s.realism_profile = load_realism(s.realism);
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

namespace {

void load_controller(Scenario& s, const std::filesystem::path& base_dir) {
  s.controller_path.clear();
  s.controller_params.reset();
  if (s.controller_calibration.empty()) return;
  const std::filesystem::path p(s.controller_calibration);
  s.controller_path = p.is_relative() ? base_dir / p : p;
  s.controller_params = controller::load_params(s.controller_path);
}

}  // namespace

void load_references(Scenario& s, const std::filesystem::path& base_dir) {
  s.realism_path.clear();
  if (s.realism == "none" || s.realism == "panda") {
    s.realism_profile = load_realism(s.realism);
  } else {
    const std::filesystem::path p(s.realism);
    s.realism_path = p.is_relative() ? base_dir / p : p;
    s.realism_profile = load_realism(s.realism_path.string());
  }
  load_controller(s, base_dir);
}

Scenario load_scenario(const std::filesystem::path& file) {
  Scenario s = parse_scenario(read_text_file(file, "scenario file"), file.string());
  load_references(s, file.parent_path());
  return s;
}

Scenario load_scenario(const std::filesystem::path& file, std::string name,
                       RealismProfile realism) {
  Scenario s = parse_scenario(read_text_file(file, "scenario file"), file.string());
  s.realism = std::move(name);
  s.realism_profile = std::move(realism);
  s.realism_path.clear();
  load_controller(s, file.parent_path());
  return s;
}

std::filesystem::path controller_file(const Scenario& s) { return s.controller_path; }

}  // namespace dteach::sim
