// Signal generator options: the option table, validation and event counts (signals.hpp).
#include "dteach/sim/signals.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <variant>

#include "dteach/core/error.hpp"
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
  return "double_tap " + std::to_string(n.double_tap) + ", single_tap " +
         std::to_string(n.single_tap) + ", pseudo_double_tap " +
         std::to_string(n.pseudo_double_tap) + ", push " + std::to_string(n.push) + ", teaching " +
         std::to_string(n.teaching);
}

}  // namespace detail

// ------------------------------------------------------------------------------ option fields

namespace {




// ----------------------------------------------------------------------------------- validation

[[noreturn]] void fail(std::string_view field, const std::string& value, std::string_view rule) {
  throw ConfigError("signal option " + std::string(field) + " = " + value + ": " +
                    std::string(rule));
}

void check_value(std::string_view field, double v, double min, bool min_open, double max,
                 bool max_open) {
  const bool ok =
      std::isfinite(v) && (min_open ? v > min : v >= min) && (max_open ? v < max : v <= max);
  if (!ok) {
    std::string rule = "must be finite";
    if (std::isfinite(min)) rule += std::string(min_open ? " and > " : " and >= ") + fmt(min);
    if (std::isfinite(max)) rule += std::string(max_open ? " and < " : " and <= ") + fmt(max);
    fail(field, fmt(v), rule);
  }
}

void check_min(std::string_view field, double v, double min, bool open) {
  check_value(field, v, min, open, std::numeric_limits<double>::infinity(), false);
}

/// lo and hi finite, lo <= hi, lo above `min` and hi below `max`.
void check_range(std::string_view field, const Range& r, double min, bool min_open,
                 double max = std::numeric_limits<double>::infinity(), bool max_open = false) {
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
    fail(field, show(r), "lo and hi must be finite");
  if (r.lo > r.hi) fail(field, show(r), "lo must be <= hi");
  if (min_open ? !(r.lo > min) : !(r.lo >= min)) {
    fail(field, show(r), std::string(min_open ? "lo must be > " : "lo must be >= ") + fmt(min));
  }
  if (std::isfinite(max) && (max_open ? !(r.hi < max) : !(r.hi <= max))) {
    fail(field, show(r), std::string(max_open ? "hi must be < " : "hi must be <= ") + fmt(max));
  }
}

/// A per-joint list: `dof` entries, or one (all joints), or (when allowed) none.
void check_joint_list(std::string_view field, const std::vector<double>& v, int dof,
                      bool allow_empty, double min, bool min_open) {
  const auto n = v.size();
  if (!(n == static_cast<std::size_t>(dof) || n == 1 || (allow_empty && n == 0))) {
    fail(field, show(v),
         "must have dof (" + std::to_string(dof) + ") entries or one" +
             (allow_empty ? " or none" : ""));
  }
  for (double x : v) {
    if (!std::isfinite(x) || (min_open ? !(x > min) : !(x >= min))) {
      fail(field, show(v),
           std::string("every entry must be finite and ") + (min_open ? "> " : ">= ") + fmt(min));
    }
  }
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
  double locked_double = 0, force_free_double = 0, single = 0, push = 0, teaching = 0, pseudo = 0;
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
  return c;
}

log::Index SignalOptions::samples_per_log() const {
  const double n = std::floor(duration_s * rate_hz + 1e-9) + 1.0;
  if (!std::isfinite(n) || n < 1.0 || n > kMaxSamplesPerLog) return 0;
  return static_cast<log::Index>(n);
}

void SignalOptions::validate() const {
  if (logs < 1 || logs > kMaxLogs) {
    fail("logs", std::to_string(logs), "must be in 1.." + std::to_string(kMaxLogs));
  }
  check_value("rate_hz", rate_hz, 0.0, true, 1e5, false);
  check_min("duration_s", duration_s, 0.0, true);
  if (duration_s * rate_hz > kMaxSamplesPerLog) {
    fail("duration_s", fmt(duration_s),
         "duration_s * rate_hz must be <= " + fmt(kMaxSamplesPerLog) + " samples per log");
  }
  check_value("jitter", jitter, 0.0, false, 0.9, false);
  if (dof < 1 || dof > kMaxJoints) {
    fail("dof", std::to_string(dof), "must be in 1.." + std::to_string(kMaxJoints));
  }
  if (joint_scale.size() != static_cast<std::size_t>(dof)) {
    fail("joint_scale", show(joint_scale), "must have dof (" + std::to_string(dof) + ") entries");
  }
  check_joint_list("joint_scale", joint_scale, dof, false, 0.0, true);
  check_min("lead_in_s", lead_in_s, 1.0 / rate_hz, false);
  check_min("min_gap_s", min_gap_s, 0.0, true);

  const std::pair<std::string_view, const EventRate*> rates[] = {
      {"events.double_tap", &events.double_tap},
      {"events.single_tap", &events.single_tap},
      {"events.pseudo_double_tap", &events.pseudo_double_tap},
      {"events.push", &events.push},
      {"events.teaching", &events.teaching}};
  for (const auto& [name, r] : rates) {
    const std::string base(name);
    check_value(base + ".per_minute", r->per_minute, 0.0, false, 1e4, false);
    if (r->count < -1 || r->count > kMaxEventsPerLog) {
      fail(base + ".count", std::to_string(r->count),
           "must be -1 (use per_minute) or in 0.." + std::to_string(kMaxEventsPerLog));
    }
    if (derived_count(*r, duration_s) < 0) {
      fail(base + ".per_minute", fmt(r->per_minute),
           "gives more than " + std::to_string(kMaxEventsPerLog) + " events per log");
    }
  }

  const TapOptions& t = tap;
  check_range("tap.duration_s", t.duration_s, 0.0, true);
  check_range("tap.peak_ratio", t.peak_ratio, 0.0, true);
  check_range("tap.interval.range", t.interval.range, 0.0, true);
  if (t.interval.range.lo < t.duration_s.hi) {
    fail("tap.interval.range", show(t.interval.range),
         "lo must be >= tap.duration_s.hi (" + fmt(t.duration_s.hi) +
             ") so the two taps of a double tap cannot overlap");
  }
  if (t.interval.shape == IntervalShape::normal) {
    check_value("tap.interval.mean", t.interval.mean, t.interval.range.lo, false,
                t.interval.range.hi, false);
    check_min("tap.interval.stddev", t.interval.stddev, 0.0, true);
  }
  check_range("tap.second_ratio", t.second_ratio, 0.0, true);
  check_range("tap.resonance_hz", t.resonance_hz, 0.0, true);
  check_range("tap.damping_ratio", t.damping_ratio, 0.0, true, 1.0, true);
  check_range("tap.rebound", t.rebound, 0.0, false, 1.0, false);
  check_value("tap.cross_gain_max", t.cross_gain_max, 0.0, false, 1.0, true);
  check_value("tap.tail_cutoff", t.tail_cutoff, 0.0, true, 1.0, true);

  check_range("stop.force_nm", stop.force_nm, 0.0, false);
  check_range("stop.ramp_s", stop.ramp_s, 0.0, true);
  check_range("stop.cruise_s", stop.cruise_s, 0.0, false);
  check_range("stop.stop_s", stop.stop_s, 0.0, true);
  check_range("stop.settle_s", stop.settle_s, 0.0, false);

  check_range("push.ramp_s", push.ramp_s, 0.0, true);
  check_range("push.plateau_s", push.plateau_s, 0.0, false);
  check_range("push.peak_ratio", push.peak_ratio, 0.0, true);
  check_value("push.fluctuation", push.fluctuation, 0.0, false, 0.5, true);

  check_range("teaching.ramp_s", teaching.ramp_s, 0.0, true);
  check_range("teaching.duration_s", teaching.duration_s, 0.0, true);
  if (teaching.duration_s.lo < 2.0 * teaching.ramp_s.hi) {
    fail("teaching.duration_s", show(teaching.duration_s),
         "lo must be >= 2 * teaching.ramp_s.hi (" + fmt(2.0 * teaching.ramp_s.hi) +
             ") so both ramps fit");
  }
  check_range("teaching.force_nm", teaching.force_nm, 0.0, false);
  check_range("teaching.modulation_hz", teaching.modulation_hz, 0.0, false);

  check_range("pseudo.force_nm", pseudo.force_nm, 0.0, false);
  check_range("pseudo.ramp_s", pseudo.ramp_s, 0.0, true);
  check_range("pseudo.cruise_s", pseudo.cruise_s, 2.0 * kPseudoMargin, false);
  check_range("pseudo.hump_duration_s", pseudo.hump_duration_s, 0.0, true);
  check_range("pseudo.interval_s", pseudo.interval_s, 0.0, true);
  if (pseudo.interval_s.lo < pseudo.hump_duration_s.hi) {
    fail("pseudo.interval_s", show(pseudo.interval_s),
         "lo must be >= pseudo.hump_duration_s.hi (" + fmt(pseudo.hump_duration_s.hi) +
             ") so the two humps cannot overlap");
  }
  check_range("pseudo.peak_ratio", pseudo.peak_ratio, 0.0, true);
  check_range("pseudo.second_ratio", pseudo.second_ratio, 0.0, true);
  check_min("pseudo.min_motion_deg", pseudo.min_motion_deg, 0.0, false);

  check_min("motion.damping_per_scale", motion.damping_per_scale, 0.0, true);
  check_value("motion.time_constant_s", motion.time_constant_s, 0.0, true, 10.0, false);
  check_joint_list("motion.home_pose", motion.home_pose, dof, true,
                   -std::numeric_limits<double>::max(), false);
  check_value("motion.pose_spread_rad", motion.pose_spread_rad, 0.0, false, kPi, false);

  check_joint_list("noise.tau_std", noise.tau_std, dof, false, 0.0, false);
  check_min("noise.dq_std", noise.dq_std, 0.0, false);

  const EventCounts c = counts();
  if (c.double_tap == 0 && c.teaching + c.pseudo_double_tap > 0) {
    fail("events.double_tap", std::to_string(c.double_tap) + " per log",
         "teaching and pseudo double taps happen in force_free stretches, which only follow a "
         "double tap (every double tap toggles locked <-> force_free): need >= 1 double tap");
  }

  // Worst case of every episode back to back, so GenerateSignals() can always place them.
  const WorstCase w = worst_case(*this);
  const int dt_locked = (c.double_tap + 1) / 2;
  const int dt_free = c.double_tap / 2;
  const double need = lead_in_s + c.total() * min_gap_s + dt_locked * w.locked_double +
                      dt_free * w.force_free_double + c.single_tap * w.single + c.push * w.push +
                      c.teaching * w.teaching + c.pseudo_double_tap * w.pseudo;
  const double available = static_cast<double>(samples_per_log() - 1) / rate_hz;
  if (need > available) {
    fail("duration_s", fmt(duration_s),
         "too short for " + std::to_string(c.total()) + " events per log: the worst case needs " +
             fmtp(need, 1) +
             " s (raise duration_s, lower events.*, or narrow the duration ranges)");
  }
}


}  // namespace dteach::sim
