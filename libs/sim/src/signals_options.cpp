// Signal generator options: the option table, validation and event counts (signals.hpp).
#include "dteach/sim/signals.hpp"

#include <cmath>
#include <string>
#include <variant>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"
#include "signals_detail.hpp"

namespace dteach::sim {

using namespace detail;  // NOLINT(google-build-using-namespace): the files' private header

namespace detail {

std::vector<Field> field_table(SignalOptions& o) {
  std::vector<Field> f = {
      {"seed", &o.seed},
      {"logs", &o.logs},
      {"duration_s", &o.duration_s},
      {"rate_hz", &o.rate_hz},
      {"jitter", &o.jitter},
      {"dof", &o.dof},
      {"joint_scale", &o.joint_scale},
      {"lead_in_s", &o.lead_in_s},
      {"min_gap_s", &o.min_gap_s},
      {"write_tau_ext_true", &o.write_tau_ext_true},
      {"events.double_tap.per_minute", &o.events.double_tap.per_minute},
      {"events.double_tap.count", &o.events.double_tap.count},
      {"events.single_tap.per_minute", &o.events.single_tap.per_minute},
      {"events.single_tap.count", &o.events.single_tap.count},
      {"events.pseudo_double_tap.per_minute", &o.events.pseudo_double_tap.per_minute},
      {"events.pseudo_double_tap.count", &o.events.pseudo_double_tap.count},
      {"events.push.per_minute", &o.events.push.per_minute},
      {"events.push.count", &o.events.push.count},
      {"events.teaching.per_minute", &o.events.teaching.per_minute},
      {"events.teaching.count", &o.events.teaching.count},
      {"events.fast_double_tap.per_minute", &o.events.fast_double_tap.per_minute, true},
      {"events.fast_double_tap.count", &o.events.fast_double_tap.count, true},
      {"tap.duration_s", &o.tap.duration_s},
      {"tap.peak_ratio", &o.tap.peak_ratio},
      {"tap.interval.shape", &o.tap.interval.shape},
      {"tap.interval.range", &o.tap.interval.range},
      {"tap.interval.mean", &o.tap.interval.mean},
      {"tap.interval.stddev", &o.tap.interval.stddev},
      {"tap.second_ratio", &o.tap.second_ratio},
      {"tap.resonance_hz", &o.tap.resonance_hz},
      {"tap.damping_ratio", &o.tap.damping_ratio},
      {"tap.rebound", &o.tap.rebound},
      {"tap.cross_gain_max", &o.tap.cross_gain_max},
      {"tap.tail_cutoff", &o.tap.tail_cutoff},
      {"tap.fast_interval", &o.tap.fast_interval, true},
      {"tap.resonance_per_log", &o.tap.resonance_per_log, true},
      {"stop.force_nm", &o.stop.force_nm},
      {"stop.ramp_s", &o.stop.ramp_s},
      {"stop.cruise_s", &o.stop.cruise_s},
      {"stop.stop_s", &o.stop.stop_s},
      {"stop.settle_s", &o.stop.settle_s},
      {"push.ramp_s", &o.push.ramp_s},
      {"push.plateau_s", &o.push.plateau_s},
      {"push.peak_ratio", &o.push.peak_ratio},
      {"push.fluctuation", &o.push.fluctuation},
      {"teaching.duration_s", &o.teaching.duration_s},
      {"teaching.force_nm", &o.teaching.force_nm},
      {"teaching.ramp_s", &o.teaching.ramp_s},
      {"teaching.modulation_hz", &o.teaching.modulation_hz},
      {"pseudo.force_nm", &o.pseudo.force_nm},
      {"pseudo.ramp_s", &o.pseudo.ramp_s},
      {"pseudo.cruise_s", &o.pseudo.cruise_s},
      {"pseudo.hump_duration_s", &o.pseudo.hump_duration_s},
      {"pseudo.interval_s", &o.pseudo.interval_s},
      {"pseudo.peak_ratio", &o.pseudo.peak_ratio},
      {"pseudo.second_ratio", &o.pseudo.second_ratio},
      {"pseudo.min_motion_deg", &o.pseudo.min_motion_deg},
      {"motion.damping_per_scale", &o.motion.damping_per_scale},
      {"motion.time_constant_s", &o.motion.time_constant_s},
      {"motion.home_pose", &o.motion.home_pose},
      {"motion.pose_spread_rad", &o.motion.pose_spread_rad},
      {"noise.tau_std", &o.noise.tau_std},
      {"noise.dq_std", &o.noise.dq_std},
  };
  return f;
}

std::string field_value_text(const FieldPtr& p) {
  struct V {
    std::string operator()(const std::uint64_t* x) const { return std::to_string(*x); }
    std::string operator()(const int* x) const { return std::to_string(*x); }
    std::string operator()(const double* x) const { return fmt(*x); }
    std::string operator()(const bool* x) const { return *x ? "true" : "false"; }
    std::string operator()(const Range* x) const { return show(*x); }
    std::string operator()(const std::vector<double>* x) const { return show(*x); }
    std::string operator()(const IntervalShape* x) const { return std::string(shape_name(*x)); }
  };
  return std::visit(V{}, p);
}

double joint_entry(const std::vector<double>& v, int j, double fallback) {
  if (v.empty()) return fallback;
  return v.size() == 1 ? v[0] : v[static_cast<std::size_t>(j)];
}

std::string counts_text(const EventCounts& n) {
  std::string s = "double_tap " + std::to_string(n.double_tap) + ", single_tap " +
                  std::to_string(n.single_tap) + ", pseudo_double_tap " +
                  std::to_string(n.pseudo_double_tap) + ", push " + std::to_string(n.push) +
                  ", teaching " + std::to_string(n.teaching);
  // Only when present: the metadata of logs without fast double taps keeps its bytes.
  if (n.fast_double_tap > 0) s += ", fast_double_tap " + std::to_string(n.fast_double_tap);
  return s;
}

}  // namespace detail

// ------------------------------------------------------------------------------ option fields

namespace {




// ----------------------------------------------------------------------------------- validation

/// A drawn range: finite, lo <= hi, lo above `lo` and hi below `hi`; each way to fail says
/// which end broke which bound.
void check_range(const Validator& v, std::string_view field, const Range& r, Bound lo,
                 Bound hi = unbounded()) {
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
    v.fail(field, show(r), "lo and hi must be finite");
  if (r.lo > r.hi) v.fail(field, show(r), "lo must be <= hi");
  if (lo.open ? !(r.lo > lo.value) : !(r.lo >= lo.value)) {
    v.fail(field, show(r), std::string(lo.open ? "lo must be > " : "lo must be >= ") + fmt(lo.value));
  }
  if (std::isfinite(hi.value) && (hi.open ? !(r.hi < hi.value) : !(r.hi <= hi.value))) {
    v.fail(field, show(r), std::string(hi.open ? "hi must be < " : "hi must be <= ") + fmt(hi.value));
  }
}

/// A per-joint list: `dof` entries, or one (all joints), or (when allowed) none; every entry
/// within [lo, hi] (entry j named "<field>[j+1]").
void check_joint_list(const Validator& v, std::string_view field, const std::vector<double>& list,
                      int dof, bool allow_empty, Bound lo, Bound hi = unbounded()) {
  const auto n = list.size();
  if (!(n == static_cast<std::size_t>(dof) || n == 1 || (allow_empty && n == 0))) {
    v.fail(field, show(list),
           "must have dof (" + std::to_string(dof) + ") entries or one" +
               (allow_empty ? " or none" : ""));
  }
  v.in_range_each(field, list, lo, hi);
}

int derived_count(const EventRate& r, double duration_s) {
  if (r.count >= 0) return r.count;
  const double x = r.per_minute * duration_s / 60.0;
  if (!std::isfinite(x) || x < 0.0 || x > kMaxEventsPerLog) return -1;
  return static_cast<int>(std::llround(x));
}

/// Upper bounds of every episode's length under the options' ranges [s], shared by validate()
/// (fit check) and the report.
struct WorstCase {
  double locked_double = 0, force_free_double = 0, single = 0, push = 0, teaching = 0, pseudo = 0,
         fast = 0;
};

WorstCase worst_case(const SignalOptions& o) {
  const TapOptions& t = o.tap;
  const double decay = kDecayConstants * o.motion.time_constant_s;
  const double tail =
      std::log(1.0 / t.tail_cutoff) / (t.damping_ratio.lo * kTwoPi * t.resonance_hz.lo);
  const double double_core = t.interval.range.hi + t.duration_s.hi + tail;
  const double single_core = t.duration_s.hi + tail;
  const double preamble =
      o.stop.ramp_s.hi + o.stop.cruise_s.hi + o.stop.stop_s.hi + o.stop.settle_s.hi;
  WorstCase w;
  w.locked_double = double_core;
  w.force_free_double =
      preamble + std::max(double_core, t.interval.range.hi + t.duration_s.hi + decay);
  w.single = std::max(single_core, preamble + std::max(single_core, t.duration_s.hi + decay));
  const double fast_core = t.fast_interval.hi + t.duration_s.hi + tail;
  w.fast = preamble + std::max(fast_core, t.fast_interval.hi + t.duration_s.hi + decay);
  w.push = 2.0 * o.push.ramp_s.hi + o.push.plateau_s.hi;
  w.teaching = o.teaching.duration_s.hi + decay;
  w.pseudo = 2.0 * o.pseudo.ramp_s.hi + 2.0 * o.pseudo.cruise_s.hi + o.pseudo.hump_duration_s.hi +
             o.pseudo.interval_s.hi + decay;
  return w;
}

}  // namespace

EventCounts SignalOptions::counts() const {
  EventCounts c;
  c.double_tap = derived_count(events.double_tap, duration_s);
  c.single_tap = derived_count(events.single_tap, duration_s);
  c.pseudo_double_tap = derived_count(events.pseudo_double_tap, duration_s);
  c.push = derived_count(events.push, duration_s);
  c.teaching = derived_count(events.teaching, duration_s);
  c.fast_double_tap = derived_count(events.fast_double_tap, duration_s);
  return c;
}

log::Index SignalOptions::samples_per_log() const {
  const double n = std::floor(duration_s * rate_hz + 1e-9) + 1.0;
  if (!std::isfinite(n) || n < 1.0 || n > kMaxSamplesPerLog) return 0;
  return static_cast<log::Index>(n);
}

void SignalOptions::validate() const {
  const Validator v("signal option");
  const auto range = [&v](std::string_view field, const Range& r, Bound lo,
                          Bound hi = unbounded()) { check_range(v, field, r, lo, hi); };
  if (logs < 1 || logs > kMaxLogs) {
    v.fail("logs", std::to_string(logs), "must be in 1.." + std::to_string(kMaxLogs));
  }
  v.in_range("rate_hz", rate_hz, above(0.0), at_most(1e5));
  v.positive("duration_s", duration_s);
  if (duration_s * rate_hz > kMaxSamplesPerLog) {
    v.fail("duration_s", duration_s,
           "duration_s * rate_hz must be <= " + fmt(kMaxSamplesPerLog) + " samples per log");
  }
  v.in_range("jitter", jitter, at_least(0.0), at_most(0.9));
  if (dof < 1 || dof > kMaxJoints) {
    v.fail("dof", std::to_string(dof), "must be in 1.." + std::to_string(kMaxJoints));
  }
  if (joint_scale.size() != static_cast<std::size_t>(dof)) {
    v.fail("joint_scale", show(joint_scale), "must have dof (" + std::to_string(dof) + ") entries");
  }
  v.positive_each("joint_scale", joint_scale);
  v.in_range("lead_in_s", lead_in_s, at_least(1.0 / rate_hz), unbounded());
  v.positive("min_gap_s", min_gap_s);

  const std::pair<std::string_view, const EventRate*> rates[] = {
      {"events.double_tap", &events.double_tap},
      {"events.single_tap", &events.single_tap},
      {"events.pseudo_double_tap", &events.pseudo_double_tap},
      {"events.push", &events.push},
      {"events.teaching", &events.teaching},
      {"events.fast_double_tap", &events.fast_double_tap}};
  for (const auto& [name, r] : rates) {
    const std::string base(name);
    v.in_range(base + ".per_minute", r->per_minute, at_least(0.0), at_most(1e4));
    if (r->count < -1 || r->count > kMaxEventsPerLog) {
      v.fail(base + ".count", std::to_string(r->count),
             "must be -1 (use per_minute) or in 0.." + std::to_string(kMaxEventsPerLog));
    }
    if (derived_count(*r, duration_s) < 0) {
      v.fail(base + ".per_minute", r->per_minute,
             "gives more than " + std::to_string(kMaxEventsPerLog) + " events per log");
    }
  }

  const TapOptions& t = tap;
  range("tap.duration_s", t.duration_s, above(0.0));
  range("tap.peak_ratio", t.peak_ratio, above(0.0));
  range("tap.interval.range", t.interval.range, above(0.0));
  if (t.interval.range.lo < t.duration_s.hi) {
    v.fail("tap.interval.range", show(t.interval.range),
           "lo must be >= tap.duration_s.hi (" + fmt(t.duration_s.hi) +
               ") so the two taps of a double tap cannot overlap");
  }
  if (t.interval.shape == IntervalShape::normal) {
    v.in_range("tap.interval.mean", t.interval.mean, at_least(t.interval.range.lo),
               at_most(t.interval.range.hi));
    v.positive("tap.interval.stddev", t.interval.stddev);
  }
  range("tap.second_ratio", t.second_ratio, above(0.0));
  range("tap.resonance_hz", t.resonance_hz, above(0.0));
  range("tap.damping_ratio", t.damping_ratio, above(0.0), below(1.0));
  range("tap.rebound", t.rebound, at_least(0.0), at_most(1.0));
  v.in_range("tap.cross_gain_max", t.cross_gain_max, at_least(0.0), below(1.0));
  v.in_range("tap.tail_cutoff", t.tail_cutoff, above(0.0), below(1.0));
  range("tap.fast_interval", t.fast_interval, above(0.0));
  if (t.fast_interval.lo < t.duration_s.hi) {
    v.fail("tap.fast_interval", show(t.fast_interval),
           "lo must be >= tap.duration_s.hi (" + fmt(t.duration_s.hi) +
               ") so the two taps of a fast double tap cannot overlap");
  }
  if (t.fast_interval.hi > t.interval.range.lo) {
    v.fail("tap.fast_interval", show(t.fast_interval),
           "hi must be <= tap.interval.range.lo (" + fmt(t.interval.range.lo) +
               ") so a fast double tap (a negative) is never as slow as a double tap");
  }

  range("stop.force_nm", stop.force_nm, at_least(0.0));
  range("stop.ramp_s", stop.ramp_s, above(0.0));
  range("stop.cruise_s", stop.cruise_s, at_least(0.0));
  range("stop.stop_s", stop.stop_s, above(0.0));
  range("stop.settle_s", stop.settle_s, at_least(0.0));

  range("push.ramp_s", push.ramp_s, above(0.0));
  range("push.plateau_s", push.plateau_s, at_least(0.0));
  range("push.peak_ratio", push.peak_ratio, above(0.0));
  v.in_range("push.fluctuation", push.fluctuation, at_least(0.0), below(0.5));

  range("teaching.ramp_s", teaching.ramp_s, above(0.0));
  range("teaching.duration_s", teaching.duration_s, above(0.0));
  if (teaching.duration_s.lo < 2.0 * teaching.ramp_s.hi) {
    v.fail("teaching.duration_s", show(teaching.duration_s),
           "lo must be >= 2 * teaching.ramp_s.hi (" + fmt(2.0 * teaching.ramp_s.hi) +
               ") so both ramps fit");
  }
  range("teaching.force_nm", teaching.force_nm, at_least(0.0));
  range("teaching.modulation_hz", teaching.modulation_hz, at_least(0.0));

  range("pseudo.force_nm", pseudo.force_nm, at_least(0.0));
  range("pseudo.ramp_s", pseudo.ramp_s, above(0.0));
  range("pseudo.cruise_s", pseudo.cruise_s, at_least(2.0 * kPseudoMargin));
  range("pseudo.hump_duration_s", pseudo.hump_duration_s, above(0.0));
  range("pseudo.interval_s", pseudo.interval_s, above(0.0));
  if (pseudo.interval_s.lo < pseudo.hump_duration_s.hi) {
    v.fail("pseudo.interval_s", show(pseudo.interval_s),
           "lo must be >= pseudo.hump_duration_s.hi (" + fmt(pseudo.hump_duration_s.hi) +
               ") so the two humps cannot overlap");
  }
  range("pseudo.peak_ratio", pseudo.peak_ratio, above(0.0));
  range("pseudo.second_ratio", pseudo.second_ratio, above(0.0));
  v.non_negative("pseudo.min_motion_deg", pseudo.min_motion_deg);

  v.positive("motion.damping_per_scale", motion.damping_per_scale);
  v.in_range("motion.time_constant_s", motion.time_constant_s, above(0.0), at_most(10.0));
  check_joint_list(v, "motion.home_pose", motion.home_pose, dof, true, unbounded());
  v.in_range("motion.pose_spread_rad", motion.pose_spread_rad, at_least(0.0), at_most(kPi));

  check_joint_list(v, "noise.tau_std", noise.tau_std, dof, false, at_least(0.0));
  v.non_negative("noise.dq_std", noise.dq_std);

  const EventCounts c = counts();
  if (c.double_tap == 0 && c.teaching + c.pseudo_double_tap > 0) {
    v.fail("events.double_tap", std::to_string(c.double_tap) + " per log",
           "teaching and pseudo double taps happen in force_free stretches, which only follow a "
           "double tap (every double tap toggles locked <-> force_free): need >= 1 double tap");
  }

  // Worst case of every episode back to back, so GenerateSignals() can always place them.
  const WorstCase w = worst_case(*this);
  const int dt_locked = (c.double_tap + 1) / 2;
  const int dt_free = c.double_tap / 2;
  const double need = lead_in_s + c.total() * min_gap_s + dt_locked * w.locked_double +
                      dt_free * w.force_free_double + c.single_tap * w.single + c.push * w.push +
                      c.teaching * w.teaching + c.pseudo_double_tap * w.pseudo +
                      c.fast_double_tap * w.fast;
  const double available = static_cast<double>(samples_per_log() - 1) / rate_hz;
  if (need > available) {
    v.fail("duration_s", duration_s,
           "too short for " + std::to_string(c.total()) + " events per log: the worst case needs " +
               fmtp(need, 1) +
               " s (raise duration_s, lower events.*, or narrow the duration ranges)");
  }
}


}  // namespace dteach::sim
