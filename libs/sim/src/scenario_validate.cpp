// Scripted closed-loop scenarios, checking a Scenario against the robot model (scenario.hpp).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/sim/scenario.hpp"
#include "scenario_detail.hpp"

namespace dteach::sim {

namespace {

using detail::num;
using detail::show_draw;

/// A Draw (fixed or drawn range) with both ends finite, lo <= hi and lo > 0 (or >= 0).
void check_draw(const Validator& v, const std::string& f, const Draw& d, bool allow_zero) {
  if (!(std::isfinite(d.lo) && std::isfinite(d.hi) && (allow_zero ? d.lo >= 0.0 : d.lo > 0.0) &&
        d.lo <= d.hi))
    v.fail(f, show_draw(d),
           allow_zero ? "must be finite, >= 0, lo <= hi" : "must be finite, > 0, lo <= hi");
}

}  // namespace

void Scenario::validate(const model::RobotModel& model) const {
  const Validator c("scenario " + name + ":");
  const auto positive = [&c](const std::string& f, const Draw& d) {
    check_draw(c, f, d, false);
  };
  const auto non_negative = [&c](const std::string& f, const Draw& d) {
    check_draw(c, f, d, true);
  };
  const int dof = model.dof();
  if (!controller_calibration.empty() && !controller_params) {
    c.fail("controller", controller_calibration,
           "is not loaded (load_scenario() or load_references() reads it)");
  }
  if (realism != "none" && !realism_profile) {
    c.fail("realism", realism, "is not loaded (load_scenario() or load_references() reads it)");
  }
  if (realism_profile) {
    realism_profile->validate();
    if (realism_profile->enabled() && inertia_scale != 1.0) {
      c.fail("observer.inertia_scale", inertia_scale,
             "must be 1 with realism (the plant already differs from the observer's model)");
    }
  }
  if (!Validator::within(duration_s, above(0.0), at_most(3600.0)))
    c.fail("duration_s", duration_s, "must be in (0, 3600] s");
  c.size("initial_q", initial_q.size(), dof);
  c.in_range_each("initial_q", initial_q, unbounded(), unbounded());
  // No joint of an arm turns more than a turn from zero: such an angle is one given in degrees
  // (it ran as an "unstable" simulation, or ran at 10 rad/s into the stops). Targets just past a
  // limit stay allowed: the stops are simulated.
  const auto radians = [&c](const std::string& f, const std::vector<double>& q) {
    for (std::size_t j = 0; j < q.size(); ++j) {
      if (std::abs(q[j]) > 2.0 * std::numbers::pi) {
        c.fail(f + "[" + std::to_string(j) + "]", q[j],
               "is more than a turn (2 pi rad) from zero: angles are in rad (degrees? " +
                   num(q[j]) + " deg = " + num(q[j] * std::numbers::pi / 180.0) + " rad)");
      }
    }
  };
  radians("initial_q", initial_q);
  c.positive("rates.physics_hz", physics_hz);
  c.positive("rates.control_hz", control_hz);
  c.positive("rates.log_hz", log_hz);
  const double sub = physics_hz / control_hz;
  if (std::abs(sub - std::round(sub)) > 1e-9 * sub || std::round(sub) < 1.0)
    c.fail("rates.physics_hz", physics_hz, "must be an integer multiple of control_hz = " + num(control_hz));
  const double dec = control_hz / log_hz;
  if (std::abs(dec - std::round(dec)) > 1e-9 * dec || std::round(dec) < 1.0)
    c.fail("rates.log_hz", log_hz, "must divide control_hz = " + num(control_hz));
  c.non_negative("noise.torque_scale", torque_noise_scale);
  if (!Validator::within(encoder_resolution, at_least(0.0), at_most(0.01)))
    c.fail("noise.encoder_resolution", encoder_resolution, "must be in [0, 0.01] rad");
  if (!Validator::within(velocity_noise, at_least(0.0), at_most(1.0)))
    c.fail("noise.velocity_sd", velocity_noise, "must be in [0, 1] rad/s");
  c.positive("joint_limits.stop_stiffness", stop_stiffness);
  c.non_negative("joint_limits.stop_damping_ratio", stop_damping_ratio);
  c.positive("observer.inertia_scale", inertia_scale);
  if (!observer_gain.empty() && static_cast<int>(observer_gain.size()) != dof && observer_gain.size() != 1)
    c.fail("observer.gain", std::to_string(observer_gain.size()) + " entries", "must have dof entries or one");
  c.positive_each("observer.gain", observer_gain);
  c.size("labels.receptor_scale", receptor_scale.size(), dof);
  c.positive_each("labels.receptor_scale", receptor_scale);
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
    non_negative("timeline[" + std::to_string(i) + "].at", e.at);
    if (e.at.hi >= duration_s) {
      c.fail("timeline[" + std::to_string(i) + "].at", show_draw(e.at),
             "must be before the scenario's end (duration_s = " + num(duration_s) + ")");
    }
    if (!e.label.empty() && !log::parse_label_kind(e.label))
      c.fail(p + "label", e.label, "is not a label kind");
    switch (e.kind) {
      case EntryKind::mode:
        break;
      case EntryKind::move:
        c.size(p + "q", e.q.size(), dof);
        radians(p + "q", e.q);
        positive(p + "duration_s", e.move_s);
        break;
      case EntryKind::tap:
      case EntryKind::double_tap: {
        check_link(p + "link", e.where.link);
        if (!(e.direction.norm() > 0.0)) c.fail(p + "direction", "[0, 0, 0]", "must be non-zero");
        positive(p + "duration_s", e.tap_s);
        // A tap of no force is labelled a tap the log does not have.
        positive(p + "peak_n", e.peak_n);
        // The longest second tap [s]: its own draw, or the first's.
        const double d2 = e.second_tap_s.hi > 0.0 ? e.second_tap_s.hi : e.tap_s.hi;
        if (e.kind == EntryKind::double_tap) {
          positive(p + "interval_s", e.interval_s);
          positive(p + "second_ratio", e.second_ratio);
          non_negative(p + "second_duration_s", e.second_tap_s);
          if (e.interval_s.lo < 0.5 * (e.tap_s.hi + d2))
            c.fail(p + "interval_s", show_draw(e.interval_s), "must leave the taps apart (>= half their durations)");
        }
        const double end = e.kind == EntryKind::double_tap
                               ? e.at.hi + 0.5 * e.tap_s.hi + e.interval_s.hi + 0.5 * d2
                               : e.at.hi + e.tap_s.hi;
        if (end > duration_s) {
          c.fail("timeline[" + std::to_string(i) + "].at", show_draw(e.at),
                 "lets the " + std::string(to_string(e.kind)) + " end at up to " + num(end) +
                     " s, after the scenario's end (duration_s = " + num(duration_s) +
                     "): its label would cover force the log does not have");
        }
        break;
      }
      case EntryKind::push:
        check_link(p + "link", e.where.link);
        if (!(e.direction.norm() > 0.0)) c.fail(p + "direction", "[0, 0, 0]", "must be non-zero");
        non_negative(p + "ramp_s", e.ramp_s);
        non_negative(p + "plateau_s", e.plateau_s);
        non_negative(p + "peak_n", e.peak_n);
        c.in_range(p + "fluctuation", e.fluctuation, at_least(0.0), below(0.5));
        break;
      case EntryKind::teaching:
      case EntryKind::release: {
        check_link(p + "link", e.where.link);
        positive(p + "grip_s", e.grip_s);
        non_negative(p + "hold_s", e.hold_s);
        positive(p + "release_s", e.release_s);
        c.positive(p + "stiffness", e.stiffness);
        c.non_negative(p + "damping", e.damping);
        for (std::size_t k = 0; k < e.segment_s.size(); ++k)
          positive(p + "segment_s[" + std::to_string(k) + "]", e.segment_s[k]);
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
          c.fail(p + "stiffness", e.stiffness,
                 "must be <= " + num(0.3 * 0.25 * physics_hz * physics_hz) +
                     " N/m at this physics rate (explicit contact: omega h < 1 for 0.3 kg)");
        break;
    }
  }
}

}  // namespace dteach::sim
