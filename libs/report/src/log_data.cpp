// One log of a report: recognized, scored, its signals derived and decimated, as JSON.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "dteach/report/decimate.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/scoring/recognize_sets.hpp"
#include "internal.hpp"

namespace dteach::report::detail {

namespace {

/// Significant digits kept of every plotted value, relative to the largest magnitude on its
/// panel: a step of 1/1000 of the largest value is below a pixel of a panel at full zoom-out,
/// and it keeps a 1-hour 1 kHz page under 10 MB (docs/report.md, "Size").
constexpr int kDigits = 3;

/// Decimals that keep kDigits significant digits of a panel whose largest |value| is `max_abs`.
int decimals_for(double max_abs) {
  if (!(max_abs > 0) || !std::isfinite(max_abs)) return 0;
  const int d = kDigits - 1 - static_cast<int>(std::floor(std::log10(max_abs)));
  // Wide enough for any finite double's 3 digits (1e300 and 1e-12 are values too): a narrower
  // clamp left |v| 10^d past 2^63, where llround overflowed (1e300 was drawn as -9.2e24), or
  // under 0.5 (1e-12 drawn as 0); 10^±308 is still a finite double (only subnormals plot as 0).
  return std::clamp(d, -308, 308);
}

/// Appends `v` as integers of 10^-decimals, each the difference from the previous finite one
/// (null for NaN): a few characters per sample where the signal is smooth.
void append_delta_array(std::string& out, const std::vector<double>& v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  long long prev = 0;
  out += '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ',';
    if (!std::isfinite(v[i])) {
      out += "null";
      continue;
    }
    const long long q = std::llround(v[i] * scale);
    out += std::to_string(q - prev);
    prev = q;
  }
  out += ']';
}

/// The integral of a norm over the s-window before each sample, summed as the recognizer sums
/// it: each sample interval contributes the norm at its end times its length, and the window
/// holds the intervals that begin at most s before the current sample.
/// The recognizer's s-window integral of one norm, in doubles: the interval ending at a sample
/// contributes the norm there times its length, and the window at sample t holds the intervals
/// that begin at most s (plus the recognizer's slack) before t, so the value plotted at the sample
/// before a candidate's start is the one the candidate reports. A sample the recognizer skips
/// (time not finite or not increasing, a norm not finite) adds nothing and keeps the sum.
class WindowSum {
 public:
  explicit WindowSum(double s) : s_(s) {}
  double add(double t, double value, bool usable) {
    if (!usable) return std::max(sum_, 0.0);
    if (have_prev_) {
      entries_.push_back({t_prev_, value * (t - t_prev_)});
      sum_ += entries_.back().second;
    }
    while (head_ < entries_.size() && t - entries_[head_].first > s_ + recognizer::kTimeSlack) {
      sum_ -= entries_[head_].second;
      ++head_;
    }
    // The evicted prefix is dropped now and then, so memory stays bounded by the window.
    if (head_ > 4096 && head_ * 2 > entries_.size()) {
      entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(head_));
      head_ = 0;
    }
    if (head_ == entries_.size()) sum_ = 0.0;  // no drift across quiet stretches
    have_prev_ = true;
    t_prev_ = t;
    return std::max(sum_, 0.0);
  }
  /// Whether the recognizer takes a sample at t after the ones taken so far.
  [[nodiscard]] bool takes(double t) const {
    return std::isfinite(t) && (!have_prev_ || t > t_prev_);
  }

 private:
  double s_;
  bool have_prev_ = false;
  double t_prev_ = 0.0;
  std::vector<std::pair<double, double>> entries_;
  std::size_t head_ = 0;
  double sum_ = 0.0;
};

const char* outcome_of(const recognizer::Event& e, bool scored,
                       const std::vector<scoring::Miss>& misses) {
  if (!e.recognized) return "rejected";
  if (!scored) return "recognized";
  for (const auto& m : misses) {
    if (m.false_positive && m.t == e.t_decided && m.joint == e.joint + 1) return "fp";
  }
  return "tp";
}

void append_number_array(std::string& out, const std::vector<double>& v, int decimals) {
  out += '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ',';
    append_fixed(out, v[i], decimals);
  }
  out += ']';
}

}  // namespace

LogPart log_part(const log::LogRef& ref, const recognizer::ParamSets& sets,
                 const Options& options, int index) {
  LogPart part;
  // The locked set sizes the plotted windows and is the one the page lists.
  const recognizer::Params& params = sets.locked;
  // Pass 1: the recognizer's events (the windows kept at full resolution depend on them), each
  // from the set of the state its candidate began in, as `dteach score` takes them.
  std::vector<recognizer::Event> events;
  std::vector<bool> from_force_free;  // per event: decided by the force-free set
  log::LogHeader header;
  {
    auto reader = log::open_log(ref, options.read);
    header = reader->header();
    scoring::require_recognizable(header, params);
    scoring::StateRun run = scoring::recognize_by_state(
        *reader, [&] { return log::open_log(ref, options.read); }, sets);
    events = std::move(run.result.events);
    part.per_state = run.per_state;
    // Which set decided each candidate: the page draws its (t1, t2) window with that set's.
    for (const auto& e : events) {
      from_force_free.push_back(run.per_state &&
                                run.timeline.at(e.t_start) == log::BehaviorState::force_free);
    }
  }
  const int dof = header.layout.dof;
  std::vector<Window> keep;
  for (const auto& e : events) {
    // +-1 s around the first peak (the second, if any, is within t2 < 1 s of it), stretched to
    // the decision when that came later.
    keep.push_back({e.t_p1 - options.full_resolution_s,
                    std::max(e.t_p1 + options.full_resolution_s, e.t_decided)});
  }
  keep = merge_windows(keep);
  // Pass 2: the plotted signals, the state timeline and the signs of the peaks drawn. The
  // envelope covers every sample (the page's first draw needs nothing else); the samples inside
  // the windows are kept apart, as they are, to be packed once the value scales are known.
  const std::size_t nseries = 4 + static_cast<std::size_t>(dof);
  Decimator dec(header.t_first, header.t_last, options.columns, {}, nseries);
  Series win;
  win.y.resize(nseries);
  std::vector<std::size_t> win_begin;  // first row in `win` of each window that has samples
  std::size_t w = 0;                   // first window that does not end before the sample
  std::size_t w_open = keep.size();    // the window the last kept sample was in
  double min_dt = 1.0, t_prev = -1e300;
  scoring::StateTimeline states;
  WindowSum int_v(params.s), int_f(params.s);
  std::vector<double> sign1(events.size(), 1.0), sign2(events.size(), 1.0);
  {
    auto reader = log::open_log(ref, options.read);
    log::SampleBlock block;
    std::vector<double> row(nseries);
    std::size_t next1 = 0, next2 = 0;  // events whose t_p1 / t_p2 is not reached yet
    std::vector<std::size_t> by_p2(events.size());
    for (std::size_t i = 0; i < by_p2.size(); ++i) by_p2[i] = i;
    std::stable_sort(by_p2.begin(), by_p2.end(), [&](std::size_t a, std::size_t b) {
      const double ta = std::isfinite(events[a].t_p2) ? events[a].t_p2 : 1e300;
      const double tb = std::isfinite(events[b].t_p2) ? events[b].t_p2 : 1e300;
      return ta < tb;
    });
    std::vector<std::size_t> by_p1(by_p2.size());
    for (std::size_t i = 0; i < by_p1.size(); ++i) by_p1[i] = i;
    std::stable_sort(by_p1.begin(), by_p1.end(), [&](std::size_t a, std::size_t b) {
      return events[a].t_p1 < events[b].t_p1;
    });
    const auto& tau = log::Channel::tau_ext;
    while (reader->next(block, 65536)) {
      states.add(block);
      for (log::Index i = 0; i < block.rows(); ++i) {
        const double t = block.t[i];
        double v2 = 0, f2 = 0;
        for (int j = 0; j < dof; ++j) {
          const double dq = block[log::Channel::dq](i, j), f = block[tau](i, j);
          v2 += dq * dq;
          f2 += f * f;
          row[4 + static_cast<std::size_t>(j)] = f;
        }
        row[0] = std::sqrt(v2);
        row[2] = std::sqrt(f2);
        const bool usable = int_v.takes(t) && std::isfinite(v2) && std::isfinite(f2);
        row[1] = int_v.add(t, row[0], usable) * 180.0 / std::numbers::pi;  // [deg], as e_v
        row[3] = int_f.add(t, row[2], usable);
        dec.add(t, row);
        if (t > t_prev) min_dt = std::min(min_dt, t - t_prev);
        t_prev = t;
        while (w < keep.size() && keep[w].t1 < t) ++w;
        if (w < keep.size() && keep[w].t0 <= t) {
          if (w != w_open) {
            win_begin.push_back(win.t.size());
            w_open = w;
          }
          win.t.push_back(t);
          for (std::size_t k = 0; k < nseries; ++k) win.y[k].push_back(row[k]);
        }
        while (next1 < by_p1.size() && events[by_p1[next1]].t_p1 <= t) {
          const auto& e = events[by_p1[next1]];
          if (e.t_p1 == t && e.joint >= 0) sign1[by_p1[next1]] = block[tau](i, e.joint) < 0 ? -1 : 1;
          ++next1;
        }
        while (next2 < by_p2.size() && std::isfinite(events[by_p2[next2]].t_p2) &&
               events[by_p2[next2]].t_p2 <= t) {
          const auto& e = events[by_p2[next2]];
          if (e.t_p2 == t && e.joint >= 0) sign2[by_p2[next2]] = block[tau](i, e.joint) < 0 ? -1 : 1;
          ++next2;
        }
      }
      part.samples += block.rows();
    }
  }
  const Series sig = dec.finish();
  part.window_rows = static_cast<long long>(win.t.size());
  part.rows = static_cast<long long>(sig.t.size()) + part.window_rows;
  part.candidates = static_cast<long long>(events.size());

  scoring::ScoreOptions so;
  so.allow_nan = options.read.allow_nan;
  part.score = scoring::score_events(events, header.labels, header.t_last - header.t_first,
                                     header.layout.has_state ? &states : nullptr, so);
  part.score.file = ref.file.string();
  part.score.log = ref.log;
  part.score.samples = part.samples;
  part.score.labels = static_cast<long long>(header.labels.size());
  part.score.has_state = header.layout.has_state;
  const bool scored = std::any_of(header.labels.begin(), header.labels.end(), [](const auto& l) {
    return l.kind == log::LabelKind::double_tap;
  });

  std::string& s = part.json;
  s += "{\"id\":" + std::to_string(index) + ",\"file\":";
  append_json_string(s, ref.file.string());
  s += ",\"log\":";
  append_json_string(s, ref.log);
  s += ",\"source\":";
  append_json_string(s, header.meta.source);
  s += ",\"dof\":" + std::to_string(dof) + ",\"samples\":" + std::to_string(part.samples);
  s += ",\"t_first\":";
  append_fixed(s, header.t_first, 6);
  s += ",\"t_last\":";
  append_fixed(s, header.t_last, 6);
  s += ",\"scored\":";
  s += scored ? "true" : "false";
  const auto append_params = [&](const char* name, const recognizer::Params& p) {
    s += ",\"";
    s += name;
    s += "\":{\"c1\":";
    append_number_array(s, p.c1, 9);
    for (const auto& [key, v] : {std::pair{"a", p.a},
                                 {"t1", p.t1},
                                 {"t2", p.t2},
                                 {"s", p.s},
                                 {"e_v", p.e_v},
                                 {"e_f", p.e_f}}) {
      s += ",\"";
      s += key;
      s += "\":";
      append_fixed(s, v, 9);
    }
    s += '}';
  };
  append_params("params", params);
  if (part.per_state) append_params("params_force_free", sets.force_free);
  // Time as integer ticks of 10^-d s (d from the smallest sample spacing), delta-coded: a few
  // characters per row.
  const int td = std::clamp(static_cast<int>(std::ceil(-std::log10(min_dt))) + 1, 3, 9);
  const double tick = std::pow(10.0, -td);
  s += ",\"sig\":{\"t_decimals\":" + std::to_string(td) + ",\"t0\":";
  const double t0 = sig.t.empty() ? 0.0 : sig.t.front();
  append_fixed(s, t0, td);
  s += ",\"dt\":[";
  long long prev = 0;
  for (std::size_t i = 0; i < sig.t.size(); ++i) {
    const long long ticks = std::llround((sig.t[i] - t0) / tick);
    if (i) s += ',';
    s += std::to_string(ticks - prev);
    prev = ticks;
  }
  // Values: one scale per panel (the joints' torques share theirs), delta-coded integers. The
  // envelope holds every sample's extremes, so its largest magnitude is the log's.
  auto panel = [](std::size_t k) { return std::min<std::size_t>(k, 4); };  // 4..: the joints
  std::vector<double> panel_max(sig.y.size(), 0.0);
  for (std::size_t k = 0; k < sig.y.size(); ++k) {
    for (double v : sig.y[k]) {
      if (std::isfinite(v)) panel_max[panel(k)] = std::max(panel_max[panel(k)], std::abs(v));
    }
  }
  std::vector<int> decimals(sig.y.size());
  for (std::size_t k = 0; k < sig.y.size(); ++k) decimals[k] = decimals_for(panel_max[panel(k)]);
  s += "],\"y_decimals\":[";
  for (std::size_t k = 0; k < decimals.size(); ++k) s += (k ? "," : "") + std::to_string(decimals[k]);
  s += "],\"y\":[";
  for (std::size_t k = 0; k < sig.y.size(); ++k) {
    if (k) s += ',';
    append_delta_array(s, sig.y[k], decimals[k]);
  }
  // The full-resolution windows: first and last sample time, samples, packed data.
  s += "],\"windows\":[";
  for (std::size_t i = 0; i < win_begin.size(); ++i) {
    const std::size_t b = win_begin[i], e = i + 1 < win_begin.size() ? win_begin[i + 1] : win.t.size();
    if (i) s += ',';
    s += "{\"t0\":";
    append_fixed(s, win.t[b], td);
    s += ",\"t1\":";
    append_fixed(s, win.t[e - 1], td);
    s += ",\"n\":" + std::to_string(e - b) + ",\"z\":\"";
    s += pack_window(win, b, e, t0, td, decimals);
    s += "\"}";
  }
  s += "]},\"states\":[";
  for (std::size_t i = 0; i < states.runs().size(); ++i) {
    const auto& r = states.runs()[i];
    if (i) s += ',';
    s += '[';
    append_fixed(s, r.t_start, 6);
    s += ",\"";
    s += log::to_string(r.state);
    s += "\"]";
  }
  s += "],\"labels\":[";
  for (std::size_t i = 0; i < header.labels.size(); ++i) {
    const auto& l = header.labels[i];
    if (i) s += ',';
    s += "[\"";
    s += log::to_string(l.kind);
    s += "\",";
    append_fixed(s, l.t_start, 6);
    s += ',';
    append_fixed(s, l.t_end, 6);
    s += ',' + std::to_string(l.joint) + ']';
  }
  s += "],\"events\":[";
  for (std::size_t i = 0; i < events.size(); ++i) {
    const auto& e = events[i];
    if (i) s += ',';
    s += "{\"outcome\":\"";
    s += outcome_of(e, scored, part.score.misses);
    s += "\",\"reason\":\"";
    s += recognizer::to_string(e.reason);
    s += "\",\"joint\":" + std::to_string(e.joint + 1);
    for (const auto& [key, v] :
         {std::pair{"t_start", e.t_start}, {"t_p1", e.t_p1}, {"p1", e.p1}, {"ratio", e.ratio},
          {"c2", e.c2}, {"t_p2", e.t_p2}, {"p2", e.p2}, {"t_v", e.t_v},
          {"t_decided", e.t_decided}, {"int_v", e.int_v}, {"int_f", e.int_f},
          {"sign1", sign1[i]}, {"sign2", sign2[i]}}) {
      s += ",\"";
      s += key;
      s += "\":";
      append_fixed(s, v, 6);
    }
    if (from_force_free[i]) s += ",\"set\":\"force_free\"";
    s += ",\"text\":";
    append_json_string(s, recognizer::describe(e));
    s += '}';
  }
  s += "],\"fn\":[";
  bool first = true;
  for (const auto& m : part.score.misses) {
    if (m.false_positive) continue;
    if (!first) s += ',';
    first = false;
    s += '[';
    append_fixed(s, m.t, 6);
    s += ',';
    append_fixed(s, m.t_end, 6);
    s += ',' + std::to_string(m.joint) + ',';
    append_json_string(s, m.cause);
    s += ']';
  }
  s += "]}";
  return part;
}

}  // namespace dteach::report::detail
