// Signal-level generator of labelled joint logs (see signals.hpp for the model).
#include "dteach/core/number.hpp"
#include "dteach/sim/signals.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <span>
#include <sstream>
#include <utility>
#include <variant>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/units.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::sim {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// The paper's zero-speed / zero-force window s [s]; the pseudo motion check uses it.
constexpr double kWindowS = 0.1;
/// A force-free robot is considered at rest this many admittance time constants after the last
/// human force (exp(-6) = 0.25 % of its speed is left, then faded to exactly zero).
constexpr double kDecayConstants = 6.0;
/// The pseudo_double_tap label extends this far around the two humps [s]: more than s, so the
/// recognizer's precondition window before the first hump lies inside the label.
constexpr double kPseudoMargin = 0.2;
/// Redraws allowed for a pseudo double tap before GenerateSignals() reports SignalStatus::infeasible.
constexpr int kMaxPseudoAttempts = 64;
/// Rate of the grid on which the pseudo motion check integrates (independent of the log's grid,
/// because the event's length must be known before it is placed on that grid) [Hz].
constexpr double kCheckRateHz = 1000.0;
/// The human keeps the arm near its home pose: once a joint is farther than this from
/// motion.home_pose, teaching directions of that joint point back towards it [rad].
constexpr double kWorkspaceRad = 0.5;
/// Limits that keep a typo from allocating the machine away.
constexpr double kMaxSamplesPerLog = 5e7;
constexpr int kMaxLogs = 100000;
constexpr int kMaxEventsPerLog = 1000000;

// Stream purposes: separate streams, so e.g. zero noise leaves every event unchanged.
constexpr std::uint64_t kStreamPlan = 1;
constexpr std::uint64_t kStreamJitter = 2;
constexpr std::uint64_t kStreamPose = 3;
constexpr std::uint64_t kStreamTauNoise = 4;
constexpr std::uint64_t kStreamDqNoise = 5;

std::string fmt(double v) {
  return format_shortest(v);
}

std::string fmtp(double v, int precision = 3) {
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", precision, v);
  return buf.data();
}

std::string show(const Range& r) { return "[" + fmt(r.lo) + ", " + fmt(r.hi) + "]"; }
std::string show(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
}
std::string_view shape_name(IntervalShape s) {
  return s == IntervalShape::normal ? "normal" : "uniform";
}

}  // namespace

// ------------------------------------------------------------------------------ option fields

namespace {

/// One option as its YAML key and a pointer into a SignalOptions: the single list that YAML
/// reading and writing share, so a new option cannot be readable but not writable.
using FieldPtr = std::variant<std::uint64_t*, int*, double*, bool*, Range*, std::vector<double>*,
                              IntervalShape*>;
struct Field {
  std::string_view key;
  FieldPtr ptr;
};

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

double joint_entry(const std::vector<double>& v, int j, double fallback = 0.0) {
  if (v.empty()) return fallback;
  return v.size() == 1 ? v[0] : v[static_cast<std::size_t>(j)];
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

// ----------------------------------------------------------------------------------------- YAML

namespace {

std::string yaml_where(std::string_view origin, const YAML::Node& n) {
  return yaml::where(std::string(origin), n);
}

[[noreturn]] void yaml_fail(std::string_view origin, const YAML::Node& n, std::string_view key,
                            const std::string& what) {
  throw ConfigError(yaml_where(origin, n) + ": key '" + display_value(key) + "': " + what);
}

double yaml_double(std::string_view origin, std::string_view key, const YAML::Node& n) {
  if (!n.IsScalar()) yaml_fail(origin, n, key, "expected a number");
  const std::string& s = n.Scalar();
  double v = 0.0;
  const char* first = s.data();
  if (!s.empty() && s[0] == '+') ++first;
  const auto res = std::from_chars(first, s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    yaml_fail(origin, n, key, "expected a number, got '" + display_value(s) + "'");
  }
  return v;
}

template <typename Int>
Int yaml_int(std::string_view origin, std::string_view key, const YAML::Node& n) {
  if (!n.IsScalar()) yaml_fail(origin, n, key, "expected an integer");
  const std::string& s = n.Scalar();
  Int v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    yaml_fail(origin, n, key, "expected an integer, got '" + display_value(s) + "'");
  }
  return v;
}

void yaml_set(std::string_view origin, std::string_view key, const YAML::Node& n, FieldPtr ptr) {
  struct V {
    std::string_view origin, key;
    const YAML::Node& n;
    void operator()(std::uint64_t* x) const { *x = yaml_int<std::uint64_t>(origin, key, n); }
    void operator()(int* x) const { *x = yaml_int<int>(origin, key, n); }
    void operator()(double* x) const { *x = yaml_double(origin, key, n); }
    void operator()(bool* x) const {
      if (n.IsScalar() && n.Scalar() == "true") {
        *x = true;
      } else if (n.IsScalar() && n.Scalar() == "false") {
        *x = false;
      } else {
        yaml_fail(origin, n, key, "expected true or false");
      }
    }
    void operator()(Range* x) const {
      if (!n.IsSequence() || n.size() != 2) yaml_fail(origin, n, key, "expected [lo, hi]");
      *x = Range{yaml_double(origin, key, n[0]), yaml_double(origin, key, n[1])};
    }
    void operator()(std::vector<double>* x) const {
      std::vector<double> v;
      if (n.IsSequence()) {
        for (const auto& e : n) v.push_back(yaml_double(origin, key, e));
      } else {
        v.push_back(yaml_double(origin, key, n));
      }
      *x = std::move(v);
    }
    void operator()(IntervalShape* x) const {
      if (n.IsScalar() && n.Scalar() == "uniform") {
        *x = IntervalShape::uniform;
      } else if (n.IsScalar() && n.Scalar() == "normal") {
        *x = IntervalShape::normal;
      } else {
        yaml_fail(origin, n, key, "expected uniform or normal");
      }
    }
  };
  std::visit(V{origin, key, n}, ptr);
}

void yaml_apply(std::string_view origin, const YAML::Node& map, const std::string& prefix,
                std::vector<Field>& table) {
  for (const auto& kv : yaml::entries(map, std::string(origin), prefix)) {
    std::string key = prefix;
    if (!key.empty()) key += '.';
    key += kv.first;
    auto exact =
        std::find_if(table.begin(), table.end(), [&](const Field& f) { return f.key == key; });
    if (exact != table.end()) {
      yaml_set(origin, key, kv.second, exact->ptr);
      continue;
    }
    const std::string group = key + ".";
    const bool is_group = std::any_of(table.begin(), table.end(), [&](const Field& f) {
      return f.key.size() > group.size() && f.key.compare(0, group.size(), group) == 0;
    });
    if (!is_group) yaml_fail(origin, kv.second, key, "unknown option");
    if (!kv.second.IsMap()) yaml_fail(origin, kv.second, key, "expected a map of options");
    yaml_apply(origin, kv.second, key, table);
  }
}

}  // namespace

SignalOptions options_from_yaml(std::string_view text, const SignalOptions& base,
                                std::string_view origin) {
  SignalOptions o = base;
  const YAML::Node root = yaml::parse(text, std::string(origin));
  if (root.IsNull()) return o;
  if (!root.IsMap()) yaml_fail(origin, root, "", "expected a map of options");
  auto table = field_table(o);
  yaml_apply(origin, root, "", table);
  return o;
}

SignalOptions load_options(const std::filesystem::path& file, const SignalOptions& base) {
  return options_from_yaml(read_text_file(file, "signal config file"), base,
                           "config '" + file.string() + "'");
}

std::string to_yaml(const SignalOptions& options, bool flow) {
  SignalOptions copy = options;
  const auto table = field_table(copy);
  std::string out;
  if (flow) {
    // Dotted keys keep the flow form flat and short; options_from_yaml reads both forms.
    out = "{";
    for (std::size_t i = 0; i < table.size(); ++i) {
      out += (i ? ", " : "") + std::string(table[i].key) + ": " + field_value_text(table[i].ptr);
    }
    return out + "}";
  }
  std::vector<std::string_view> open;  // groups of the previous key
  for (const auto& f : table) {
    std::vector<std::string_view> parts;
    std::string_view rest = f.key;
    for (auto dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
      parts.push_back(rest.substr(0, dot));
      rest.remove_prefix(dot + 1);
    }
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    for (std::size_t d = common; d < parts.size(); ++d) {
      out += std::string(2 * d, ' ') + std::string(parts[d]) + ":\n";
    }
    out += std::string(2 * parts.size(), ' ') + std::string(rest) + ": " + field_value_text(f.ptr) +
           "\n";
    open = parts;
  }
  return out;
}

std::string_view to_string(SignalStatus s) noexcept {
  switch (s) {
    case SignalStatus::ok:
      return "ok";
    case SignalStatus::infeasible:
      return "infeasible";
  }
  return "invalid";
}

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

std::string counts_text(const EventCounts& n) {
  return "double_tap " + std::to_string(n.double_tap) + ", single_tap " +
         std::to_string(n.single_tap) + ", pseudo_double_tap " +
         std::to_string(n.pseudo_double_tap) + ", push " + std::to_string(n.push) + ", teaching " +
         std::to_string(n.teaching);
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

std::string event_line(const EventTruth& e) {
  std::string s = "  " + fmtp(e.t_start) + ".." + fmtp(e.t_end) + " s " +
                  std::string(log::to_string(e.kind)) + " (" +
                  std::string(log::to_string(e.state)) + ")";
  if (e.joint > 0) s += " joint " + std::to_string(e.joint);
  switch (e.kind) {
    case log::LabelKind::double_tap:
    case log::LabelKind::single_tap:
      for (std::size_t i = 0; i < e.pulses.size(); ++i) {
        s += ", tap" + std::to_string(i + 1) + " " + fmtp(e.pulses[i].amplitude, 2) + " Nm/" +
             fmtp(1000.0 * e.pulses[i].duration, 0) + " ms at " + fmtp(e.pulses[i].t_peak);
      }
      if (e.pulses.size() == 2) {
        s += ", interval " + fmtp(e.interval_s) + " s, ratio " + fmtp(e.amplitude_ratio, 2);
      }
      s += ", resonance " + fmtp(e.resonance_hz, 1) + " Hz zeta " + fmtp(e.damping_ratio, 3) +
           " rebound " + fmtp(e.rebound, 2);
      if (e.state == log::BehaviorState::force_free) {
        s += ", preamble " + fmtp(e.force_nm, 1) + " Nm settle " + fmtp(e.settle_s, 2) + " s";
      }
      break;
    case log::LabelKind::pseudo_double_tap:
      s += ", cruise " + fmtp(e.force_nm, 1) + " Nm, humps " + fmtp(e.pulses[0].amplitude, 2) +
           "/" + fmtp(e.pulses[1].amplitude, 2) + " Nm, interval " + fmtp(e.interval_s) +
           " s, min motion " + fmtp(e.min_motion_deg, 2) + " deg/0.1 s, draws " +
           std::to_string(e.attempts);
      break;
    case log::LabelKind::push:
      s += ", plateau " + fmtp(e.force_nm, 2) + " Nm, ramps " + fmtp(e.ramp_up_s, 2) + "/" +
           fmtp(e.ramp_down_s, 2) + " s, plateau " + fmtp(e.plateau_s, 2) + " s";
      break;
    default:
      s += ", force " + fmtp(e.force_nm, 1) + " Nm for " + fmtp(e.plateau_s, 2) + " s";
      break;
  }
  return s + "\n";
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

std::string SignalSummary::brief_report() const {
  const SignalOptions& o = options;
  long long samples = 0;
  for (const auto& l : logs) samples += static_cast<long long>(l.size());
  std::string s = std::string(kSignalsGenerator) + " v" + std::to_string(kSignalsVersion) +
                  " seed " + std::to_string(o.seed) + ": " + std::to_string(o.logs) + " logs x " +
                  fmt(o.duration_s) + " s at " + fmt(o.rate_hz) + " Hz (jitter " + fmt(o.jitter) +
                  "), dof " + std::to_string(o.dof) + ", " + std::to_string(samples) +
                  " samples: " + std::string(to_string(status)) + "\n";
  if (!ok()) return s + "  " + message + "\n";
  s += "  events per log: " + counts_text(o.counts()) + "\n  labels:";
  for (int k = 0; k < log::kLabelKindCount; ++k) {
    const long long c = label_counts[static_cast<std::size_t>(k)];
    if (c > 0)
      s += " " + std::string(log::to_string(static_cast<log::LabelKind>(k))) + " " +
           std::to_string(c);
  }
  return s + "\n";
}

std::string SignalSummary::full_report() const {
  std::string s = brief_report();
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const auto& l = logs[i];
    s += "log " + l.meta.name + ": " + std::to_string(l.size()) + " samples, t " + fmtp(l.t()[0]) +
         ".." + fmtp(l.t()[l.size() - 1]) + " s, " + std::to_string(l.labels.size()) +
         " labels, q0 " + show(truth[i].q0) + "\n";
    for (const auto& e : truth[i].events) s += event_line(e);
  }
  return s;
}

}  // namespace dteach::sim
