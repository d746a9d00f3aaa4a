// Scripted closed-loop scenarios, checking a Scenario against the robot model (scenario.hpp).
#include <algorithm>
#include <cmath>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/sim/scenario.hpp"
#include "scenario_detail.hpp"

namespace dteach::sim {

namespace {

using detail::num;
using detail::show;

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

}  // namespace

void Scenario::validate(const model::RobotModel& model) const {
  const Checker c(*this);
  const int dof = model.dof();
  if (!controller_calibration.empty() && !controller_params) {
    c.fail("controller", controller_calibration,
           "is not loaded (load_scenario() or load_references() reads it)");
  }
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

}  // namespace dteach::sim
