#pragma once
// Private to libs/sim: the signal generator's episodes (signals_episodes.cpp draws them,
// signals_generate.cpp places and renders them into logs). An episode is one event in
// event-relative time: force components, labels and truth.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "dteach/core/random.hpp"
#include "dteach/sim/signals.hpp"
#include "signals_detail.hpp"

namespace dteach::sim::detail {

/// Smooth 0 -> 1 over x in [0, 1] (raised cosine), so forces start and end without kinks.
inline double rise(double x) {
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
  /// TapOptions::resonance_per_log: the log's mode [Hz], [-] (set by the generator per log).
  double log_resonance_hz = 0.0;
  double log_damping_ratio = 0.0;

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

/// Sum of the components' torques at event time t into out[dof] (human forces only if asked).
inline void eval(const Episode& ep, double t, bool human_only, std::span<double> out) {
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
inline void admit(std::span<double> v, std::span<const double> f0, std::span<const double> f1,
                  double dt, const Ctx& c) {
  const double alpha = std::exp(-dt / c.tau_c);
  for (std::size_t j = 0; j < v.size(); ++j) {
    v[j] = alpha * v[j] + (1.0 - alpha) * 0.5 * (f0[j] + f1[j]) / c.damping[j];
  }
}

/// Fades a force-free episode's velocity to exactly zero over its last part, so a stretch
/// between events is perfectly still (what is left by then is e^-6 of the speed).
inline double velocity_fade(double t, double length) {
  const double w = std::min(0.1, 0.5 * length);
  if (t <= length - w) return 1.0;
  if (t >= length) return 0.0;
  return 0.5 + 0.5 * std::cos(kPi * (t - (length - w)) / w);
}

/// Thrown when the options leave no way to draw an event (GenerateSignals: status infeasible).
struct Infeasible {
  std::string what;
};

/// Joint displacement a force-free event causes [rad]: from rest to rest the admittance gives
/// D dq = integral of the human force exactly (the inertia term integrates to zero).
[[nodiscard]] std::vector<double> displacement(const Episode& ep, const Ctx& c);

/// A single (taps = 1) or double tap with its resonance; force-free: after a stop preamble.
/// `fast`: a double tap whose interval is drawn from tap.fast_interval (closer than t1), a
/// negative labelled pseudo_double_tap that does not toggle the state.
[[nodiscard]] Episode draw_taps(Rng& r, const Ctx& c, int taps, log::BehaviorState state,
                                bool fast = false);
/// A push on a locked robot: a trapezoid with a hand's slow fluctuations.
[[nodiscard]] Episode draw_push(Rng& r, const Ctx& c);
/// Force-free guidance along a curve.
[[nodiscard]] Episode draw_teaching(Rng& r, const Ctx& c);
/// A quick reversal during guidance that looks like a double tap; redrawn until it moves the
/// arm at least pseudo.min_motion_deg (Infeasible after kMaxPseudoAttempts).
[[nodiscard]] Episode draw_pseudo(Rng& r, const Ctx& c);

}  // namespace dteach::sim::detail
