// Sanity checks of a log's units and ranges (docs/formats.md "Sanity checks").
#include "dteach/log/sanity.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <numbers>

#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::log {

namespace {

std::string num(double v) {
  // Four significant digits: enough to recognise a unit mistake, short in a message.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// The unit a median step in seconds suggests the timestamps really have.
/// The unit of a time column whose median step is `raw` in its own numbers (the thresholds take a
/// robot's log at 1 Hz to 10 kHz).
std::string unit_guess(double raw) {
  if (raw >= 1e5) return "ns";
  if (raw >= 1e2) return "us";
  return "ms";
}

struct JointStats {
  double min = INFINITY, max = -INFINITY, min_t = 0, max_t = 0, absmax = 0, absmax_t = 0;
  double first = 0;
  bool constant = true;
  void add(double v, double t, bool first_sample) {
    if (first_sample) first = v;
    if (v != first) constant = false;
    if (v < min) { min = v; min_t = t; }
    if (v > max) { max = v; max_t = t; }
    if (std::abs(v) > absmax) { absmax = std::abs(v); absmax_t = t; }
  }
};

bool has(const std::vector<double>& v, int j) {
  return static_cast<int>(v.size()) > j && v[static_cast<std::size_t>(j)] > 0.0;
}

}  // namespace

void SanityOptions::validate() const {
  const Validator v("sanity option");
  if (max_samples < 2) v.fail("max_samples", std::to_string(max_samples), "must be >= 2");
  v.non_negative("q_range_tolerance", q_range_tolerance);
  v.in_range("limit_factor", limit_factor, at_least(1.0), unbounded());
}

std::vector<SanityFinding> check_sanity(LogReader& reader, const RobotLimits* limits,
                                        const SanityOptions& options) {
  options.validate();
  const LogHeader& h = reader.header();
  const int dof = h.layout.dof;
  Where where;
  where.file = h.ref.file.string();
  where.log = h.ref.log;
  std::vector<SanityFinding> out;
  const auto add = [&](Severity s, const std::string& column, const std::string& what) {
    Where w = where;
    w.column = column;
    out.push_back({s, context_message(w, what)});
  };

  std::vector<double> steps;
  std::array<std::vector<JointStats>, kChannelCount> stats;
  for (Channel c : kAllChannels) {
    if (h.layout.has_channel(c)) stats[static_cast<int>(c)].resize(static_cast<std::size_t>(dof));
  }
  SampleBlock block;
  Index seen = 0;
  double prev_t = 0.0;
  while (seen < options.max_samples &&
         reader.next(block, std::min<Index>(4096, options.max_samples - seen))) {
    for (Index r = 0; r < block.rows(); ++r) {
      const double t = block.t[r];
      const bool first = seen + r == 0;
      if (!first) steps.push_back(t - prev_t);
      prev_t = t;
      for (Channel c : kAllChannels) {
        auto& s = stats[static_cast<int>(c)];
        if (s.empty()) continue;
        for (int j = 0; j < dof; ++j) {
          const double v = block[c](r, j);
          if (std::isfinite(v)) s[static_cast<std::size_t>(j)].add(v, t, first);
        }
      }
    }
    seen += block.rows();
  }

  if (!steps.empty()) {
    auto mid = steps.begin() + static_cast<long>(steps.size() / 2);
    std::nth_element(steps.begin(), mid, steps.end());
    const double step = *mid;
    if (step >= kMaxPlausibleStep) {
      // In the file's own numbers: the unit a column map applied is undone before guessing.
      const std::string applied(to_string(options.time_unit));
      const std::string guess = unit_guess(step / seconds_per(options.time_unit));
      add(Severity::error, "t",
          "median time step " + num(step) + " s (" + num(1.0 / step) +
              " Hz): the timestamps look like " + guess + ", not " + applied +
              "; give the time unit in a column map (time: {unit: " + guess + "})");
    } else if (step < kMinPlausibleStep) {
      add(Severity::error, "t",
          "median time step " + num(step) + " s (" + num(1.0 / step) +
              " Hz): faster than any robot logs; are the timestamps in a unit larger than s?");
    }
  }

  const auto& q = stats[static_cast<int>(Channel::q)];
  const auto& dq = stats[static_cast<int>(Channel::dq)];
  const std::string robot = limits && !limits->robot.empty() ? "the " + limits->robot + "'s" : "the model's";
  if (limits && !limits->robot.empty() && !h.meta.robot.empty() && h.meta.robot != limits->robot) {
    add(Severity::warning, "",
        "the log names robot '" + display_value(h.meta.robot) + "' but the model is '" +
            limits->robot + "'; its limits are checked against the model's");
  }
  for (int j = 0; limits && j < dof; ++j) {
    const auto js = static_cast<std::size_t>(j);
    const std::string n = std::to_string(j + 1);
    if (static_cast<int>(limits->q_min.size()) > j && static_cast<int>(limits->q_max.size()) > j &&
        limits->q_max[js] > limits->q_min[js] && !q.empty()) {
      const double lo = limits->q_min[js], hi = limits->q_max[js];
      const double slack = options.q_range_tolerance * (hi - lo);
      const JointStats& s = q[js];
      const bool below = s.min < lo - slack, above = s.max > hi + slack;
      if (below || above) {
        const double v = below ? s.min : s.max;
        const double t = below ? s.min_t : s.max_t;
        const double as_rad = v * std::numbers::pi / 180.0;
        const bool degrees = s.min * std::numbers::pi / 180.0 >= lo - slack &&
                             s.max * std::numbers::pi / 180.0 <= hi + slack;
        add(Severity::error, "q" + n,
            "q" + n + " = " + num(v) + " rad at t = " + num(t) + " s is outside " + robot +
                " joint range [" + num(lo) + ", " + num(hi) + "] rad by more than " +
                num(100 * options.q_range_tolerance) + " % of the range" +
                (degrees ? ": the angles look like degrees (" + num(v) + " deg = " + num(as_rad) +
                               " rad); give angles: deg in a column map"
                         : ": a log of another robot, or joints in another order?"));
      }
    }
    if (has(limits->dq_max, j) && !dq.empty()) {
      const double lim = limits->dq_max[js];
      if (dq[js].absmax > options.limit_factor * lim) {
        add(Severity::error, "dq" + n,
            "|dq" + n + "| = " + num(dq[js].absmax) + " rad/s at t = " + num(dq[js].absmax_t) +
                " s is above " + num(options.limit_factor) + "x " + robot + " limit " + num(lim) +
                " rad/s: deg/s (angles: deg in a column map) or another unit?");
      }
    }
    for (Channel c : {Channel::tau_J, Channel::tau_ext}) {
      const auto& s = stats[static_cast<int>(c)];
      if (s.empty() || !has(limits->tau_max, j)) continue;
      const double lim = limits->tau_max[js];
      if (s[js].absmax > options.limit_factor * lim) {
        const std::string col = std::string(channel_name(c)) + n;
        add(Severity::error, col,
            "|" + col + "| = " + num(s[js].absmax) + " Nm at t = " + num(s[js].absmax_t) +
                " s is above " + num(options.limit_factor) + "x " + robot + " limit " + num(lim) +
                " Nm: torques in another unit (mNm?) or another robot?");
      }
    }
  }
  const auto& ext = stats[static_cast<int>(Channel::tau_ext)];
  if (!ext.empty() && seen > 1) {
    std::string zero, constant;
    for (int j = 0; j < dof; ++j) {
      const JointStats& s = ext[static_cast<std::size_t>(j)];
      if (!s.constant) continue;
      std::string& list = s.first == 0.0 ? zero : constant;
      list += (list.empty() ? "" : ", ") + std::to_string(j + 1);
    }
    const std::string span = " in the first " + std::to_string(seen) + " samples";
    if (!zero.empty()) {
      add(Severity::warning, "tau_ext",
          "tau_ext is exactly 0 on joint" + std::string(zero.find(',') == std::string::npos ? " " : "s ") +
              zero + span + ": was the external torque recorded? (an all-zero channel "
              "recognizes nothing; `dteach estimate` computes tau_ext from tau_J)");
    }
    if (!constant.empty()) {
      add(Severity::warning, "tau_ext",
          "tau_ext is constant on joint" + std::string(constant.find(',') == std::string::npos ? " " : "s ") +
              constant + span + ": a real estimate is never constant; was it recorded?");
    }
  }
  return out;
}

std::vector<SanityFinding> check_log_sanity(const LogRef& ref, const ReadOptions& read,
                                            const RobotLimits* limits, const SanityOptions& options) {
  const auto reader = open_log(ref, read);
  SanityOptions o = options;
  if (read.columns) o.time_unit = read.columns->time_unit;
  return check_sanity(*reader, limits, o);
}

}  // namespace dteach::log
