// Signal generator: the force waveforms of each kind of event, drawn as episodes
// (signals_episodes.hpp; signals.hpp for the model).
#include "signals_episodes.hpp"

#include <array>
#include <limits>
#include <utility>

#include "dteach/core/units.hpp"

namespace dteach::sim::detail {

namespace {

Component half_sine(double start, double duration, std::vector<double> vec) {
  Component c;
  c.shape = Component::Shape::half_sine;
  c.a = start;
  c.b = start + duration;
  c.vec = std::move(vec);
  return c;
}

Component envelope(double a, double b, double c, double d, std::vector<double> vec) {
  Component k;
  k.shape = Component::Shape::envelope;
  k.a = a;
  k.b = b;
  k.c = c;
  k.d = d;
  k.vec = std::move(vec);
  return k;
}

/// Projection of a local contact onto the joints: +-1 on the receptor k, smaller elsewhere.
std::vector<double> gains(Rng& r, const Ctx& c, int k, double sgn) {
  std::vector<double> g(static_cast<std::size_t>(c.dof));
  for (int j = 0; j < c.dof; ++j) {
    g[static_cast<std::size_t>(j)] =
        j == k ? sgn : r.uniform(-c.o.tap.cross_gain_max, c.o.tap.cross_gain_max);
  }
  return g;
}

/// Torque of a pattern of `ratio` times joint_scale on the receptor, projected by `g` [Nm].
std::vector<double> pattern(const Ctx& c, const std::vector<double>& g, double ratio) {
  std::vector<double> v(g.size());
  for (std::size_t j = 0; j < g.size(); ++j) v[j] = ratio * c.scale[j] * g[j];
  return v;
}

/// A random teaching direction with amplitude `force` [Nm] on a joint of the largest scale;
/// smaller joints get proportionally less (shorter lever arms), so all joints move alike.
/// Joints that strayed from home get the sign that brings them back (Ctx::homing).
std::vector<double> teach_vec(Rng& r, const Ctx& c, double force) {
  std::vector<double> e(static_cast<std::size_t>(c.dof));
  double m = 0.0;
  for (std::size_t j = 0; j < e.size(); ++j) {
    double x = r.uniform(-1.0, 1.0);
    if (c.homing[j] != 0.0) x = c.homing[j] * std::abs(x);
    e[j] = x;
    m = std::max(m, std::abs(x));
  }
  if (m < 1e-9) {
    e[0] = 1.0;
    m = 1.0;
  }
  for (std::size_t j = 0; j < e.size(); ++j) e[j] = force * (c.scale[j] / c.scale_max) * e[j] / m;
  return e;
}

/// Smallest integral of ||dq|| over a window of s inside [from, to] of the event, integrated on a
/// fine uniform grid [deg].
double min_motion_deg(const Episode& ep, const Ctx& c, double from, double to) {
  const double h = 1.0 / std::max(kCheckRateHz, c.o.rate_hz);
  const auto n = static_cast<std::size_t>(std::ceil(ep.length / h)) + 1;
  const auto dof = static_cast<std::size_t>(c.dof);
  std::vector<double> v(dof, 0.0), f0(dof, 0.0), f1(dof, 0.0);
  std::vector<double> prefix(n, 0.0);  // integral of ||v|| from 0 to grid point i [rad]
  eval(ep, 0.0, true, f0);
  for (std::size_t i = 1; i < n; ++i) {
    const double t = static_cast<double>(i) * h;
    eval(ep, t, true, f1);
    admit(v, f0, f1, h, c);
    double nv = 0.0;
    for (double x : v) nv += x * x;
    prefix[i] = prefix[i - 1] + std::sqrt(nv) * velocity_fade(t, ep.length) * h;
    std::swap(f0, f1);
  }
  const auto w = static_cast<std::size_t>(std::llround(kWindowS / h));
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = w; i < n; ++i) {
    const double t = static_cast<double>(i) * h;
    if (t - kWindowS < from - 1e-12 || t > to) continue;
    best = std::min(best, prefix[i] - prefix[i - w]);
  }
  return units::rad_to_deg(best);
}

/// The force-free preamble before a tap: move, decelerate to rest, release, wait.
/// Returns the time of the first tap.
double add_stop_preamble(Rng& r, const Ctx& c, Episode& ep) {
  const StopOptions& so = c.o.stop;
  const double force = draw(r, so.force_nm);
  const double ramp = draw(r, so.ramp_s);
  const double cruise = draw(r, so.cruise_s);
  const double stop = draw(r, so.stop_s);
  const double settle = draw(r, so.settle_s);
  const double force_end = ramp + cruise + stop;
  ep.comps.push_back(envelope(0.0, ramp, ramp + cruise, force_end, teach_vec(r, c, force)));
  ep.truth.labels.push_back({log::LabelKind::teaching, 0.0, force_end, 0});
  ep.truth.force_nm = force;
  ep.truth.ramp_up_s = ramp;
  ep.truth.plateau_s = cruise;
  ep.truth.ramp_down_s = stop;
  ep.truth.settle_s = settle;
  return force_end + settle;
}

}  // namespace

/// Joint displacement a force-free event causes [rad]: from rest to rest the admittance gives
/// D dq = integral of the human force exactly (the inertia term integrates to zero).
std::vector<double> displacement(const Episode& ep, const Ctx& c) {
  const double h = 1.0 / kCheckRateHz;
  const auto n = static_cast<std::size_t>(std::ceil(ep.length / h));
  const auto dof = static_cast<std::size_t>(c.dof);
  std::vector<double> f(dof), sum(dof, 0.0);
  for (std::size_t i = 1; i < n; ++i) {
    eval(ep, static_cast<double>(i) * h, true, f);
    for (std::size_t j = 0; j < dof; ++j) sum[j] += f[j] * h;
  }
  for (std::size_t j = 0; j < dof; ++j) sum[j] /= c.damping[j];
  return sum;
}

Episode draw_taps(Rng& r, const Ctx& c, int taps, log::BehaviorState state, bool fast) {
  const TapOptions& to = c.o.tap;
  Episode ep;
  ep.force_free = state == log::BehaviorState::force_free;
  ep.toggles = taps == 2 && !fast;
  EventTruth& tr = ep.truth;
  // Two taps inside t1 are no double tap for Algorithm 1 (its second peak comes too early), and
  // pseudo_double_tap is the label kind the scorer and the tuner count as a look-alike negative.
  tr.kind = fast ? log::LabelKind::pseudo_double_tap
                 : (taps == 2 ? log::LabelKind::double_tap : log::LabelKind::single_tap);
  tr.fast_taps = fast;
  tr.state = state;
  tr.attempts = 1;
  const double t_tap = ep.force_free ? add_stop_preamble(r, c, ep) : 0.0;

  const int k = static_cast<int>(r.below(static_cast<std::uint64_t>(c.dof)));
  const double sgn = r.sign();
  tr.gains = gains(r, c, k, sgn);
  tr.joint = k + 1;
  if (to.resonance_per_log) {
    tr.resonance_hz = c.log_resonance_hz;
    tr.damping_ratio = c.log_damping_ratio;
  } else {
    tr.resonance_hz = draw(r, to.resonance_hz);
    tr.damping_ratio = draw(r, to.damping_ratio);
  }
  tr.rebound = draw(r, to.rebound);
  const double wn = kTwoPi * tr.resonance_hz;
  const double sigma = tr.damping_ratio * wn;
  const double omega = wn * std::sqrt(1.0 - tr.damping_ratio * tr.damping_ratio);

  struct Tap {
    double start, duration, ratio;
  };
  std::vector<Tap> list;
  const double d1 = draw(r, to.duration_s);
  const double r1 = draw(r, to.peak_ratio);
  list.push_back({t_tap, d1, r1});
  if (taps == 2) {
    tr.interval_s = fast ? draw(r, to.fast_interval) : draw(r, to.interval);
    tr.amplitude_ratio = draw(r, to.second_ratio);
    const double d2 = draw(r, to.duration_s);
    list.push_back({t_tap + 0.5 * d1 + tr.interval_s - 0.5 * d2, d2, r1 * tr.amplitude_ratio});
  }
  const double last_end = list.back().start + list.back().duration;
  const double tail = std::log(1.0 / to.tail_cutoff) / sigma;
  const double res_end = last_end + tail;
  const double fade = std::min(0.1, 0.5 * tail);
  for (const Tap& tap : list) {
    const auto vec = pattern(c, tr.gains, tap.ratio);
    ep.comps.push_back(half_sine(tap.start, tap.duration, vec));
    // Linear structure: each tap rings with the same mode, scaled by its own amplitude.
    Component res;
    res.shape = Component::Shape::resonance;
    res.a = tap.start + tap.duration;
    res.c = res_end - fade;
    res.d = res_end;
    res.sigma = sigma;
    res.omega = omega;
    res.human = false;
    res.vec = pattern(c, tr.gains, tap.ratio * tr.rebound);
    ep.comps.push_back(std::move(res));
    const double amp = sgn * tap.ratio * c.scale[static_cast<std::size_t>(k)];
    tr.pulses.push_back({tap.start, tap.start + 0.5 * tap.duration, tap.duration, amp});
  }
  tr.labels.push_back({tr.kind, t_tap, res_end, tr.joint});
  ep.length = ep.force_free ? std::max(res_end, last_end + c.decay) : res_end;
  return ep;
}

Episode draw_push(Rng& r, const Ctx& c) {
  const PushOptions& po = c.o.push;
  Episode ep;
  EventTruth& tr = ep.truth;
  tr.kind = log::LabelKind::push;
  tr.state = log::BehaviorState::locked;
  tr.attempts = 1;
  const int k = static_cast<int>(r.below(static_cast<std::uint64_t>(c.dof)));
  const double sgn = r.sign();
  tr.joint = k + 1;
  tr.gains = gains(r, c, k, sgn);
  const double ratio = draw(r, po.peak_ratio);
  tr.ramp_up_s = draw(r, po.ramp_s);
  tr.plateau_s = draw(r, po.plateau_s);
  tr.ramp_down_s = draw(r, po.ramp_s);
  tr.force_nm = sgn * ratio * c.scale[static_cast<std::size_t>(k)];
  const double length = tr.ramp_up_s + tr.plateau_s + tr.ramp_down_s;
  Component k1 =
      envelope(0.0, tr.ramp_up_s, tr.ramp_up_s + tr.plateau_s, length, pattern(c, tr.gains, ratio));
  k1.linear = true;
  // A hand never pushes perfectly steadily: three slow (physiological 0.5-4 Hz) fluctuations
  // whose amplitudes add up to `fluctuation`.
  std::array<double, 3> w{};
  double sum = 0.0;
  for (auto& x : w) sum += (x = r.uniform(0.2, 1.0));
  for (double x : w) {
    k1.wobble.push_back({po.fluctuation * x / sum, r.uniform(0.5, 4.0), r.uniform(0.0, kTwoPi)});
  }
  ep.comps.push_back(std::move(k1));
  tr.labels.push_back({log::LabelKind::push, 0.0, length, tr.joint});
  ep.length = length;
  return ep;
}

Episode draw_teaching(Rng& r, const Ctx& c) {
  const TeachingOptions& to = c.o.teaching;
  Episode ep;
  ep.force_free = true;
  EventTruth& tr = ep.truth;
  tr.kind = log::LabelKind::teaching;
  tr.state = log::BehaviorState::force_free;
  tr.attempts = 1;
  const double length = draw(r, to.duration_s);
  const double ramp = draw(r, to.ramp_s);
  tr.force_nm = draw(r, to.force_nm);
  tr.ramp_up_s = ramp;
  tr.plateau_s = length;
  tr.ramp_down_s = ramp;
  // A steady direction plus a slowly turning one: the hand guides the arm along a curve.
  const double steady = r.uniform(0.4, 0.8);
  ep.comps.push_back(
      envelope(0.0, ramp, length - ramp, length, teach_vec(r, c, tr.force_nm * steady)));
  Component turn =
      envelope(0.0, ramp, length - ramp, length, teach_vec(r, c, tr.force_nm * (1.0 - steady)));
  turn.carrier = true;
  turn.carrier_hz = draw(r, to.modulation_hz);
  turn.carrier_phase = r.uniform(0.0, kTwoPi);
  ep.comps.push_back(std::move(turn));
  tr.labels.push_back({log::LabelKind::teaching, 0.0, length, 0});
  ep.length = length + c.decay;
  return ep;
}

Episode draw_pseudo(Rng& r, const Ctx& c) {
  const PseudoOptions& po = c.o.pseudo;
  for (int attempt = 1; attempt <= kMaxPseudoAttempts; ++attempt) {
    Episode ep;
    ep.force_free = true;
    EventTruth& tr = ep.truth;
    tr.kind = log::LabelKind::pseudo_double_tap;
    tr.state = log::BehaviorState::force_free;
    tr.attempts = attempt;
    tr.force_nm = draw(r, po.force_nm);
    tr.ramp_up_s = draw(r, po.ramp_s);
    const double cruise1 = draw(r, po.cruise_s);
    const double cruise2 = draw(r, po.cruise_s);
    tr.ramp_down_s = draw(r, po.ramp_s);
    tr.plateau_s = cruise1 + cruise2;
    const double d1 = draw(r, po.hump_duration_s);
    const double d2 = draw(r, po.hump_duration_s);
    tr.interval_s = draw(r, po.interval_s);
    const double r1 = draw(r, po.peak_ratio);
    tr.amplitude_ratio = draw(r, po.second_ratio);
    const int k = static_cast<int>(r.below(static_cast<std::uint64_t>(c.dof)));
    const auto ku = static_cast<std::size_t>(k);
    tr.joint = k + 1;
    const auto before = teach_vec(r, c, tr.force_nm);
    // The first hump pushes along the current motion of joint k, the second pulls against it.
    const double sgn = before[ku] < 0.0 ? -1.0 : 1.0;
    tr.gains = gains(r, c, k, sgn);

    const double h1 = tr.ramp_up_s + cruise1;  // first hump start
    const double p1 = h1 + 0.5 * d1;
    const double p2 = p1 + tr.interval_s;
    const double h2 = p2 - 0.5 * d2;
    const double h2_end = p2 + 0.5 * d2;
    const double force_end = h2_end + cruise2 + tr.ramp_down_s;
    // The human reverses joint k's direction while the other joints keep going: the cruise
    // force blends from `before` to `after` between the two hump peaks.
    auto after = before;
    after[ku] = -after[ku];
    ep.comps.push_back(envelope(0.0, tr.ramp_up_s, p1, p2, before));
    ep.comps.push_back(envelope(p1, p2, force_end - tr.ramp_down_s, force_end, after));
    ep.comps.push_back(half_sine(h1, d1, pattern(c, tr.gains, r1)));
    ep.comps.push_back(half_sine(h2, d2, pattern(c, tr.gains, -r1 * tr.amplitude_ratio)));
    const double scale_k = c.scale[ku];
    tr.pulses.push_back({h1, p1, d1, sgn * r1 * scale_k});
    tr.pulses.push_back({h2, p2, d2, -sgn * r1 * tr.amplitude_ratio * scale_k});

    const double core_start = h1 - kPseudoMargin;
    const double core_end = h2_end + kPseudoMargin;
    tr.labels.push_back({log::LabelKind::teaching, 0.0, core_start - c.label_gap, 0});
    tr.labels.push_back({log::LabelKind::pseudo_double_tap, core_start, core_end, tr.joint});
    tr.labels.push_back({log::LabelKind::teaching, core_end + c.label_gap, force_end, 0});
    ep.length = force_end + c.decay;
    tr.min_motion_deg = min_motion_deg(ep, c, core_start, core_end);
    if (tr.min_motion_deg >= po.min_motion_deg) return ep;
  }
  throw Infeasible{"no pseudo double tap with pseudo.min_motion_deg >= " + fmt(po.min_motion_deg) +
                   " deg in " + std::to_string(kMaxPseudoAttempts) +
                   " draws: raise pseudo.force_nm or lower pseudo.min_motion_deg"};
}

}  // namespace dteach::sim::detail
