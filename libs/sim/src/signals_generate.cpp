// Signal generator: the order of events, their placement and the rendered, labelled logs
// (signals.hpp for the model; the events' waveforms are in signals_episodes.cpp).
#include "dteach/sim/signals.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <utility>

#include "dteach/core/error.hpp"
#include "signals_detail.hpp"
#include "signals_episodes.hpp"

namespace dteach::sim {

using namespace detail;  // NOLINT(google-build-using-namespace): the files' private header

namespace {

enum class Kind : std::uint8_t { double_tap, single_tap, pseudo, push, teaching, fast_double_tap };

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
  put(Kind::fast_double_tap, n.fast_double_tap, false, false);  // none by default: no draws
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

  if (o.tap.resonance_per_log) {
    Rng rr = Rng::stream(o.seed, idx, kStreamResonance);
    c.log_resonance_hz = draw(rr, o.tap.resonance_hz);
    c.log_damping_ratio = draw(rr, o.tap.damping_ratio);
  }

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
      case Kind::fast_double_tap:
        eps.push_back(draw_taps(rp, c, 2, st, true));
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
