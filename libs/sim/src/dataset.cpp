// Randomized simulated datasets (see dataset.hpp and docs/simulator.md, "Datasets"): the drawn
// timelines, the parallel runs and the writer; the options are checked in dataset_options.cpp.
#include "dteach/sim/dataset.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <mutex>
#include <numbers>
#include <thread>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/estimator/estimator.hpp"
#include "dteach/log/io.hpp"
#include "text.hpp"

namespace dteach::sim {

namespace {

// Stream purposes: Rng::stream(seed, scenario index, purpose).
constexpr std::uint64_t kStreamPose = 1;
constexpr std::uint64_t kStreamRealism = 2;
constexpr std::uint64_t kStreamEvents = 3;
constexpr std::uint64_t kStreamSensorSeed = 4;

constexpr double kLabelTail = 0.3;   // [s], Scenario::label_tail_s
constexpr double kModeDelay = 0.05;  // [s] after a double tap's label: the robot switches


const model::RobotModel& default_model() {
  static const model::RobotModel panda = model::RobotModel::panda();  // thread-safe init
  return panda;
}

Eigen::Vector3d unit_vector(Rng& r) {
  for (;;) {
    const Eigen::Vector3d v(r.normal(), r.normal(), r.normal());
    const double n = v.norm();
    if (n > 1e-6) return v / n;
  }
}

/// Picks one of `weights` (>= 0, positive sum) with probability proportional to it.
std::size_t pick(Rng& r, std::initializer_list<double> weights) {
  double total = 0.0;
  for (double w : weights) total += w;
  double u = r.uniform() * total;
  std::size_t i = 0;
  for (double w : weights) {
    if (u < w) return i;
    u -= w;
    ++i;
  }
  return weights.size() - 1;
}

Draw fixed_draw(double v) { return {v, v}; }

/// Draws one scenario's timeline (the state of the generator between events).
class TimelineDrawer {
 public:
  TimelineDrawer(const DatasetOptions& o, const model::RobotModel& m, Scenario& s, Rng& r)
      : o_(o),
        m_(m),
        s_(s),
        r_(r),
        ws_(m),
        q_(Eigen::Map<const JointVector>(s.initial_q.data(), m.dof())) {
    const auto& c = m.calibration().joints;
    c1_.resize(m.dof());
    for (int j = 0; j < m.dof(); ++j) {
      c1_[j] = j < static_cast<int>(s.receptor_scale.size())
                   ? s.receptor_scale[static_cast<std::size_t>(j)]
                   : 1.0;
    }
    (void)c;
    jac_.resize(6, m.dof());
  }

  void run() {
    s_.timeline.push_back(mode_entry(0.0, controller::Mode::position));
    double t = draw_unless_fixed(r_, o_.lead_in_s);
    const double t_max = s_.duration_s - 0.1;
    for (int guard = 0; guard < 10000; ++guard) {
      const std::size_t before = s_.timeline.size();
      const double end = locked_ ? locked_event(t) : force_free_event(t);
      if (end > t_max) {
        s_.timeline.resize(before);  // does not fit: the scenario ends quietly
        break;
      }
      t = end + draw_unless_fixed(r_, o_.gap_s);
    }
  }

 private:
  Entry mode_entry(double at, controller::Mode mode) {
    Entry e;
    e.kind = EntryKind::mode;
    e.at = fixed_draw(at);
    e.mode = mode;
    return e;
  }

  /// A link (3..dof, 0-based 2..dof-1) and a point on it near its frame origin.
  Attachment random_point() {
    Attachment a;
    const int first = std::min(2, m_.dof() - 1);
    const int link =
        first + static_cast<int>(r_.below(static_cast<std::uint64_t>(m_.dof() - first)));
    a.link = m_.link_names()[static_cast<std::size_t>(link)];
    a.point =
        Eigen::Vector3d(r_.uniform(-0.04, 0.04), r_.uniform(-0.04, 0.04), r_.uniform(-0.04, 0.08));
    return a;
  }

  /// A random direction that moves some joint (the best of 4 draws by max_j |J^T d|_j / c1_j at
  /// the initial pose), and that ratio for a unit force [1/N].
  Eigen::Vector3d tap_direction(const Attachment& a, double& ratio_per_n) {
    ws_.jacobian(q_, m_.link_index(a.link), a.point, jac_);
    Eigen::Vector3d best = Eigen::Vector3d::UnitX();
    ratio_per_n = 0.0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d d = unit_vector(r_);
      const JointVector tau = jac_.topRows<3>().transpose() * d;
      const double ratio = (tau.cwiseAbs().cwiseQuotient(c1_)).maxCoeff();
      if (ratio > ratio_per_n) ratio_per_n = ratio, best = d;
    }
    return best;
  }

  /// Peak of a unit half-sine of duration `d` [s] through the default observer's first-order lag
  /// (K = 50 1/s, 1 ms steps): the fraction of a tap's peak the estimate shows [-].
  static double lag_gain(double d) {
    const double k = estimator::kDefaultGain, h = 1e-3, a = std::exp(-k * h);
    double r = 0.0, peak = 0.0;
    for (double t = 0.0; t < d + 0.1; t += h) {
      const double u = t < d ? std::sin(std::numbers::pi * t / d) : 0.0;
      r = a * r + (1.0 - a) * u;
      peak = std::max(peak, r);
    }
    return peak;
  }

  Entry tap(double at, bool twice) {
    Entry e;
    e.kind = twice ? EntryKind::double_tap : EntryKind::tap;
    e.at = fixed_draw(at);
    e.where = random_point();
    const double d1 = draw_unless_fixed(r_, o_.tap_s);
    double per_n = 0.0;
    e.direction = tap_direction(e.where, per_n);
    const double strength = draw_unless_fixed(r_, o_.tap_strength);
    const double peak =
        std::clamp(per_n > 0.0 ? strength / (per_n * lag_gain(d1)) : o_.tap_peak_n.hi,
                   o_.tap_peak_n.lo, o_.tap_peak_n.hi);
    e.tap_s = fixed_draw(d1);
    e.peak_n = fixed_draw(peak);
    if (twice) {
      e.interval_s = fixed_draw(draw_unless_fixed(r_, o_.interval));
      e.second_ratio = fixed_draw(draw_unless_fixed(r_, o_.second_ratio));
      const double j = o_.second_duration_jitter;
      e.second_tap_s = fixed_draw(d1 * (1.0 + r_.uniform(-j, j)));
    }
    return e;
  }

  /// End of a tap entry's label [s].
  static double tap_end(const Entry& e) {
    const double d1 = e.tap_s.lo;
    if (e.kind == EntryKind::tap) return e.at.lo + d1 + kLabelTail;
    const double d2 = e.second_tap_s.lo > 0.0 ? e.second_tap_s.lo : d1;
    return e.at.lo + 0.5 * d1 + e.interval_s.lo + 0.5 * d2 + kLabelTail;
  }

  Entry push(double at, const Attachment& where, const Eigen::Vector3d& dir, double peak,
             double ramp, double plateau) {
    Entry e;
    e.kind = EntryKind::push;
    e.at = fixed_draw(at);
    e.where = where;
    e.direction = dir;
    e.peak_n = fixed_draw(peak);
    e.ramp_s = fixed_draw(ramp);
    e.plateau_s = fixed_draw(plateau);
    e.fluctuation = 0.05;
    return e;
  }

  double double_tap_event(double t) {
    Entry e = tap(t, true);
    const double end = tap_end(e);
    s_.timeline.push_back(std::move(e));
    locked_ = !locked_;
    s_.timeline.push_back(mode_entry(
        end + kModeDelay, locked_ ? controller::Mode::position : controller::Mode::force_free));
    return end + kModeDelay;
  }

  double locked_event(double t) {
    const LockedMix& w = o_.locked;
    const double collision = pose_known_ ? w.collision : 0.0;
    switch (pick(r_, {w.double_tap, w.single_tap, w.push, w.squeeze, collision})) {
      case 0:
        return double_tap_event(t);
      case 1: {
        Entry e = tap(t, false);
        const double end = tap_end(e);
        s_.timeline.push_back(std::move(e));
        return end;
      }
      case 2: {
        const Attachment a = random_point();
        const double ramp = draw_unless_fixed(r_, o_.push_ramp_s), plateau = draw_unless_fixed(r_, o_.push_plateau_s);
        s_.timeline.push_back(push(t, a, unit_vector(r_), draw_unless_fixed(r_, o_.push_peak_n), ramp, plateau));
        return t + 2.0 * ramp + plateau;
      }
      case 3: {  // squeeze: two opposite pushes on one link, 4-8 cm apart
        Attachment a = random_point();
        Attachment b = a;
        const Eigen::Vector3d dir = unit_vector(r_);
        const Eigen::Vector3d off = dir.unitOrthogonal() * r_.uniform(0.02, 0.04);
        a.point += off;
        b.point -= off;
        const double ramp = draw_unless_fixed(r_, o_.push_ramp_s), plateau = draw_unless_fixed(r_, o_.push_plateau_s);
        const double peak = draw_unless_fixed(r_, o_.push_peak_n);
        s_.timeline.push_back(push(t, a, dir, peak, ramp, plateau));
        s_.timeline.push_back(push(t, b, -dir, peak, ramp, plateau));
        return t + 2.0 * ramp + plateau;
      }
      default:
        return collision_event(t);
    }
  }

  /// A position-mode move of joints 1, 2 and 4 towards the middle of their ranges; the flange
  /// meets a sphere (a human's arm) part way; the e-stop is scripted 20-50 ms after the expected
  /// contact (collision detection is not simulated), hands over to compliant; the obstacle goes
  /// away and the robot is locked where it is.
  double collision_event(double t) {
    const int n = m_.dof();
    const auto& cal = m_.calibration().joints;
    JointVector to = q_;
    for (int j : {0, 1, 3}) {
      if (j >= n) continue;
      const auto& c = cal[static_cast<std::size_t>(j)];
      const double mid = 0.5 * (c.q_min + c.q_max);
      const double sign = q_[j] < mid ? 1.0 : -1.0;
      to[j] = q_[j] + sign * r_.uniform(0.15, 0.35);
    }
    const double move_s = r_.uniform(1.2, 2.0);
    const double u_contact = r_.uniform(0.45, 0.7);
    const JointVector qc = q_ + (to - q_) * minimum_jerk(u_contact);
    const int flange = n - 1;
    const Eigen::Vector3d point(0.0, 0.0, 0.1);
    const Eigen::Vector3d xc = ws_.position(qc, flange, point);
    ws_.jacobian(qc, flange, point, jac_);
    Eigen::Vector3d v = jac_.topRows<3>() * (to - q_);
    if (!(v.norm() > 1e-6)) v = Eigen::Vector3d::UnitX();
    const double radius = r_.uniform(0.05, 0.08);
    const double t_contact = t + u_contact * move_s;
    const double until = t_contact + r_.uniform(0.8, 1.5);

    Entry mv;
    mv.kind = EntryKind::move;
    mv.at = fixed_draw(t);
    mv.q.assign(to.data(), to.data() + n);
    mv.move_s = fixed_draw(move_s);
    s_.timeline.push_back(std::move(mv));

    Entry ob;
    ob.kind = EntryKind::obstacle;
    ob.at = fixed_draw(t);
    ob.shape = ObstacleShape::sphere;
    ob.origin = xc + v.normalized() * radius;
    ob.radius = radius;
    ob.stiffness = r_.uniform(5e3, 2e4);
    ob.damping = r_.uniform(100.0, 200.0);
    ob.until = until;
    ob.touch.push_back({m_.link_names()[static_cast<std::size_t>(flange)], point});
    s_.timeline.push_back(std::move(ob));

    s_.timeline.push_back(
        mode_entry(t_contact + r_.uniform(0.02, 0.05), controller::Mode::emergency_stop));
    const double relock = std::max(until + 0.5, t + move_s + 0.2);
    s_.timeline.push_back(mode_entry(relock, controller::Mode::position));
    pose_known_ = false;
    return relock;
  }

  double force_free_event(double t) {
    const ForceFreeMix& w = o_.force_free;
    switch (pick(r_, {w.double_tap, w.single_tap, w.teaching, w.release})) {
      case 0:
        return double_tap_event(t);
      case 1: {
        Entry e = tap(t, false);
        const double end = tap_end(e);
        s_.timeline.push_back(std::move(e));
        return end;
      }
      case 2:
        return teaching_event(t);
      default: {
        Entry e;
        e.kind = EntryKind::release;
        e.at = fixed_draw(t);
        e.where = random_point();
        e.grip_s = fixed_draw(r_.uniform(0.2, 0.4));
        e.hold_s = fixed_draw(r_.uniform(0.5, 1.5));
        e.release_s = fixed_draw(r_.uniform(0.3, 0.8));
        e.stiffness = r_.uniform(300.0, 800.0);
        e.damping = r_.uniform(25.0, 40.0);
        const double end = t + e.grip_s.lo + e.hold_s.lo + e.release_s.lo;
        s_.timeline.push_back(std::move(e));
        pose_known_ = false;
        return end;
      }
    }
  }

  double teaching_event(double t) {
    Entry e;
    e.kind = EntryKind::teaching;
    e.at = fixed_draw(t);
    e.where.link = m_.link_names().back();
    e.where.point = Eigen::Vector3d(0.0, 0.0, 0.1);
    const double grip = r_.uniform(0.2, 0.4);
    e.grip_s = fixed_draw(grip);
    const int waypoints = 1 + static_cast<int>(r_.below(2));
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    double path_s = 0.0;
    for (int k = 0; k < waypoints; ++k) {
      Eigen::Vector3d d = unit_vector(r_);
      d.z() *= 0.5;  // people guide mostly sideways
      at += d.normalized() * draw_unless_fixed(r_, o_.teach_distance_m);
      e.waypoints.push_back(at);
      const double seg = draw_unless_fixed(r_, o_.teach_segment_s);
      e.segment_s.push_back(fixed_draw(seg));
      path_s += seg;
    }
    // Quick reversals while moving, at least 0.3 s into the path and apart from each other.
    const int reversals =
        static_cast<int>(r_.below(static_cast<std::uint64_t>(o_.teach_max_reversals + 1)));
    double earliest = grip + 0.3;
    for (int k = 0; k < reversals; ++k) {
      Reversal rv;
      rv.duration = draw_unless_fixed(r_, o_.reversal_s);
      const double latest = grip + path_s - rv.duration - 0.3;
      if (latest <= earliest) break;
      const double slot = (latest - earliest) / static_cast<double>(reversals - k);
      rv.t_start = earliest + r_.uniform(0.0, slot);
      rv.amplitude = draw_unless_fixed(r_, o_.reversal_amplitude_m);
      e.reversals.push_back(rv);
      earliest = rv.t_end() + 2.0 * s_.pseudo_margin_s + 0.1;
    }
    e.hold_s = fixed_draw(r_.uniform(0.5, 1.0));
    e.release_s = fixed_draw(r_.uniform(0.3, 0.8));
    e.stiffness = r_.uniform(300.0, 800.0);
    e.damping = r_.uniform(25.0, 40.0);
    const double end = t + grip + path_s + e.hold_s.lo + e.release_s.lo;
    s_.timeline.push_back(std::move(e));
    pose_known_ = false;
    return end;
  }

  const DatasetOptions& o_;
  const model::RobotModel& m_;
  Scenario& s_;
  Rng& r_;
  model::RecursiveDynamics ws_;
  JointVector q_;   // the pose at the start (taps and collisions are planned against it)
  JointVector c1_;  // receptor scale (the recognizer's c1)
  Eigen::MatrixXd jac_;
  bool locked_ = true;
  bool pose_known_ = true;  // no motion yet: the set point is still the initial pose
};

/// One finished scenario waiting for the writer.
struct Finished {
  log::JointLog log;
  /// The log compressed by the worker (run_parallel's `encode`), taking the place of `log`.
  std::optional<log::Hdf5EncodedLog> encoded;
  DatasetEntry entry;
  long long steps = 0;
  bool unstable = false;
  std::string message;
};

Finished simulate(const DatasetOptions& o, int index, const model::RobotModel& m) {
  const Scenario sc = draw_scenario(o, index, &m);
  ScenarioSummary r = Simulate(sc, &m);
  Finished f;
  f.steps = r.steps;
  f.unstable = !r.ok();
  f.message = r.message;
  f.entry.name = sc.name;
  f.entry.samples = r.log.size();
  f.entry.label_counts = r.label_counts;
  for (const Entry& e : sc.timeline) {
    if (e.kind == EntryKind::mode) continue;
    if (!f.entry.events.empty()) f.entry.events += ' ';
    f.entry.events += to_string(e.kind);
  }
  log::Metadata& meta = r.log.meta;
  meta.source = std::string(kDatasetGenerator) + " v" + std::to_string(kDatasetVersion) +
                " seed=" + std::to_string(o.seed) + " index=" + std::to_string(index) + "; " +
                meta.source;
  meta.extra["synth_generator"] = std::string(kDatasetGenerator);
  meta.extra["synth_version"] = std::to_string(kDatasetVersion);
  meta.extra["synth_seed"] = std::to_string(o.seed);
  meta.extra["synth_log_index"] = std::to_string(index);
  meta.extra["synth_scenario_version"] = std::to_string(kScenarioVersion);
  meta.extra["sim_torque_noise_scale"] = format_shortest(sc.torque_noise_scale);
  meta.extra["sim_events"] = f.entry.events;
  f.entry.estimator = meta.extra["tau_ext_estimator"];
  if (!o.all_channels) {
    for (log::Channel c : {log::Channel::tau_J, log::Channel::tau_ext_true}) {
      r.log.layout.set_channel(c, false);
      r.log.samples[c].resize(0, 0);
    }
  }
  f.log = std::move(r.log);
  return f;
}

/// Runs scenarios 0..count-1 on `threads` workers and hands them to `sink` in index order
/// from the calling thread. At most 2 x threads finished scenarios wait (bounded memory).
/// With `encode`, the workers also compress each log for the file (log::encode_hdf5_log), so the
/// single writing thread only stores chunks: deflate there capped the scaling at 2 threads.
DatasetSummary run_parallel(const DatasetOptions& o, const std::function<void(Finished&)>& sink,
                            const DatasetProgress& progress, const model::RobotModel* model,
                            bool encode) {
  o.validate();
  const auto wall0 = std::chrono::steady_clock::now();
  const model::RobotModel& m = model != nullptr ? *model : default_model();
  DatasetSummary out;
  out.options = o;
  const int window = 2 * o.threads;
  std::mutex mu;
  std::condition_variable cv;
  int next = 0, written = 0;
  bool stop = false;
  std::exception_ptr error;
  std::map<int, Finished> done;

  auto worker = [&] {
    // Its own copy of the model: KDL's joints cache their last pose in mutable members, so a
    // chain shared by the workers gave a log that depended on the scheduling (about 2 % of the
    // runs of sim.dataset's thread-count test).
    const model::RobotModel mine = m.clone();
    for (;;) {
      int i = 0;
      {
        std::unique_lock lock(mu);
        cv.wait(lock, [&] { return stop || next >= o.count || next < written + window; });
        if (stop || next >= o.count) return;
        i = next++;
      }
      try {
        Finished f = simulate(o, i, mine);
        if (encode && !f.unstable) f.encoded = log::encode_hdf5_log(std::move(f.log), o.hdf5);
        std::lock_guard lock(mu);
        done.emplace(i, std::move(f));
      } catch (...) {
        std::lock_guard lock(mu);
        if (!error) error = std::current_exception();
        stop = true;
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(o.threads));
  for (int k = 0; k < o.threads; ++k) pool.emplace_back(worker);

  try {
    for (int w = 0; w < o.count; ++w) {
      Finished f;
      {
        std::unique_lock lock(mu);
        cv.wait(lock, [&] { return stop || done.count(w) > 0; });
        if (done.count(w) == 0) break;  // stopped by an error
        f = std::move(done.at(w));
        done.erase(w);
      }
      if (f.unstable) {
        out.status = DatasetStatus::unstable;
        out.message = "scenario " + std::to_string(w) + " (" + f.entry.name + ", seed " +
                      std::to_string(o.seed) + "): " + f.message + "; nothing written";
        std::lock_guard lock(mu);
        stop = true;
        cv.notify_all();
        break;
      }
      out.steps += f.steps;
      out.samples += f.entry.samples;
      for (std::size_t k = 0; k < out.label_counts.size(); ++k)
        out.label_counts[k] += f.entry.label_counts[k];
      sink(f);
      out.entries.push_back(std::move(f.entry));
      {
        std::lock_guard lock(mu);
        written = w + 1;
      }
      cv.notify_all();
      if (progress) progress(w + 1, o.count);
    }
  } catch (...) {
    {
      std::lock_guard lock(mu);
      if (!error) error = std::current_exception();
      stop = true;
    }
    cv.notify_all();
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (out.ok()) {
    long long labels = 0;
    for (long long c : out.label_counts) labels += c;
    out.message = "simulated " + std::to_string(o.count) + " scenarios of " +
                  detail::fmtp(o.duration_s, 1) + " s (" + std::to_string(out.steps) + " steps), " +
                  std::to_string(out.samples) + " samples, " + std::to_string(labels) + " labels";
  }
  return out;
}

}  // namespace

Scenario draw_scenario(const DatasetOptions& o, int index, const model::RobotModel* model_in) {
  o.validate();
  const model::RobotModel& m = model_in != nullptr ? *model_in : default_model();
  const auto i = static_cast<std::uint64_t>(index);
  Scenario s;
  std::array<char, 16> idx{};
  std::snprintf(idx.data(), idx.size(), "%06d", index);
  s.name = o.name + "_" + idx.data();
  s.description = "dteach synth dataset --seed " + std::to_string(o.seed) + ", scenario " +
                  std::to_string(index);
  s.seed = Rng::stream(o.seed, i, kStreamSensorSeed).next_u64();
  s.duration_s = o.duration_s;
  s.log_hz = o.log_hz;
  if (m.dof() != static_cast<int>(s.receptor_scale.size()))
    s.receptor_scale.assign(static_cast<std::size_t>(m.dof()), 1.0);

  Rng rp = Rng::stream(o.seed, i, kStreamPose);
  s.initial_q.resize(static_cast<std::size_t>(m.dof()));
  for (int j = 0; j < m.dof(); ++j) {
    const auto& c = m.calibration().joints[static_cast<std::size_t>(j)];
    const double margin = o.pose_margin * (c.q_max - c.q_min);
    s.initial_q[static_cast<std::size_t>(j)] = rp.uniform(c.q_min + margin, c.q_max - margin);
  }

  Rng rr = Rng::stream(o.seed, i, kStreamRealism);
  s.torque_noise_scale = draw_unless_fixed(rr, o.torque_noise_scale);
  s.encoder_resolution = rr.uniform() < 0.5 ? 0.0 : draw_unless_fixed(rr, o.encoder_resolution);
  s.velocity_noise = draw_unless_fixed(rr, o.velocity_noise);
  const double u = rr.uniform();
  if (u < o.p_static_estimator) {
    s.estimator = estimator::Method::static_model;
  } else if (u < o.p_static_estimator + o.p_mismatched_observer) {
    s.inertia_scale = draw_unless_fixed(rr, o.inertia_scale);
    s.observer_gain = {draw_unless_fixed(rr, o.mismatched_gain)};
  }
  if (o.realism.enabled()) {
    s.realism = o.realism.name;
    s.realism_profile = o.realism;
    s.estimator = estimator::Method::momentum;
    s.inertia_scale = 1.0;
    s.observer_gain.clear();
  }

  Rng re = Rng::stream(o.seed, i, kStreamEvents);
  TimelineDrawer(o, m, s, re).run();
  return s;
}

std::string_view to_string(DatasetStatus s) noexcept {
  return s == DatasetStatus::ok ? "ok" : "unstable";
}

DatasetSummary GenerateDataset(const DatasetOptions& options, const std::filesystem::path& output,
                   const DatasetProgress& progress, const model::RobotModel* model) {
  options.validate();
  log::Hdf5Writer writer(output, options.hdf5);
  DatasetSummary s = run_parallel(
      options, [&](Finished& f) { writer.write_encoded(*f.encoded); }, progress, model, true);
  s.output = output;
  if (s.ok()) writer.commit();  // otherwise the writer's destructor removes the temporary file
  return s;
}

DatasetSummary GenerateDataset(const DatasetOptions& options, std::vector<log::JointLog>& logs,
                   const model::RobotModel* model) {
  logs.clear();
  return run_parallel(
      options, [&](Finished& f) { logs.push_back(std::move(f.log)); }, {}, model, false);
}

std::string DatasetSummary::brief_report() const {
  std::string r = std::string(kDatasetGenerator) + " v" + std::to_string(kDatasetVersion) +
                  " seed " + std::to_string(options.seed) + ", " + std::to_string(options.threads) +
                  " thread" + (options.threads == 1 ? "" : "s") + ": " +
                  std::string(to_string(status)) + ": " + message + "\n  labels:";
  for (int k = 0; k < log::kLabelKindCount; ++k) {
    const long long c = label_counts[static_cast<std::size_t>(k)];
    if (c > 0)
      r += " " + std::string(log::to_string(static_cast<log::LabelKind>(k))) + " " +
           std::to_string(c);
  }
  r += "\n  wall time " + detail::fmtp(wall_s, 2) + " s (" +
       detail::fmtp(wall_s > 0.0 ? static_cast<double>(steps) / wall_s : 0.0, 0) + " steps/s)\n";
  return r;
}

std::string DatasetSummary::full_report() const {
  std::string r = brief_report();
  for (const DatasetEntry& e : entries) {
    r += "  " + e.name + ": " + std::to_string(e.samples) + " samples, tau_ext " + e.estimator +
         "; " + e.events + "\n";
  }
  return r;
}

}  // namespace dteach::sim
