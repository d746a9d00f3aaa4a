#include "dteach/sim/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::sim {

std::string_view to_string(SessionStatus s) noexcept {
  switch (s) {
    case SessionStatus::ok:
      return "ok";
    case SessionStatus::unstable:
      return "unstable";
    case SessionStatus::segment_dropped:
      return "segment_dropped";
    case SessionStatus::events_dropped:
      return "events_dropped";
  }
  return "?";
}

namespace {

void check_host(double host_hz, double control_hz) {
  const Validator v("session option");
  v.positive("host_hz", host_hz);
  const double ratio = control_hz / host_hz;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9) {
    v.fail("host_hz", host_hz, "must divide the control rate " + format_shortest(control_hz) + " Hz");
  }
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  return format_fixed(v, digits);
}

/// The host: runs a machine every `decimation` control periods (H1) and holds its command in
/// between, extrapolating the set point at its velocity (H2).
class HostBase : public Supervisor {
 public:
  HostBase(int dof, long long decimation, std::size_t ticks, std::size_t max_events)
      : dof_(dof), decimation_(decimation) {
    q_set_ = dq_set_ = q_cmd_ = JointVector::Zero(dof);
    trace_.dof = dof;
    trace_.t.reserve(ticks);
    trace_.state.reserve(ticks);
    trace_.mode.reserve(ticks);
    trace_.point.reserve(ticks);
    trace_.q_set.reserve(ticks * static_cast<std::size_t>(dof));
    trace_.q.reserve(ticks * static_cast<std::size_t>(dof));
    trace_.dq.reserve(ticks * static_cast<std::size_t>(dof));
    trace_.tau_ext.reserve(ticks * static_cast<std::size_t>(dof));
    trace_.dq_norm.reserve(ticks);
    trace_.tap_since_lock.reserve(ticks);
    // H4: the whole timeline is reserved here, so period() never reallocates it.
    events_cap_ = max_events > 0
                      ? max_events
                      : std::min(kMaxTimelineEvents, (ticks + 1) * behavior::kMaxEventsPerStep);
    timeline_.reserve(events_cap_);
  }
  void begin(ClosedLoop& /*cl*/) override { k_ = 0; }
  void period(double t, ClosedLoop& cl) noexcept override {
    if (k_ % decimation_ == 0) {
      const FlexibleJointArm& arm = cl.arm();
      const std::span<const double> q(arm.q().data(), static_cast<std::size_t>(dof_));
      const std::span<const double> dq(arm.dq().data(), static_cast<std::size_t>(dof_));
      const std::span<const double> f(cl.tau_ext().data(), static_cast<std::size_t>(dof_));
      log::BehaviorState s = tick(t, q, dq, f, cl.controller().state().estop_done);
      cl.set_recorded_state(s);
      t_tick_ = t;
      trace_.t.push_back(t);
      trace_.state.push_back(s);
      trace_.mode.push_back(mode_);
      trace_.point.push_back(point_);
      trace_.q_set.insert(trace_.q_set.end(), q_set_.data(), q_set_.data() + dof_);
      trace_.q.insert(trace_.q.end(), q.begin(), q.end());
      trace_.dq.insert(trace_.dq.end(), dq.begin(), dq.end());
      trace_.tau_ext.insert(trace_.tau_ext.end(), f.begin(), f.end());
      trace_.dq_norm.push_back(arm.dq().norm());
      trace_.tap_since_lock.push_back(tap_since_lock_ ? 1 : 0);
    }
    ++k_;
    cl.set_mode(mode_);
    q_cmd_ = q_set_ + dq_set_ * (t - t_tick_);
    cl.set_setpoint(q_cmd_, dq_set_);
  }
  void push_events(const behavior::EventBuffer& ev) noexcept {
    for (const behavior::Event& e : ev.view()) {
      if (timeline_.size() < events_cap_) {
        timeline_.push_back(e);
      } else {
        ++events_dropped_;
      }
    }
  }
  SessionTrace trace_;
  std::vector<behavior::Event> timeline_;
  std::size_t events_cap_ = 0;
  long long events_dropped_ = 0;

 protected:
  virtual log::BehaviorState tick(double t, std::span<const double> q, std::span<const double> dq,
                                  std::span<const double> f, bool estop_done) noexcept = 0;
  int dof_;
  long long decimation_;
  long long k_ = 0;
  double t_tick_ = 0.0;
  controller::Mode mode_ = controller::Mode::position;
  JointVector q_set_, dq_set_, q_cmd_;
  long long point_ = -1;
  bool tap_since_lock_ = false;
};

class TeachHost final : public HostBase {
 public:
  TeachHost(const TeachOptions& o, int dof, long long decimation, std::size_t ticks,
            std::string source)
      : HostBase(dof, decimation, ticks, o.max_events),
        m_(o.teaching, dof),
        window_(o.teaching.median_window),
        source_(std::move(source)) {}
  void finish() {
    if (trace_.t.empty()) return;
    const behavior::TeachingOutput& o = m_.finish(trace_.t.back());
    push_events(o.events);
    take(o);
  }
  std::vector<behavior::Trajectory> segments_;
  std::string robot_;

 private:
  log::BehaviorState tick(double t, std::span<const double> q, std::span<const double> dq,
                          std::span<const double> f, bool /*estop_done*/) noexcept override {
    const behavior::TeachingOutput& o = m_.step({t, q, dq, f});
    push_events(o.events);
    take(o);
    mode_ = o.mode;
    q_set_ = o.q_set;
    dq_set_ = o.dq_set;
    tap_since_lock_ = m_.state().tap_since_lock;
    return o.state;
  }
  void take(const behavior::TeachingOutput& o) noexcept {
    if (!o.segment_done) return;
    // T6: the one allocation of a teaching session outside set-up: copying a finished segment.
    try {
      segments_.push_back(behavior::make_trajectory(
          m_.segment(), dof_, window_, "segment_" + std::to_string(segments_.size() + 1), source_,
          "", robot_));
    } catch (...) {
      dropped_ = true;
    }
  }
  behavior::TeachingMachine m_;
  int window_;
  std::string source_;

 public:
  bool dropped_ = false;
};

class ReplayHost final : public HostBase {
 public:
  ReplayHost(const ReplayOptions& o, const behavior::Trajectory& traj, long long decimation,
             std::size_t ticks)
      : HostBase(traj.dof(), decimation, ticks, o.max_events), m_(o.playback, traj) {}
  const behavior::PlaybackMachine& machine() const noexcept { return m_; }

 private:
  log::BehaviorState tick(double t, std::span<const double> q, std::span<const double> dq,
                          std::span<const double> f, bool estop_done) noexcept override {
    const behavior::PlaybackOutput& o = m_.step({t, q, dq, f, estop_done});
    push_events(o.events);
    mode_ = o.mode;
    q_set_ = o.q_set;
    dq_set_ = o.dq_set;
    point_ = o.point;
    return o.state;
  }
  behavior::PlaybackMachine m_;
};

long long decimation_of(const Scenario& s, double host_hz) {
  return std::llround(s.control_hz / host_hz);
}

std::size_t ticks_of(const Scenario& s, double host_hz) {
  return static_cast<std::size_t>(std::ceil(s.duration_s * host_hz)) + 2;
}

template <class Summary>
void set_events_dropped(Summary& out, std::size_t cap) {
  if (out.events_dropped == 0 || !out.ok()) return;
  out.status = SessionStatus::events_dropped;
  out.message = std::to_string(out.events_dropped) +
                " timeline event(s) dropped: the capacity of " + std::to_string(cap) +
                " events was reached (max_events)";
}

}  // namespace

// ------------------------------------------------------------------ teaching

behavior::TeachingParams TeachOptions::default_teaching() {
  return behavior::default_teaching_params();
}

void TeachOptions::validate(int dof, double control_hz) const {
  teaching.validate(dof);
  check_host(host_hz, control_hz);
}

TeachSummary RunTeach(const Scenario& scenario, const TeachOptions& options,
                      const model::RobotModel* model) {
  const int dof = static_cast<int>(scenario.initial_q.size());
  options.validate(dof, scenario.control_hz);
  TeachHost host(options, dof, decimation_of(scenario, options.host_hz),
                 ticks_of(scenario, options.host_hz), scenario.name);
  host.robot_ = "panda";
  TeachSummary out;
  out.run = Simulate(scenario, model, &host);
  host.finish();
  out.status = out.run.ok() ? SessionStatus::ok : SessionStatus::unstable;
  out.message = out.run.message;
  out.events_dropped = host.events_dropped_;
  if (host.dropped_ && out.ok()) {
    out.status = SessionStatus::segment_dropped;
    out.message = "a taught segment could not be copied (out of memory); it is not saved";
  }
  set_events_dropped(out, host.events_cap_);
  out.timeline = std::move(host.timeline_);
  out.trajectories = std::move(host.segments_);
  out.trace = std::move(host.trace_);
  out.run.log.meta.extra["behavior"] = "teaching";
  out.run.log.meta.extra["behavior_host_hz"] = format_shortest(options.host_hz);
  for (auto& tr : out.trajectories) tr.robot = out.run.log.meta.robot;
  return out;
}

std::string TeachSummary::brief_report() const {
  std::string s = "teach " + run.scenario.name + ": " + std::string(to_string(status));
  if (!message.empty()) s += " (" + message + ")";
  s += ", " + std::to_string(run.log.size()) + " samples, " + std::to_string(timeline.size()) +
       " events, " + std::to_string(trajectories.size()) + " trajectory segment(s)";
  for (const auto& t : trajectories) {
    s += "\n  " + t.name + ": " + std::to_string(t.size()) + " points, " + fixed(t.duration(), 2) +
         " s, ended by " + t.end_reason + ", median window " + std::to_string(t.filter_window);
  }
  return s + "\n";
}

std::string TeachSummary::full_report() const {
  return behavior::format_table(timeline) + brief_report();
}

// ------------------------------------------------------------------ playback

behavior::PlaybackParams ReplayOptions::default_playback() {
  behavior::PlaybackParams p = behavior::default_playback_params();
  p.estop_speed = panda_sim_controller_params().estop_speed;
  return p;
}

void ReplayOptions::validate(int dof, double control_hz) const {
  playback.validate(dof);
  check_host(host_hz, control_hz);
  const Validator v("replay option");
  if (via_points < 0 || via_points == 1)
    v.fail("via_points", std::to_string(via_points), "must be 0 (all) or >= 2");
  if (!tip_point.allFinite()) v.fail("tip_point", "must be finite");
}

namespace {

/// The scenario entry that was in contact at the detection (the latest one started before it
/// and not ended more than 0.3 s before).
int cause_of(const ScenarioSummary& run, double t) {
  int best = -1;
  for (std::size_t i = 0; i < run.truth.size(); ++i) {
    const EntryTruth& tr = run.truth[i];
    if (tr.kind == EntryKind::mode || tr.kind == EntryKind::move) continue;
    if (tr.kind == EntryKind::obstacle && tr.contact_s <= 0.0) continue;
    if (tr.t_start <= t + 1e-9 && tr.t_end >= t - 0.3) {
      if (best < 0 || tr.t_start > run.truth[static_cast<std::size_t>(best)].t_start)
        best = static_cast<int>(i);
    }
  }
  return best;
}

ReplayStats compute_stats(const ReplaySummary& s, const behavior::PlaybackMachine& m,
                          const model::RobotModel& model, const Eigen::Vector3d& tip) {
  ReplayStats st;
  const SessionTrace& tr = s.trace;
  const int dof = tr.dof;
  const auto n = static_cast<std::size_t>(dof);
  model::RecursiveDynamics ws(model);
  const int link = dof - 1;
  auto qrow = [&](const std::vector<double>& v, std::size_t i) {
    return Eigen::Map<const JointVector>(v.data() + i * n, dof).eval();
  };
  auto tick_at = [&](double t) {
    const auto it = std::lower_bound(tr.t.begin(), tr.t.end(), t - 1e-9);
    return static_cast<std::size_t>(
        std::min<std::ptrdiff_t>(it - tr.t.begin(), static_cast<std::ptrdiff_t>(tr.size()) - 1));
  };
  st.points = m.points();
  std::vector<unsigned char> passed(static_cast<std::size_t>(m.points()), 0);
  auto mark = [&](long long lo, long long hi) {
    for (long long p = std::max(lo, 0LL); p <= hi && p < st.points; ++p)
      passed[static_cast<std::size_t>(p)] = 1;
  };
  // Break points of the reactions, by time (the collision tick's own trace entry is the e-stop).
  std::vector<std::pair<double, long long>> breaks;
  for (const behavior::Event& e : s.timeline) {
    if ((e.trigger == behavior::Trigger::collision ||
         e.trigger == behavior::Trigger::non_finite_input) &&
        (e.from == log::BehaviorState::tracking || e.from == log::BehaviorState::via_point))
      breaks.emplace_back(e.t, e.point);
  }
  std::size_t next_break = 0;
  bool prev_moving = false;
  long long prev_point = -1;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const bool moving =
        tr.state[i] == log::BehaviorState::tracking || tr.state[i] == log::BehaviorState::via_point;
    // Between two ticks the set point ran through every point up to the newest one (H2).
    if (moving && tr.point[i] >= 0) {
      mark(prev_moving ? prev_point + 1 : tr.point[i], tr.point[i]);
    } else if (prev_moving && tr.state[i] == log::BehaviorState::done) {
      mark(prev_point + 1, st.points - 1);  // the DONE tick commands the last point
    } else if (prev_moving && tr.state[i] == log::BehaviorState::emergency_stop) {
      while (next_break < breaks.size() && breaks[next_break].first < tr.t[i] - 1e-9) ++next_break;
      if (next_break < breaks.size() && std::abs(breaks[next_break].first - tr.t[i]) < 1e-9)
        mark(prev_point + 1, breaks[next_break].second - 1);  // passed and erased (P5)
    }
    if (!moving && tr.state[i] == log::BehaviorState::done && i > 0 &&
        tr.state[i - 1] == log::BehaviorState::back_to_start)
      mark(st.points - 1, st.points - 1);  // the start was the last point
    prev_moving = moving && tr.point[i] >= 0;
    if (prev_moving) prev_point = tr.point[i];
    if (moving) {
      const JointVector qs = qrow(tr.q_set, i), q = qrow(tr.q, i);
      st.max_tracking_error_rad =
          std::max(st.max_tracking_error_rad, (qs - q).cwiseAbs().maxCoeff());
      st.max_tracking_error_m = std::max(
          st.max_tracking_error_m, (ws.position(qs, link, tip) - ws.position(q, link, tip)).norm());
      if (tr.point[i] >= 0) passed[static_cast<std::size_t>(tr.point[i])] = 1;
    }
  }
  for (unsigned char p : passed) st.points_executed += p;
  const log::JointLog& lg = s.run.log;
  for (std::size_t k = 0; k < s.timeline.size(); ++k) {
    const behavior::Event& e = s.timeline[k];
    if (e.trigger == behavior::Trigger::double_tap && e.from == log::BehaviorState::compliant)
      ++st.restarts;
    if (e.trigger == behavior::Trigger::end_of_trajectory) st.t_done = e.t;
    if (e.trigger != behavior::Trigger::collision &&
        e.trigger != behavior::Trigger::non_finite_input)
      continue;
    CollisionStats c;
    c.t_detected = e.t;
    c.joint = e.joint;
    c.tau_detected = e.value;
    c.threshold = e.threshold;
    double t_stop = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t j = k + 1; j < s.timeline.size(); ++j) {
      const auto trg = s.timeline[j].trigger;
      if (trg == behavior::Trigger::stopped || trg == behavior::Trigger::estop_timeout) {
        t_stop = s.timeline[j].t;
        c.timed_out = trg == behavior::Trigger::estop_timeout;
        break;
      }
    }
    c.stop_time_s = t_stop - e.t;
    const int cause = cause_of(s.run, e.t);
    c.cause = "unknown";
    if (cause >= 0) {
      const EntryTruth& et = s.run.truth[static_cast<std::size_t>(cause)];
      const Entry& en = s.run.scenario.timeline[static_cast<std::size_t>(cause)];
      c.cause = std::string(to_string(et.kind));
      c.t_contact = et.t_start;
      if (et.kind == EntryKind::obstacle) {
        c.force_peak_n = et.max_force_n;
      } else if (en.peak_n.lo == en.peak_n.hi) {
        c.force_peak_n = en.peak_n.lo *
                         (et.kind == EntryKind::double_tap ? std::max(1.0, et.second_ratio) : 1.0);
      }
    }
    const double t0 = std::isfinite(c.t_contact) ? std::min(c.t_contact, e.t) : e.t - 0.1;
    const double t1 = std::isfinite(t_stop) ? t_stop : e.t;
    for (log::Index r = 0; r < lg.size(); ++r) {
      if (lg.t()[r] < t0 - 1e-9 || lg.t()[r] > t1 + 1e-9) continue;
      c.tau_peak = std::max(c.tau_peak, lg.tau_ext().row(r).cwiseAbs().maxCoeff());
      if (lg.layout.has_channel(log::Channel::tau_ext_true))
        c.tau_true_peak = std::max(
            c.tau_true_peak, lg.samples[log::Channel::tau_ext_true].row(r).cwiseAbs().maxCoeff());
    }
    if (std::isfinite(t_stop)) {
      const JointVector qa = qrow(tr.q, tick_at(e.t)), qb = qrow(tr.q, tick_at(t_stop));
      c.stop_distance_rad = (qb - qa).cwiseAbs().maxCoeff();
      c.stop_distance_m = (ws.position(qb, link, tip) - ws.position(qa, link, tip)).norm();
    }
    st.collisions.push_back(c);
  }
  return st;
}

}  // namespace

ReplaySummary RunReplay(const Scenario& scenario, const behavior::Trajectory& traj_in,
                        const ReplayOptions& options, const model::RobotModel* model) {
  if (model == nullptr) {
    static const model::RobotModel panda = model::RobotModel::panda();
    model = &panda;
  }
  const int dof = model->dof();
  if (traj_in.dof() != dof) {
    throw InputError("trajectory '" + traj_in.name + "' has " + std::to_string(traj_in.dof()) +
                     " joints, the robot model " + std::to_string(dof));
  }
  options.validate(dof, scenario.control_hz);
  behavior::Trajectory traj = traj_in;
  if (options.playback.mode == behavior::PlaybackMode::via_point && options.via_points >= 2) {
    traj = behavior::select_via_points(traj_in, options.via_points);
  }
  Scenario sc = scenario;
  if (options.start_at_end) {
    const auto last = traj.q.row(traj.size() - 1);
    sc.initial_q.assign(last.data(), last.data() + dof);
  }
  ReplayHost host(options, traj, decimation_of(sc, options.host_hz), ticks_of(sc, options.host_hz));
  ReplaySummary out;
  out.run = Simulate(sc, model, &host);
  out.status = out.run.ok() ? SessionStatus::ok : SessionStatus::unstable;
  out.message = out.run.message;
  out.events_dropped = host.events_dropped_;
  set_events_dropped(out, host.events_cap_);
  out.timeline = std::move(host.timeline_);
  out.trace = std::move(host.trace_);
  auto& extra = out.run.log.meta.extra;
  extra["behavior"] =
      options.playback.mode == behavior::PlaybackMode::tracking ? "playback" : "playback_via_point";
  extra["behavior_host_hz"] = format_shortest(options.host_hz);
  extra["behavior_trajectory"] = traj.name;
  extra["behavior_trajectory_source_log"] = traj.source_log;
  out.stats = compute_stats(out, host.machine(), *model, options.tip_point);
  return out;
}

std::string ReplayStats::report() const {
  std::string s;
  for (std::size_t i = 0; i < collisions.size(); ++i) {
    const CollisionStats& c = collisions[i];
    s += "collision " + std::to_string(i + 1) + " at " + fixed(c.t_detected, 3) + " s (" + c.cause;
    if (std::isfinite(c.t_contact))
      s += ", contact at " + fixed(c.t_contact, 3) + " s, detected " +
           fixed(1000 * (c.t_detected - c.t_contact), 0) + " ms later";
    s += "): joint " + std::to_string(c.joint + 1) + " |tau_ext| " + fixed(c.tau_detected, 2) +
         " > " + fixed(c.threshold, 2) + " Nm; peak contact force " + fixed(c.force_peak_n, 1) +
         " N, peak |tau_ext| " + fixed(c.tau_peak, 2) + " Nm (true " + fixed(c.tau_true_peak, 2) +
         " Nm); stopped in " + fixed(c.stop_time_s, 3) + " s" +
         (c.timed_out ? " (e-stop timeout)" : "") + " over " +
         fixed(1000 * c.stop_distance_rad, 1) + " mrad / " + fixed(1000 * c.stop_distance_m, 1) +
         " mm\n";
  }
  s +=
      "max tracking error " + fixed(1000 * max_tracking_error_rad, 2) + " mrad, " +
      fixed(1000 * max_tracking_error_m, 2) + " mm at the tip; " + std::to_string(points_executed) +
      " of " + std::to_string(points) + " points executed, " + std::to_string(restarts) +
      " restart(s), " +
      (std::isfinite(t_done) ? "done at " + fixed(t_done, 3) + " s" : std::string("not finished")) +
      "\n";
  if (!collisions.empty()) {
    s += "compare with ISO/TS 15066 body-region limits (e.g. hand: 140 N quasi-static, 280 N "
         "transient)\n";
  }
  return s;
}

std::string ReplayStats::json() const {
  auto n = [](double v) { return std::isfinite(v) ? format_shortest(v) : std::string("null"); };
  std::string s = "{\n  \"collisions\": [";
  for (std::size_t i = 0; i < collisions.size(); ++i) {
    const CollisionStats& c = collisions[i];
    s += std::string(i ? "," : "") + "\n    {\"t_detected\": " + n(c.t_detected) +
         ", \"joint\": " + std::to_string(c.joint + 1) +
         ", \"tau_detected\": " + n(c.tau_detected) + ", \"threshold\": " + n(c.threshold) +
         ", \"cause\": \"" + c.cause + "\", \"t_contact\": " + n(c.t_contact) +
         ", \"force_peak_n\": " + n(c.force_peak_n) + ", \"tau_peak\": " + n(c.tau_peak) +
         ", \"tau_true_peak\": " + n(c.tau_true_peak) + ", \"stop_time_s\": " + n(c.stop_time_s) +
         ", \"stop_distance_rad\": " + n(c.stop_distance_rad) +
         ", \"stop_distance_m\": " + n(c.stop_distance_m) +
         ", \"timed_out\": " + (c.timed_out ? "true" : "false") + "}";
  }
  s += std::string(collisions.empty() ? "" : "\n  ") +
       "],\n  \"max_tracking_error_rad\": " + n(max_tracking_error_rad) +
       ",\n  \"max_tracking_error_m\": " + n(max_tracking_error_m) +
       ",\n  \"t_done\": " + n(t_done) + ",\n  \"restarts\": " + std::to_string(restarts) +
       ",\n  \"points\": " + std::to_string(points) +
       ",\n  \"points_executed\": " + std::to_string(points_executed) + "\n}\n";
  return s;
}

std::string ReplaySummary::brief_report() const {
  std::string s = "replay " + run.scenario.name + ": " + std::string(to_string(status));
  if (!message.empty()) s += " (" + message + ")";
  return s + ", " + std::to_string(run.log.size()) + " samples, " +
         std::to_string(timeline.size()) + " events\n" + stats.report();
}

std::string ReplaySummary::full_report() const {
  return behavior::format_table(timeline) + brief_report();
}

}  // namespace dteach::sim
