// Force laws of the physical interactions (see interactions.hpp).
#include "dteach/sim/interactions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace dteach::sim {

namespace {

Eigen::Vector3d unit(const Eigen::Vector3d& d) {
  const double n = d.norm();
  return n > 0.0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}
}  // namespace

double minimum_jerk(double u) noexcept {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

double minimum_jerk_rate(double u) noexcept {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u);
}

// ------------------------------------------------------------------------------------ tap

TapLaw::TapLaw(std::vector<TapPulse> pulses, const Eigen::Vector3d& direction)
    : pulses_(std::move(pulses)), dir_(unit(direction)) {}

Eigen::Vector3d TapLaw::force(double t, const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept {
  double f = 0.0;
  for (const TapPulse& p : pulses_) {
    if (t > p.t_start && t < p.t_end()) f += p.peak * std::sin(std::numbers::pi * (t - p.t_start) / p.duration);
  }
  return f * dir_;
}

// ----------------------------------------------------------------------------------- push

double PushProfile::value(double t) const noexcept {
  const double s = t - t_start;
  if (s <= 0.0 || s >= ramp_up + plateau + ramp_down) return 0.0;
  double shape = 1.0;
  if (s < ramp_up) {
    shape = s / ramp_up;
  } else if (s > ramp_up + plateau) {
    shape = (ramp_up + plateau + ramp_down - s) / ramp_down;
  }
  return peak * shape * (1.0 + fluctuation * std::sin(2.0 * std::numbers::pi * fluctuation_hz * s + phase));
}

PushLaw::PushLaw(PushProfile profile, const Eigen::Vector3d& direction)
    : p_(profile), dir_(unit(direction)) {}

Eigen::Vector3d PushLaw::force(double t, const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept {
  return p_.value(t) * dir_;
}

// ----------------------------------------------------------------------------------- hand

double HandPlan::t_stop() const noexcept {
  double t = t_move;
  for (double s : segment_s) t += s;
  return t;
}
double HandPlan::t_release() const noexcept { return t_stop() + hold_s; }
double HandPlan::t_end() const noexcept { return t_release() + release_s; }

HandLaw::HandLaw(HandPlan plan) : plan_(std::move(plan)) {
  double t = plan_.t_move;
  for (double s : plan_.segment_s) {
    seg_start_.push_back(t);
    t += s;
  }
  // Direction of the path where each reversal starts (the chord of the segment it falls in).
  for (const Reversal& r : plan_.reversals) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < seg_start_.size(); ++i) {
      if (r.t_start >= seg_start_[i] && r.t_start < seg_start_[i] + plan_.segment_s[i]) {
        const Eigen::Vector3d from = i == 0 ? Eigen::Vector3d::Zero() : plan_.waypoints[i - 1];
        d = unit(plan_.waypoints[i] - from);
      }
    }
    rev_dir_.push_back(d);
  }
}

void HandLaw::begin(const Eigen::Vector3d& x0) noexcept {
  x0_ = x0;
  begun_ = true;
}

double HandLaw::grip(double t) const noexcept {
  if (t <= plan_.t_grip) return 0.0;
  const double close = std::min(1.0, (t - plan_.t_grip) / plan_.grip_s);
  const double tr = plan_.t_release();
  if (t <= tr) return close;
  return close * std::max(0.0, 1.0 - (t - tr) / plan_.release_s);
}

void HandLaw::target(double t, Eigen::Vector3d& x, Eigen::Vector3d& v) const noexcept {
  x = x0_;
  v.setZero();
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < seg_start_.size(); ++i) {
    const Eigen::Vector3d& to = plan_.waypoints[i];
    const double d = plan_.segment_s[i];
    const double u = (t - seg_start_[i]) / d;
    if (u >= 1.0) {
      from = to;
      continue;
    }
    if (u > 0.0) {
      x = x0_ + from + (to - from) * minimum_jerk(u);
      v = (to - from) * (minimum_jerk_rate(u) / d);
      break;
    }
    x = x0_ + from;
    break;
  }
  if (t >= plan_.t_stop()) x = x0_ + from;
  for (std::size_t k = 0; k < plan_.reversals.size(); ++k) {
    const Reversal& r = plan_.reversals[k];
    const double s = (t - r.t_start) / r.duration;
    if (s <= 0.0 || s >= 1.0) continue;
    const double b = std::sin(std::numbers::pi * s);
    x -= r.amplitude * b * b * rev_dir_[k];
    v -= r.amplitude * (2.0 * std::numbers::pi / r.duration) * b * std::cos(std::numbers::pi * s) * rev_dir_[k];
  }
}

Eigen::Vector3d HandLaw::force(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v) const noexcept {
  if (!begun_) return Eigen::Vector3d::Zero();
  const double g = grip(t);
  if (g <= 0.0) return Eigen::Vector3d::Zero();
  Eigen::Vector3d xt, vt;
  target(t, xt, vt);
  return g * (plan_.stiffness * (xt - x) + plan_.damping * (vt - v));
}

// ------------------------------------------------------------------------------- obstacle

double ObstacleSpec::depth(const Eigen::Vector3d& x, Eigen::Vector3d& n) const noexcept {
  if (shape == ObstacleShape::plane) {
    n = normal;
    return -(x - origin).dot(normal);
  }
  const Eigen::Vector3d r = x - origin;
  const double d = r.norm();
  n = d > 0.0 ? Eigen::Vector3d(r / d) : Eigen::Vector3d::UnitZ();
  return radius - d;
}

ObstacleLaw::ObstacleLaw(ObstacleSpec spec) : s_(std::move(spec)) { s_.normal = unit(s_.normal); }

Eigen::Vector3d ObstacleLaw::force(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v) const noexcept {
  if (t < s_.t_appear || t >= s_.t_vanish) return Eigen::Vector3d::Zero();
  Eigen::Vector3d n;
  const double depth = s_.depth(x, n);
  if (depth <= 0.0) return Eigen::Vector3d::Zero();
  const double f = s_.stiffness * depth - s_.damping * v.dot(n);  // d(depth)/dt = -v . n
  return std::max(0.0, f) * n;
}

}  // namespace dteach::sim
