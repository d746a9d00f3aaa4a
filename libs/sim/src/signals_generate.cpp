// Signal generator: waveforms, episodes and the labelled logs (signals.hpp for the model).
#include "dteach/sim/signals.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/units.hpp"
#include "signals_detail.hpp"

namespace dteach::sim {

using namespace detail;  // NOLINT(google-build-using-namespace): the files' private header

// ------------------------------------------------------------------------------------ waveforms

namespace {

/// Smooth 0 -> 1 over x in [0, 1] (raised cosine), so forces start and end without kinks.
double rise(double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return 0.5 - 0.5 * std::cos(kPi * x);
}

struct Wobble {
  double amp = 0.0;    ///< [-]
  double hz = 0.0;     ///< [Hz]
  double phase = 0.0;  ///< [rad]
};

/// A scalar waveform times a per-joint torque vector; an event's force is a sum of these.
/// Times are relative to the event's start [s].
struct Component {
  enum class Shape : std::uint8_t {
    half_sine,  ///< sin(pi (t - a) / (b - a)) on [a, b]
    resonance,  ///< -exp(-sigma x) sin(omega x), x = t - a, faded out over [c, d]
    envelope,   ///< 0 -> 1 over [a, b], 1 until c, 1 -> 0 over [c, d]; optional carrier/wobble
  };
  Shape shape = Shape::envelope;
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  bool linear = false;   ///< envelope with linear ramps (a trapezoid) instead of cosine
  double sigma = 0.0;    ///< resonance decay rate [1/s]
  double omega = 0.0;    ///< resonance damped angular frequency [rad/s]
  bool carrier = false;  ///< envelope * cos(2 pi carrier_hz (t - a) + carrier_phase)
  double carrier_hz = 0.0, carrier_phase = 0.0;
  std::vector<Wobble> wobble;  ///< envelope * (1 + sum amp sin(2 pi hz (t - a) + phase))
  /// Human force (moves a force-free robot) rather than the structure's own vibration.
  bool human = true;
  std::vector<double> vec;  ///< per-joint torque at waveform value 1 [Nm]

  [[nodiscard]] double end() const noexcept { return shape == Shape::half_sine ? b : d; }

  [[nodiscard]] double value(double t) const noexcept {
    switch (shape) {
      case Shape::half_sine:
        if (t <= a || t >= b) return 0.0;
        return std::sin(kPi * (t - a) / (b - a));
      case Shape::resonance: {
        if (t <= a || t >= d) return 0.0;
        const double x = t - a;
        double w = -std::exp(-sigma * x) * std::sin(omega * x);
        if (t > c) w *= 0.5 + 0.5 * std::cos(kPi * (t - c) / (d - c));
        return w;
      }
      case Shape::envelope: {
        if (t <= a || t >= d) return 0.0;
        double e = 1.0;
        if (t < b) {
          const double x = (t - a) / (b - a);
          e = linear ? x : rise(x);
        } else if (t > c) {
          const double x = (t - c) / (d - c);
          e = linear ? 1.0 - x : 1.0 - rise(x);
        }
        if (carrier) e *= std::cos(kTwoPi * carrier_hz * (t - a) + carrier_phase);
        if (!wobble.empty()) {
          double m = 1.0;
          for (const auto& w : wobble) m += w.amp * std::sin(kTwoPi * w.hz * (t - a) + w.phase);
          e *= m;
        }
        return e;
      }
    }
    return 0.0;
  }
};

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

/// One event before placement: components, labels and truth in event-relative time.
struct Episode {
  EventTruth truth;
  std::vector<Component> comps;
  double length = 0.0;      ///< [s]
  bool force_free = false;  ///< the robot moves under the human force (admittance)
  bool toggles = false;     ///< a double tap: the state flips after the episode
};

/// Quantities derived once per log from the options.
struct Ctx {
  const SignalOptions& o;
  int dof;
  std::vector<double> scale;
  double scale_max;
  std::vector<double> damping;  ///< D_j [Nm s/rad]
  double tau_c;                 ///< admittance time constant M/D [s]
  double decay;                 ///< force-free settling time after the last human force [s]
  double label_gap;             ///< separation of adjacent labels of one event [s]
  /// Per joint -1, 0 or +1: the sign teaching directions must have to bring the arm back home
  /// (0 = free). Updated by the planner as force-free events move the arm.
  std::vector<double> homing;

  explicit Ctx(const SignalOptions& options)
      : o(options),
        dof(options.dof),
        scale(options.joint_scale),
        scale_max(*std::max_element(options.joint_scale.begin(), options.joint_scale.end())),
        tau_c(options.motion.time_constant_s),
        decay(kDecayConstants * options.motion.time_constant_s),
        label_gap(0.5 / options.rate_hz),
        homing(static_cast<std::size_t>(options.dof), 0.0) {
    for (double s : scale) damping.push_back(options.motion.damping_per_scale * s);
  }
};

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

/// Sum of the components' torques at event time t into out[dof] (human forces only if asked).
void eval(const Episode& ep, double t, bool human_only, std::span<double> out) {
  std::fill(out.begin(), out.end(), 0.0);
  for (const auto& k : ep.comps) {
    if (human_only && !k.human) continue;
    if (t <= k.a || t >= k.end()) continue;
    const double w = k.value(t);
    if (w == 0.0) continue;
    for (std::size_t j = 0; j < out.size(); ++j) out[j] += w * k.vec[j];
  }
}

/// One step of the per-joint admittance M dv/dt + D v = f with the force averaged over the step;
/// exact for a force constant over the step, and stable for any dt.
void admit(std::span<double> v, std::span<const double> f0, std::span<const double> f1, double dt,
           const Ctx& c) {
  const double alpha = std::exp(-dt / c.tau_c);
  for (std::size_t j = 0; j < v.size(); ++j) {
    v[j] = alpha * v[j] + (1.0 - alpha) * 0.5 * (f0[j] + f1[j]) / c.damping[j];
  }
}

/// Fades a force-free episode's velocity to exactly zero over its last part, so a stretch
/// between events is perfectly still (what is left by then is e^-6 of the speed).
double velocity_fade(double t, double length) {
  const double w = std::min(0.1, 0.5 * length);
  if (t <= length - w) return 1.0;
  if (t >= length) return 0.0;
  return 0.5 + 0.5 * std::cos(kPi * (t - (length - w)) / w);
}

struct Infeasible {
  std::string what;
};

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

Episode draw_taps(Rng& r, const Ctx& c, int taps, log::BehaviorState state) {
  const TapOptions& to = c.o.tap;
  Episode ep;
  ep.force_free = state == log::BehaviorState::force_free;
  ep.toggles = taps == 2;
  EventTruth& tr = ep.truth;
  tr.kind = taps == 2 ? log::LabelKind::double_tap : log::LabelKind::single_tap;
  tr.state = state;
  tr.attempts = 1;
  const double t_tap = ep.force_free ? add_stop_preamble(r, c, ep) : 0.0;

  const int k = static_cast<int>(r.below(static_cast<std::uint64_t>(c.dof)));
  const double sgn = r.sign();
  tr.gains = gains(r, c, k, sgn);
  tr.joint = k + 1;
  tr.resonance_hz = draw(r, to.resonance_hz);
  tr.damping_ratio = draw(r, to.damping_ratio);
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
    tr.interval_s = draw(r, to.interval);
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

enum class Kind : std::uint8_t { double_tap, single_tap, pseudo, push, teaching };

/// The order of events: stretch i (0-based) is locked when i is even, force_free when odd, and
/// every stretch but the last ends with the double tap that switches to the next one.
std::vector<Kind> plan_sequence(Rng& r, const EventCounts& n) {
  const int stretches = n.double_tap + 1;
  std::vector<std::vector<Kind>> s(static_cast<std::size_t>(stretches));
  const auto n_locked = static_cast<std::uint64_t>((stretches + 1) / 2);
  const auto n_free = static_cast<std::uint64_t>(stretches / 2);
  auto put = [&](Kind k, int count, bool only_locked, bool only_free) {
    for (int i = 0; i < count; ++i) {
      std::uint64_t idx = 0;
      if (only_locked) {
        idx = 2 * r.below(n_locked);
      } else if (only_free) {
        idx = 2 * r.below(n_free) + 1;
      } else {
        idx = r.below(static_cast<std::uint64_t>(stretches));
      }
      s[idx].push_back(k);
    }
  };
  put(Kind::push, n.push, true, false);
  put(Kind::teaching, n.teaching, false, true);
  put(Kind::pseudo, n.pseudo_double_tap, false, true);
  put(Kind::single_tap, n.single_tap, false, false);
  std::vector<Kind> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    auto& v = s[i];
    for (std::size_t j = v.size(); j > 1; --j) std::swap(v[j - 1], v[r.below(j)]);  // Fisher-Yates
    out.insert(out.end(), v.begin(), v.end());
    if (i + 1 < s.size()) out.push_back(Kind::double_tap);
  }
  return out;
}

void shift(EventTruth& tr, double t0) {
  tr.t_start += t0;
  tr.t_end += t0;
  for (auto& l : tr.labels) {
    l.t_start += t0;
    l.t_end += t0;
  }
  for (auto& p : tr.pulses) {
    p.t_start += t0;
    p.t_peak += t0;
  }
}

std::string log_name(int index, int logs) {
  const int width = std::max(3, static_cast<int>(std::to_string(std::max(logs - 1, 0)).size()));
  std::string s = std::to_string(index);
  return "signals_" +
         std::string(static_cast<std::size_t>(std::max(0, width - static_cast<int>(s.size()))),
                     '0') +
         s;
}


struct Generated {
  log::JointLog log;
  LogTruth truth;
};

Generated generate_log(const SignalOptions& o, int index) {
  Ctx c(o);
  const auto idx = static_cast<std::uint64_t>(index);
  const log::Index n = o.samples_per_log();
  const auto dof = static_cast<log::Index>(o.dof);
  const auto udof = static_cast<std::size_t>(o.dof);

  Generated g;
  log::JointLog& lg = g.log;
  lg.layout.dof = o.dof;
  lg.layout.set_channel(log::Channel::tau_ext, true);
  lg.layout.set_channel(log::Channel::tau_ext_true, o.write_tau_ext_true);
  lg.layout.has_state = true;
  lg.samples.resize(lg.layout, n);
  Eigen::VectorXd& t = lg.samples.t;

  // Timestamps: each displaced behind its grid point by up to jitter / rate, so dt stays within
  // +-jitter of nominal, t is strictly increasing (jitter < 1) and never drifts.
  Rng rj = Rng::stream(o.seed, idx, kStreamJitter);
  for (log::Index i = 0; i < n; ++i) {
    t[i] = (static_cast<double>(i) + o.jitter * rj.uniform()) / o.rate_hz;
  }

  // Initial pose (own stream, drawn first: the planner steers teaching back towards home).
  Rng rq = Rng::stream(o.seed, idx, kStreamPose);
  for (int j = 0; j < o.dof; ++j) {
    g.truth.q0.push_back(joint_entry(o.motion.home_pose, j) +
                         rq.uniform(-o.motion.pose_spread_rad, o.motion.pose_spread_rad));
  }
  std::vector<double> q_est = g.truth.q0;

  // Plan and draw every event in order, then spread the spare time over the gaps.
  Rng rp = Rng::stream(o.seed, idx, kStreamPlan);
  g.truth.counts = o.counts();
  const std::vector<Kind> seq = plan_sequence(rp, g.truth.counts);
  std::vector<Episode> eps;
  eps.reserve(seq.size());
  bool force_free = false;
  for (Kind k : seq) {
    const log::BehaviorState st =
        force_free ? log::BehaviorState::force_free : log::BehaviorState::locked;
    for (std::size_t j = 0; j < udof; ++j) {
      const double off = q_est[j] - joint_entry(o.motion.home_pose, static_cast<int>(j));
      c.homing[j] = off > kWorkspaceRad ? -1.0 : (off < -kWorkspaceRad ? 1.0 : 0.0);
    }
    switch (k) {
      case Kind::double_tap:
        eps.push_back(draw_taps(rp, c, 2, st));
        break;
      case Kind::single_tap:
        eps.push_back(draw_taps(rp, c, 1, st));
        break;
      case Kind::pseudo:
        eps.push_back(draw_pseudo(rp, c));
        break;
      case Kind::push:
        eps.push_back(draw_push(rp, c));
        break;
      case Kind::teaching:
        eps.push_back(draw_teaching(rp, c));
        break;
    }
    if (eps.back().force_free) {
      const auto dq_event = displacement(eps.back(), c);
      for (std::size_t j = 0; j < udof; ++j) q_est[j] += dq_event[j];
    }
    if (eps.back().toggles) force_free = !force_free;
  }
  const double t_avail = static_cast<double>(n - 1) / o.rate_hz;
  double busy = o.lead_in_s + static_cast<double>(eps.size()) * o.min_gap_s;
  for (const auto& e : eps) busy += e.length;
  const double slack = std::max(0.0, t_avail - busy);
  // Uniform spacings of sorted uniforms: a uniformly random split of the slack into gaps.
  std::vector<double> cuts(eps.size());
  for (auto& x : cuts) x = rp.uniform();
  std::sort(cuts.begin(), cuts.end());
  double cursor = o.lead_in_s + slack * (cuts.empty() ? 0.0 : cuts[0]);
  std::vector<double> starts;
  for (std::size_t i = 0; i < eps.size(); ++i) {
    starts.push_back(cursor);
    const double next_cut = i + 1 < cuts.size() ? cuts[i + 1] : 1.0;
    cursor += eps[i].length + o.min_gap_s + slack * (next_cut - cuts[i]);
  }

  // Render the noiseless signals.
  SampleMatrix tau = SampleMatrix::Zero(n, dof);
  SampleMatrix dq = SampleMatrix::Zero(n, dof);
  std::vector<double> row(udof), f0(udof), f1(udof), v(udof);
  for (std::size_t e = 0; e < eps.size(); ++e) {
    const Episode& ep = eps[e];
    const double t0 = starts[e];
    const auto* tb = t.data();
    const auto i0 = static_cast<log::Index>(std::lower_bound(tb, tb + n, t0) - tb);
    const auto i1 = static_cast<log::Index>(std::upper_bound(tb, tb + n, t0 + ep.length) - tb);
    for (log::Index i = i0; i < i1; ++i) {
      eval(ep, t[i] - t0, false, row);
      for (log::Index j = 0; j < dof; ++j) tau(i, j) = row[static_cast<std::size_t>(j)];
    }
    if (ep.force_free) {
      std::fill(v.begin(), v.end(), 0.0);
      eval(ep, 0.0, true, f0);
      double prev = 0.0;
      for (log::Index i = i0; i < i1; ++i) {
        const double te = t[i] - t0;
        eval(ep, te, true, f1);
        admit(v, f0, f1, te - prev, c);
        const double fade = velocity_fade(te, ep.length);
        for (log::Index j = 0; j < dof; ++j) dq(i, j) = v[static_cast<std::size_t>(j)] * fade;
        std::swap(f0, f1);
        prev = te;
      }
    }
    EventTruth tr = ep.truth;
    tr.t_start = 0.0;
    tr.t_end = ep.length;
    shift(tr, t0);
    for (const auto& l : tr.labels) lg.labels.push_back(l);
    g.truth.events.push_back(std::move(tr));
  }

  // State: locked at first, flipped after every double tap episode.
  Eigen::VectorXi& state = lg.samples.state;
  {
    bool free_now = false;
    std::size_t e = 0;
    for (log::Index i = 0; i < n; ++i) {
      while (e < eps.size() && t[i] > starts[e] + eps[e].length) {
        if (eps[e].toggles) free_now = !free_now;
        ++e;
      }
      state[i] =
          static_cast<int>(free_now ? log::BehaviorState::force_free : log::BehaviorState::locked);
    }
  }

  // q: the integral of the true velocity from a plausible pose (encoders are far more precise
  // than the velocity estimate, so the noise is not integrated).
  SampleMatrix& q = lg.samples[log::Channel::q];
  for (int j = 0; j < o.dof; ++j) q(0, j) = g.truth.q0[static_cast<std::size_t>(j)];
  for (log::Index i = 1; i < n; ++i) {
    const double dt = t[i] - t[i - 1];
    for (log::Index j = 0; j < dof; ++j)
      q(i, j) = q(i - 1, j) + 0.5 * (dq(i - 1, j) + dq(i, j)) * dt;
  }

  // Sensor noise, each channel from its own stream.
  Rng rt = Rng::stream(o.seed, idx, kStreamTauNoise);
  Rng rv = Rng::stream(o.seed, idx, kStreamDqNoise);
  SampleMatrix& tau_out = lg.samples[log::Channel::tau_ext];
  SampleMatrix& dq_out = lg.samples[log::Channel::dq];
  for (log::Index i = 0; i < n; ++i) {
    for (int j = 0; j < o.dof; ++j) {
      const double sd = joint_entry(o.noise.tau_std, j);
      tau_out(i, j) = tau(i, j) + (sd > 0.0 ? sd * rt.normal() : 0.0);
      dq_out(i, j) = dq(i, j) + (o.noise.dq_std > 0.0 ? o.noise.dq_std * rv.normal() : 0.0);
    }
  }
  if (o.write_tau_ext_true) lg.samples[log::Channel::tau_ext_true] = tau;

  log::Metadata& m = lg.meta;
  m.name = log_name(index, o.logs);
  m.robot = "synthetic-signal";
  m.dof = o.dof;
  m.nominal_rate_hz = o.rate_hz;
  m.source = std::string(kSignalsGenerator) + " v" + std::to_string(kSignalsVersion) +
             " seed=" + std::to_string(o.seed) + " log=" + std::to_string(index) + "/" +
             std::to_string(o.logs) + ": dof " + std::to_string(o.dof) + ", " + fmt(o.rate_hz) +
             " Hz, jitter " + fmt(o.jitter) + ", " + fmt(o.duration_s) + " s; events " +
             counts_text(g.truth.counts);
  m.extra["synth_generator"] = std::string(kSignalsGenerator);
  m.extra["synth_version"] = std::to_string(kSignalsVersion);
  m.extra["synth_seed"] = std::to_string(o.seed);
  m.extra["synth_log_index"] = std::to_string(index);
  m.extra["synth_options"] = to_yaml(o, true);
  return g;
}


}  // namespace

SignalSummary GenerateSignals(const SignalOptions& options) {
  options.validate();
  SignalSummary s;
  s.options = options;
  try {
    for (int i = 0; i < options.logs; ++i) {
      Generated g = generate_log(options, i);
      for (const auto& l : g.log.labels) ++s.label_counts[static_cast<std::size_t>(l.kind)];
      s.logs.push_back(std::move(g.log));
      s.truth.push_back(std::move(g.truth));
    }
  } catch (const Infeasible& e) {
    s.status = SignalStatus::infeasible;
    s.message = "log " + std::to_string(s.logs.size()) + ": " + e.what;
    s.logs.clear();
    s.truth.clear();
    s.label_counts = {};
    return s;
  }
  long long samples = 0, labels = 0;
  for (const auto& l : s.logs) {
    samples += static_cast<long long>(l.size());
    labels += static_cast<long long>(l.labels.size());
  }
  s.message = "generated " + std::to_string(s.logs.size()) + " logs, " + std::to_string(samples) +
              " samples, " + std::to_string(labels) + " labels";
  return s;
}


}  // namespace dteach::sim
