// Scripted closed-loop scenarios, running (see scenario.hpp and docs/simulator.md): the draws,
// the force laws, the closed loop, the labels and the reports. No file is read here: the
// Scenario carries everything its files held (load_references).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/sim/scenario.hpp"
#include "scenario_detail.hpp"

namespace dteach::sim {

namespace {

using detail::fmtp;
using detail::num;

// Stream purposes (Rng::stream(seed, entry index + 1, purpose)).
constexpr std::uint64_t kDrawTiming = 1;
constexpr std::uint64_t kDrawShape = 2;
constexpr double kUnstableSpeed = 100.0;  // [rad/s]: a run faster than this has blown up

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

std::string_view to_string(ScenarioStatus s) noexcept {
  return s == ScenarioStatus::ok ? "ok" : "unstable";
}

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
  if (s.controller_params) o.controller = *s.controller_params;
  if (!s.observer_gain.empty()) {
    o.observer.gain = s.observer_gain.size() == 1
                          ? JointVector::Constant(n, s.observer_gain[0])
                          : Eigen::Map<const JointVector>(s.observer_gain.data(), n).eval();
  }
  const bool real = s.realism_profile && s.realism_profile->enabled();
  if (real) {
    const RealismProfile& rp = *s.realism_profile;
    o.realism = draw_realism(rp, model, s.seed);
    if (rp.encoder_resolution > 0.0) o.arm.encoder_resolution = rp.encoder_resolution;
    if (rp.velocity_noise > 0.0) o.arm.velocity_noise = rp.velocity_noise;
    if (rp.gain > 0.0) o.observer.gain = JointVector::Constant(n, rp.gain);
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
    throw ConfigError("scenario " + s.name + " (" + num(s.duration_s) +
                      " s): " + std::to_string(total_points) +
                      " interaction points exceed the arm's contact capacity " +
                      std::to_string(o.arm.max_contacts) +
                      " (every interaction keeps its points for the whole run): a shorter "
                      "scenario has fewer (synth dataset: a shorter --duration)");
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
  if (o.arm.encoder_resolution > 0.0 || o.arm.velocity_noise > 0.0) {
    meta.extra["sim_encoder"] = "resolution " + num(o.arm.encoder_resolution) +
                                " rad, velocity noise " + num(o.arm.velocity_noise) + " rad/s";
  }
  if (real) {
    meta.extra["sim_realism"] = o.realism->describe();
    meta.extra["tau_ext_estimator"] += ", realism " + s.realism_profile->name + " (nominal model, " +
                                       (s.realism_profile->filter_hz > 0.0
                                            ? num(s.realism_profile->filter_hz) + " Hz low-pass)"
                                            : "no low-pass)");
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
