// Recognizer tuning: options, the coordinate box, data, split and exact evaluation (Tune() is in
// tune_run.cpp).
#include "dteach/tuning/tune.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/random.hpp"
#include "dteach/core/sha256.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/log/io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "tune_run.hpp"

namespace dteach::tuning {

namespace {

const std::set<std::string> kFixable = {"c1", "a", "t1", "t2", "e_v", "e_f", "a_min", "dip", "s"};
/// Always tuned (a_min only in c2_mode decay, dip and s only with tune_window).
const std::vector<std::string> kBase = {"c1", "a", "t1", "t2", "e_v", "e_f"};

const Validator kCheck("tune option");

/// The search box of a parameter: finite, lo < hi, lo > 0 when the parameter is searched in
/// log space (`positive`), else lo >= 0.
void check_interval(const std::string& field, const Interval& r, bool positive) {
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi) || !(r.lo < r.hi) ||
      (positive && !(r.lo > 0.0)) || r.lo < 0.0) {
    kCheck.fail(field, "[" + format_shortest(r.lo) + ", " + format_shortest(r.hi) + "]",
                std::string("must be finite with ") + (positive ? "0 < lo < hi" : "0 <= lo < hi"));
  }
}

/// Value of a scalar parameter by name (not c1).
double& field(recognizer::Params& p, const std::string& name) {
  if (name == "a") return p.a;
  if (name == "t1") return p.t1;
  if (name == "t2") return p.t2;
  if (name == "e_v") return p.e_v;
  if (name == "a_min") return p.a_min;
  if (name == "dip") return p.dip;
  if (name == "s") return p.s;
  return p.e_f;
}


}  // namespace

bool detail::is_fixed(const TuneOptions& o, const std::string& name) {
  return std::any_of(o.fixed.begin(), o.fixed.end(),
                     [&](const FixedParam& f) { return f.name == name; });
}

recognizer::Params detail::fixed_prior(const TuneOptions& o) {
  recognizer::Params p = o.prior;
  for (const FixedParam& f : o.fixed) {
    if (f.value) field(p, f.name) = *f.value;
  }
  return p;
}

std::vector<FixedParam> parse_fixed(std::string_view list) {
  std::vector<FixedParam> out;
  std::string_view rest = list;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    std::string item(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    FixedParam f;
    const auto eq = item.find('=');
    f.name = item.substr(0, eq);
    if (kFixable.count(f.name) == 0) {
      throw ConfigError("tune --fix: '" + display_value(item) +
                        "': unknown parameter (expected c1, a, t1, t2, e_v, e_f, a_min, dip or s)");
    }
    if (eq != std::string::npos) {
      if (f.name == "c1") {
        throw ConfigError("tune --fix: '" + display_value(item) +
                          "': c1 is held at the prior's values; set them in the prior calibration");
      }
      const std::string text = item.substr(eq + 1);
      const std::optional<double> v = parse_finite(text);
      if (!v) {
        throw ConfigError("tune --fix: '" + display_value(item) + "': '" + display_value(text) +
                          "' is not a finite number");
      }
      f.value = *v;
    }
    out.push_back(std::move(f));
  }
  if (out.empty()) throw ConfigError("tune --fix: empty list (expected e.g. t1,t2)");
  return out;
}

void TuneOptions::validate() const {
  prior.validate();
  const Validator& v = kCheck;
  v.in_range("val_fraction", val_fraction, above(0.0), below(1.0));
  v.in_range("fa_weight", fa_weight, at_least(1.0), unbounded());
  v.non_negative("prior_weight", prior_weight);
  v.non_negative("shape_weight", shape_weight);
  if (starts < 1) v.fail("starts", std::to_string(starts), "must be >= 1");
  v.in_range("dedup_tolerance", dedup_tolerance, at_least(0.0), at_most(1.0));
  if (threads < 0) v.fail("threads", std::to_string(threads), "must be >= 0 (0: all hardware threads)");
  if (max_iterations < 1) v.fail("max_iterations", std::to_string(max_iterations), "must be >= 1");
  if (temperatures.empty()) v.fail("temperatures", "must not be empty");
  v.positive_each("temperatures", temperatures);
  for (std::size_t i = 1; i < temperatures.size(); ++i) {
    if (!(temperatures[i] < temperatures[i - 1])) {
      v.fail(Validator::joint("temperatures", i), temperatures[i],
             "must be < " + Validator::joint("temperatures", i - 1) + " = " +
                 format_shortest(temperatures[i - 1]) + " (they decrease: annealing)");
    }
  }
  v.in_range("c1_factor", c1_factor, above(1.0), unbounded());
  check_interval("a_range", a_range, true);
  check_interval("t1_range", t1_range, false);
  check_interval("t2_range", t2_range, true);
  check_interval("e_v_range", e_v_range, true);
  check_interval("e_f_range", e_f_range, true);
  check_interval("a_min_ratio_range", a_min_ratio_range, true);
  if (!(a_min_ratio_range.hi <= 1.0)) {
    v.fail("a_min_ratio_range.hi", a_min_ratio_range.hi, "must be <= 1 (a_min <= a)");
  }
  check_interval("dip_range", dip_range, true);
  if (!(dip_range.hi <= 1.0)) {
    v.fail("dip_range.hi", dip_range.hi, "must be <= 1 (dip is in (0, 1])");
  }
  check_interval("s_range", s_range, true);
  v.in_range("dip_step", dip_step, above(0.0), below(1.0));
  if (!(t1_range.hi < t2_range.lo)) {
    v.fail("t1_range.hi", t1_range.hi,
           "must be < t2_range.lo = " + format_shortest(t2_range.lo) + " (keeps t1 < t2)");
  }
  score.validate();
  v.in_range("margin_fraction", margin_fraction, above(0.0), below(1.0));
  if (margin_rounds < 1) v.fail("margin_rounds", std::to_string(margin_rounds), "must be >= 1");
  // Fixes: known names, no contradictions, something left to tune, values inside their range.
  auto shown = [](const std::optional<double>& value) {
    return value ? format_shortest(*value) : std::string("the prior's value");
  };
  std::map<std::string, std::optional<double>> seen;
  for (const FixedParam& f : fixed) {
    if (kFixable.count(f.name) == 0) {
      v.fail("fixed", "'" + display_value(f.name) + "'",
             "must be one of c1, a, t1, t2, e_v, e_f, a_min, dip, s");
    }
    if (f.name == "c1" && f.value) {
      v.fail("c1 (fixed)", *f.value, "takes no value (held at the prior's values)");
    }
    const auto it = seen.find(f.name);
    if (it != seen.end() && it->second != f.value) {
      v.fail(f.name + " (fixed)", shown(f.value),
             "contradicts the earlier fix of " + f.name + " to " + shown(it->second));
    }
    seen[f.name] = f.value;
  }
  std::vector<std::string> tuned = kBase;
  if (prior.c2_mode == recognizer::C2Mode::decay) tuned.emplace_back("a_min");
  if (tune_window) tuned.insert(tuned.end(), {"dip", "s"});
  if (std::all_of(tuned.begin(), tuned.end(), [&](const std::string& n) { return seen.count(n); })) {
    std::string names;
    for (const std::string& n : tuned) names += (names.empty() ? "" : ", ") + n;
    v.fail("fixed", "every parameter (" + names + ") is fixed: nothing to tune");
  }
  const recognizer::Params p = detail::fixed_prior(*this);
  try {
    p.validate();
  } catch (const ConfigError& e) {
    v.fail("fixed",
           std::string("the fixed values contradict each other or the prior: ") + e.what());
  }
  // An explicit value must lie in the box the free parameter would be searched in.
  for (const FixedParam& f : fixed) {
    // a_min's box is a ratio to a: the prior's validate() above checks a_min <= a.
    if (!f.value || f.name == "a_min") continue;
    const Interval& r = f.name == "a"     ? a_range
                        : f.name == "t1"  ? t1_range
                        : f.name == "t2"  ? t2_range
                        : f.name == "e_v" ? e_v_range
                        : f.name == "dip" ? dip_range
                        : f.name == "s"   ? s_range
                                          : e_f_range;
    if (!Validator::within(*f.value, at_least(r.lo), at_most(r.hi))) {
      v.fail(f.name + " (fixed)", *f.value,
             "must be in " + f.name + "_range = [" + format_shortest(r.lo) + ", " +
                 format_shortest(r.hi) + "]");
    }
  }
  // A fixed floor bounds a free a from below (a_min <= a).
  if (p.c2_mode == recognizer::C2Mode::decay && detail::is_fixed(*this, "a_min") &&
      !detail::is_fixed(*this, "a") && !(p.a_min <= a_range.hi)) {
    v.fail("a_min (fixed)", p.a_min,
           "must be <= a_range.hi = " + format_shortest(a_range.hi) +
               " so that an a >= a_min remains");
  }
  // A fixed t1 bounds the free t2 from below and vice versa.
  if (detail::is_fixed(*this, "t1") && !detail::is_fixed(*this, "t2") && !(p.t1 < t2_range.hi)) {
    v.fail(
        "t1 (fixed)", p.t1,
        "must be < t2_range.hi = " + format_shortest(t2_range.hi) + " so that a t2 > t1 remains");
  }
  if (detail::is_fixed(*this, "t2") && !detail::is_fixed(*this, "t1") && !(p.t2 > t1_range.lo)) {
    v.fail(
        "t2 (fixed)", p.t2,
        "must be > t1_range.lo = " + format_shortest(t1_range.lo) + " so that a t1 < t2 remains");
  }
}

int Space::free_count() const noexcept {
  return static_cast<int>(std::count(fixed.begin(), fixed.end(), false));
}

std::vector<double> Space::to_x(const recognizer::Params& p) const {
  std::vector<double> x(static_cast<std::size_t>(size()));
  for (int i = 0; i < dof; ++i) x[static_cast<std::size_t>(i)] = std::log(p.c1[static_cast<std::size_t>(i)]);
  const auto d = static_cast<std::size_t>(dof);
  x[d] = std::log(p.a);
  x[d + 1] = p.t1;
  x[d + 2] = p.t2;
  x[d + 3] = std::log(p.e_v);
  x[d + 4] = std::log(p.e_f);
  if (decay) x[d + 5] = std::log(p.a_min / p.a);
  return x;
}

recognizer::Params Space::to_params(std::span<const double> x, const recognizer::Params& base) const {
  recognizer::Params p = base;
  p.c1.resize(static_cast<std::size_t>(dof));
  const auto d = static_cast<std::size_t>(dof);
  // Fixed coordinates come from the origin bit-exactly (exp(log(v)) need not be v).
  auto get = [&](std::size_t i) { return x[i]; };
  for (std::size_t i = 0; i < d; ++i) p.c1[i] = fixed[i] ? base.c1[i] : std::exp(get(i));
  p.a = fixed[d] ? base.a : std::exp(get(d));
  p.t1 = fixed[d + 1] ? base.t1 : get(d + 1);
  p.t2 = fixed[d + 2] ? base.t2 : get(d + 2);
  p.e_v = fixed[d + 3] ? base.e_v : std::exp(get(d + 3));
  p.e_f = fixed[d + 4] ? base.e_f : std::exp(get(d + 4));
  if (decay && fixed[d + 5]) {
    // A held floor: a's box starts at it, but exp(log(a_min)) may land one ulp under a_min.
    p.a_min = base.a_min;
    p.a = std::max(p.a, p.a_min);
  } else if (decay) {
    // a_min / a <= 1, rounded: the product may land one ulp over a.
    p.a_min = std::min(p.a * std::exp(get(d + 5)), p.a);
  }
  return p;
}

std::string Space::name(int i) const {
  if (i < dof) return "c1[" + std::to_string(i + 1) + "]";
  static const char* const kNames[] = {"a", "t1", "t2", "e_v", "e_f", "a_min/a"};
  return kNames[i - dof];
}

Space make_space(const TuneOptions& o, int dof) {
  o.validate();
  if (static_cast<int>(o.prior.c1.size()) != dof) {
    kCheck.fail("prior c1", "has " + std::to_string(o.prior.c1.size()) +
                                " thresholds but the logs have " + std::to_string(dof) + " joints");
  }
  const recognizer::Params p = detail::fixed_prior(o);
  Space s;
  s.dof = dof;
  s.decay = p.c2_mode == recognizer::C2Mode::decay;
  const auto n = static_cast<std::size_t>(s.size());
  s.lower.resize(n);
  s.upper.resize(n);
  s.fixed.assign(n, false);
  const auto d = static_cast<std::size_t>(dof);
  for (std::size_t i = 0; i < d; ++i) {
    s.lower[i] = std::log(p.c1[i] / o.c1_factor);
    s.upper[i] = std::log(p.c1[i] * o.c1_factor);
    s.fixed[i] = detail::is_fixed(o, "c1");
  }
  s.lower[d] = std::log(o.a_range.lo);
  s.upper[d] = std::log(o.a_range.hi);
  s.lower[d + 1] = o.t1_range.lo;
  s.upper[d + 1] = o.t1_range.hi;
  s.lower[d + 2] = o.t2_range.lo;
  s.upper[d + 2] = o.t2_range.hi;
  s.lower[d + 3] = std::log(o.e_v_range.lo);
  s.upper[d + 3] = std::log(o.e_v_range.hi);
  s.lower[d + 4] = std::log(o.e_f_range.lo);
  s.upper[d + 4] = std::log(o.e_f_range.hi);
  s.fixed[d] = detail::is_fixed(o, "a");
  s.fixed[d + 1] = detail::is_fixed(o, "t1");
  s.fixed[d + 2] = detail::is_fixed(o, "t2");
  s.fixed[d + 3] = detail::is_fixed(o, "e_v");
  s.fixed[d + 4] = detail::is_fixed(o, "e_f");
  if (s.decay) {
    s.lower[d + 5] = std::log(o.a_min_ratio_range.lo);
    s.upper[d + 5] = std::log(o.a_min_ratio_range.hi);
    // A held floor is a constant a_min (not a constant ratio), and a free a stays above it.
    s.fixed[d + 5] = detail::is_fixed(o, "a_min");
    if (s.fixed[d + 5] && !s.fixed[d]) s.lower[d] = std::max(s.lower[d], std::log(p.a_min));
    // The solver's widest Jet is dof 16 + 5 (docs/tuning.md, "Threads").
    if (s.free_count() > kMaxJoints + 5) {
      kCheck.fail("fixed", "c2_mode decay on " + std::to_string(dof) + " joints tunes " +
                               std::to_string(s.free_count()) + " coordinates, at most " +
                               std::to_string(kMaxJoints + 5) + ": fix one (e.g. --fix t1)");
    }
  }
  // A fixed time bounds the other one (validate() made sure something remains).
  if (s.fixed[d + 1] && !s.fixed[d + 2]) s.lower[d + 2] = std::max(s.lower[d + 2], p.t1 + 0.01);
  if (s.fixed[d + 2] && !s.fixed[d + 1]) s.upper[d + 1] = std::min(s.upper[d + 1], p.t2 - 0.01);
  s.origin = s.to_x(p);
  return s;
}

// ------------------------------------------------------------------ data

TuneData load_data(std::span<const std::filesystem::path> paths, const log::ReadOptions& read) {
  TuneData data;
  std::set<std::string> hashed;
  for (const log::LogRef& ref : log::list_logs(paths)) {
    TuneData::Entry e;
    e.log = log::read_log(ref, read);
    e.file = ref.file.string();
    e.name = ref.log;
    data.logs.push_back(std::move(e));
    // A rosbag2 directory is recorded by the files in it that were read (its metadata.yaml and
    // storage files): a directory has no bytes to hash.
    std::vector<std::filesystem::path> read_from{ref.file};
    if (ref.format == log::Format::rosbag && std::filesystem::is_directory(ref.file)) {
      read_from.clear();
      for (const auto& f : log::files_read(std::span(&ref, 1))) {
        if (f != ref.file && f != log::labels_sidecar_path(ref.file) &&
            std::filesystem::is_regular_file(f)) {
          read_from.push_back(f);
        }
      }
    }
    for (const auto& f : read_from) {
      if (hashed.insert(f.string()).second) data.files.emplace_back(f.string(), sha256_file(f));
    }
  }
  for (auto& e : data.logs) {
    const auto& t = e.log.samples.t;
    e.duration_s = t.size() > 0 ? t[t.size() - 1] - t[0] : 0.0;
    if (e.log.layout.has_state) {
      for (log::Index i = 0; i < t.size(); ++i) {
        e.timeline.add(t[i], static_cast<log::BehaviorState>(e.log.samples.state[i]));
      }
    }
  }
  return data;
}

TuneData make_data(std::vector<log::JointLog> logs) {
  TuneData data;
  for (auto& l : logs) {
    TuneData::Entry e;
    e.name = l.meta.name;
    e.file = "memory";
    e.log = std::move(l);
    const auto& t = e.log.samples.t;
    e.duration_s = t.size() > 0 ? t[t.size() - 1] - t[0] : 0.0;
    if (e.log.layout.has_state) {
      for (log::Index i = 0; i < t.size(); ++i) {
        e.timeline.add(t[i], static_cast<log::BehaviorState>(e.log.samples.state[i]));
      }
    }
    data.logs.push_back(std::move(e));
  }
  return data;
}

Split make_split(std::size_t logs, double val_fraction, std::uint64_t seed) {
  if (logs < 2) {
    throw InputError("tune: " + std::to_string(logs) + (logs == 1 ? " log" : " logs") +
                     ": need at least two, since training and validation are split by log");
  }
  std::vector<std::size_t> perm(logs);
  for (std::size_t i = 0; i < logs; ++i) perm[i] = i;
  Rng rng = Rng::stream(seed, 0x7475, 1);  // Fisher-Yates on our own draws
  for (std::size_t i = logs - 1; i > 0; --i) {
    std::swap(perm[i], perm[static_cast<std::size_t>(rng.below(i + 1))]);
  }
  auto nval = static_cast<std::size_t>(std::llround(val_fraction * static_cast<double>(logs)));
  nval = std::clamp<std::size_t>(nval, 1, logs - 1);
  Split s;
  s.val.assign(perm.begin(), perm.begin() + static_cast<std::ptrdiff_t>(nval));
  s.train.assign(perm.begin() + static_cast<std::ptrdiff_t>(nval), perm.end());
  std::sort(s.val.begin(), s.val.end());
  std::sort(s.train.begin(), s.train.end());
  return s;
}

Metrics evaluate(const TuneData& data, std::span<const std::size_t> which,
                 const recognizer::Params& params, const TuneOptions& options) {
  Metrics m;
  for (std::size_t i : which) {
    const TuneData::Entry& e = data.logs.at(i);
    const recognizer::Result r = scoring::recognize(e.log, params);
    const scoring::LogScore s =
        scoring::score_events(r.events, e.log.labels, e.duration_s,
                              e.timeline.empty() ? nullptr : &e.timeline, options.score);
    m.total += s.total;
    const auto it = s.by_state.find(std::string(log::to_string(log::BehaviorState::locked)));
    if (it != s.by_state.end()) m.fa_locked += it->second.fp;
  }
  m.cost = static_cast<double>(m.total.fn + m.total.fp) +
           (options.fa_weight - 1.0) * static_cast<double>(m.fa_locked);
  return m;
}

bool better(const Metrics& x, const Metrics& y) noexcept {
  if (x.cost != y.cost) return x.cost < y.cost;
  return x.total.f1() > y.total.f1();
}

std::string_view to_string(Status s) noexcept {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::no_improvement:
      return "no_improvement";
  }
  return "unknown";
}

}  // namespace dteach::tuning
