// `dteach inspect`: one streaming pass over a log, bounded memory whatever its length.
#include "dteach/log/inspect.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "internal.hpp"

namespace dteach::log {

namespace {

/// Histogram of sample intervals, for the median dt and the gap count without keeping the dts.
///
/// Resolution: 1e-7 s. dt is quantised to the nearest multiple of 100 ns (its "tick"), so the
/// median is exact to 1e-7 s and a regular log (dt = 0.01 s up to rounding of t) reports exactly
/// 0.01 s; gaps are decided on the quantised dt, so a dt within 100 ns of 1.5 x median may fall
/// either way.
///
/// Memory: bins are sparse (only ticks that occur), capped at kMaxBins. Real logs use a few
/// thousand ticks at most (clock jitter spreads dt over microseconds, i.e. tens of ticks each),
/// so the cap is never reached in practice and costs ~3 MB when it is. If a log does occupy more
/// ticks, neighbouring bins are merged pairwise until the count fits: memory stays bounded and
/// only the resolution degrades (to 2^k x 1e-7 s after k merges). A dense array was rejected
/// because dt has no useful upper bound (a 1 Hz log and a log with hour-long gaps are both
/// valid), and keeping every dt for an exact sort would be O(samples).
class DtHistogram {
 public:
  static constexpr double kTicksPerSecond = 1e7;
  static constexpr std::size_t kMaxBins = std::size_t{1} << 16;

  void add(double dt) {
    const std::int64_t bin = tick(dt) >> shift_;
    ++count_;
    // Consecutive intervals almost always land in the same bin: skip the hash lookup.
    if (last_ != nullptr && last_bin_ == bin) {
      ++*last_;
      return;
    }
    auto [it, inserted] = bins_.try_emplace(bin, 0);
    ++it->second;
    last_bin_ = bin;
    last_ = &it->second;
    if (inserted && bins_.size() > kMaxBins) coarsen();
  }

  [[nodiscard]] long long count() const noexcept { return count_; }

  /// Median of the quantised dts, in ticks: the middle one, or the mean of the two middle ones.
  [[nodiscard]] double median_ticks() const {
    if (count_ == 0) return 0.0;
    const auto sorted = sorted_bins();
    const long long lo_rank = (count_ - 1) / 2;
    const long long hi_rank = count_ / 2;
    double lo = 0.0;
    double hi = 0.0;
    long long seen = 0;
    bool have_lo = false;
    for (const auto& [bin, n] : sorted) {
      seen += n;
      if (!have_lo && seen > lo_rank) {
        lo = center_ticks(bin);
        have_lo = true;
      }
      if (seen > hi_rank) {
        hi = center_ticks(bin);
        break;
      }
    }
    return (lo + hi) / 2.0;
  }

  /// Number of dts whose quantised value exceeds `threshold_ticks` quantised the same way, so a
  /// dt of exactly the threshold is not counted, as "dt > threshold" says.
  [[nodiscard]] long long count_above(double threshold_ticks) const {
    const double threshold = std::round(threshold_ticks);
    long long n = 0;
    for (const auto& [bin, c] : bins_) {
      if (center_ticks(bin) > threshold) n += c;
    }
    return n;
  }

 private:
  // Large enough for 14 years in ticks, small enough that shifts and sums cannot overflow.
  static constexpr std::int64_t kMaxTick = std::int64_t{1} << 62;

  static std::int64_t tick(double dt) noexcept {
    const double ticks = std::round(dt * kTicksPerSecond);
    if (!(ticks < static_cast<double>(kMaxTick))) return kMaxTick;
    return static_cast<std::int64_t>(ticks);
  }

  /// Middle of the ticks a bin covers, in ticks (exactly the tick when shift_ == 0).
  [[nodiscard]] double center_ticks(std::int64_t bin) const noexcept {
    const double width = std::ldexp(1.0, shift_);
    return static_cast<double>(bin) * width + (width - 1.0) / 2.0;
  }

  [[nodiscard]] std::vector<std::pair<std::int64_t, long long>> sorted_bins() const {
    std::vector<std::pair<std::int64_t, long long>> v(bins_.begin(), bins_.end());
    std::sort(v.begin(), v.end());
    return v;
  }

  void coarsen() {
    while (bins_.size() > kMaxBins) {
      ++shift_;
      std::unordered_map<std::int64_t, long long> merged;
      merged.reserve(bins_.size() / 2 + 1);
      for (const auto& [bin, n] : bins_) merged[bin >> 1] += n;
      bins_ = std::move(merged);
    }
    last_ = nullptr;  // rehashing invalidated the cached bin
  }

  std::unordered_map<std::int64_t, long long> bins_;
  int shift_ = 0;
  long long count_ = 0;
  std::int64_t last_bin_ = 0;
  long long* last_ = nullptr;
};

/// Welford's running mean and variance: one pass, no cancellation from summing squares of
/// nearly equal dts, and the same result whatever the block size (updates are per sample).
class RunningStd {
 public:
  void add(double x) noexcept {
    ++n_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(n_);
    m2_ += delta * (x - mean_);
  }
  /// Population standard deviation (divides by n): the spread of the intervals the log has.
  [[nodiscard]] double stddev() const noexcept {
    return n_ == 0 ? 0.0 : std::sqrt(std::max(0.0, m2_ / static_cast<double>(n_)));
  }

 private:
  long long n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string num(double v) {
  if (std::isnan(v)) return "n/a";
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.6g", v);
  return buf.data();
}

/// Seconds in the unit that suits `scale` (10 ms rather than 0.01 s), so related figures such as
/// the median dt and its jitter share one unit and compare at a glance.
std::string seconds(double s, double scale) {
  const double a = std::fabs(scale);
  if (a != 0.0 && a < 1e-3) return num(s * 1e6) + " us";
  if (a != 0.0 && a < 1.0) return num(s * 1e3) + " ms";
  return num(s) + " s";
}
std::string seconds(double s) { return seconds(s, s); }

std::string_view format_name(Format f) noexcept {
  return f == Format::hdf5 ? "hdf5" : f == Format::csv ? "csv" : "rosbag";
}

/// A JSON number, or null for NaN/Inf (which JSON cannot represent).
nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

InspectReport inspect(LogReader& reader, Index block_rows) {
  if (block_rows < 1) {
    throw ConfigError("inspect: block_rows is " + std::to_string(block_rows) + ", must be >= 1");
  }
  InspectReport report;
  report.header = reader.header();
  const LogHeader& h = report.header;
  const Where where = detail::where_of(h.ref);
  const int dof = h.layout.dof;

  // Running extremes start at +/-inf so the first finite value wins; joints that never see one
  // are reported as NaN (no range) below.
  std::array<std::vector<JointRange>, kChannelCount> running;
  for (Channel c : kAllChannels) {
    if (h.layout.has_channel(c))
      running[static_cast<size_t>(c)].assign(static_cast<size_t>(dof), {kInf, -kInf});
  }

  DtHistogram histogram;
  RunningStd jitter;
  double min_dt = kInf;
  double max_dt = 0.0;
  double t_first = 0.0;
  double t_prev = 0.0;
  Index rows = 0;
  long long non_finite = 0;

  SampleBlock block;
  while (reader.next(block, block_rows)) {
    const Index n = block.rows();
    for (Channel c : kAllChannels) {
      if (!h.layout.has_channel(c)) continue;
      const auto& m = block[c];
      if (m.rows() != n || m.cols() != dof) {
        Where w = where;
        w.column = std::string(channel_name(c));
        throw InputError(context_message(w, "reader returned a " + std::to_string(m.rows()) + "x" +
                                                std::to_string(m.cols()) + " block, expected " +
                                                std::to_string(n) + "x" + std::to_string(dof)));
      }
    }
    for (Index i = 0; i < n; ++i) {
      const double t = block.t[i];
      if (rows + i == 0) {
        t_first = t;
      } else {
        const double dt = t - t_prev;
        // Readers guarantee strictly increasing finite timestamps; a violation would make every
        // timing figure meaningless, so it is an error rather than a silently odd report.
        if (!(dt > 0.0) || !std::isfinite(dt)) {
          Where w = where;
          w.row = static_cast<long long>(rows + i);
          w.column = "t";
          throw InputError(context_message(w, "timestamps are not strictly increasing"));
        }
        histogram.add(dt);
        jitter.add(dt);
        min_dt = std::min(min_dt, dt);
        max_dt = std::max(max_dt, dt);
      }
      t_prev = t;
    }
    for (Channel c : kAllChannels) {
      if (!h.layout.has_channel(c)) continue;
      const auto& m = block[c];
      auto& r = running[static_cast<size_t>(c)];
      for (Index i = 0; i < n; ++i) {
        for (Index j = 0; j < dof; ++j) {
          const double v = m(i, j);
          if (!std::isfinite(v)) {
            ++non_finite;
            continue;
          }
          JointRange& jr = r[static_cast<size_t>(j)];
          jr.min = std::min(jr.min, v);
          jr.max = std::max(jr.max, v);
        }
      }
    }
    rows += n;
  }

  if (rows != h.samples) {
    throw InputError(context_message(where, "header announces " + std::to_string(h.samples) +
                                                " samples but " + std::to_string(rows) +
                                                " were read"));
  }

  if (rows > 0) report.duration = t_prev - t_first;
  if (histogram.count() > 0) {
    const double median_ticks = histogram.median_ticks();
    // Dividing the integer tick count by 1e7 (rather than multiplying by 1e-7, which is inexact)
    // gives the double nearest to the quantised median: 100000 ticks -> exactly 0.01.
    report.median_dt = median_ticks / DtHistogram::kTicksPerSecond;
    report.rate_hz = 1.0 / report.median_dt;
    report.jitter_dt = jitter.stddev();
    report.min_dt = min_dt;
    report.max_dt = max_dt;
    report.gaps = histogram.count_above(1.5 * median_ticks);
  }
  // Both count the same values; the reader's count also covers any it read but did not hand out,
  // and ours covers readers that do not count. Adding them would count values twice.
  report.non_finite = std::max(non_finite, reader.non_finite_count());

  for (Channel c : kAllChannels) {
    auto& r = running[static_cast<size_t>(c)];
    for (JointRange& jr : r) {
      if (jr.min > jr.max) jr = {kNaN, kNaN};
    }
    report.ranges[static_cast<size_t>(c)] = std::move(r);
  }
  for (const Label& l : h.labels) {
    if (is_label_kind_code(static_cast<std::int64_t>(l.kind))) {
      ++report.label_counts[static_cast<size_t>(l.kind)];
    }
  }
  return report;
}

std::string to_text(const InspectReport& r) {
  const LogHeader& h = r.header;
  std::string out;
  auto line = [&out](std::string_view key, const std::string& value) {
    std::string k(key);
    k.resize(std::max<size_t>(k.size(), 10), ' ');
    out += "  " + k + "  " + value + "\n";
  };
  out += "log '" + h.ref.log + "' (file '" + h.ref.file.string() + "', " +
         std::string(format_name(h.ref.format)) + ")\n";
  line("robot", h.meta.robot.empty() ? "(not given)" : h.meta.robot);
  if (!h.meta.source.empty()) line("source", h.meta.source);
  line("dof", std::to_string(h.layout.dof));
  line("samples", std::to_string(h.samples));
  line("duration", seconds(r.duration) + " (t " + num(h.t_first) + " .. " + num(h.t_last) + " s)");
  if (r.median_dt > 0.0) {
    const double u = r.median_dt;
    std::string rate = num(r.rate_hz) + " Hz (median dt " + seconds(r.median_dt) + ", jitter " +
                       seconds(r.jitter_dt, u) + ", dt " + seconds(r.min_dt, u) + " .. " +
                       seconds(r.max_dt, u) + ")";
    if (h.meta.nominal_rate_hz > 0.0) rate += ", nominal " + num(h.meta.nominal_rate_hz) + " Hz";
    line("rate", rate);
    line("gaps", std::to_string(r.gaps) + " (dt > " + seconds(1.5 * r.median_dt, u) + ")");
  } else {
    line("rate", "n/a (fewer than 2 samples)");
  }
  line("NaN/Inf", std::to_string(r.non_finite));

  std::string channels;
  for (Channel c : kAllChannels) {
    if (h.layout.has_channel(c))
      channels += (channels.empty() ? "" : " ") + std::string(channel_name(c));
  }
  if (h.layout.has_state) channels += " state";
  line("channels", channels);

  long long total = 0;
  std::string kinds;
  for (int k = 0; k < kLabelKindCount; ++k) {
    const long long n = r.label_counts[static_cast<size_t>(k)];
    if (n == 0) continue;
    total += n;
    kinds += (kinds.empty() ? "" : ", ") + std::string(to_string(static_cast<LabelKind>(k))) + " " +
             std::to_string(n);
  }
  line("labels", total == 0 ? "0" : std::to_string(total) + " (" + kinds + ")");

  // Range table: one row per joint, one "min .. max" column per present channel, aligned.
  std::vector<std::vector<std::string>> table;
  std::vector<std::string> head{"joint"};
  for (Channel c : kAllChannels) {
    if (h.layout.has_channel(c)) {
      head.push_back(std::string(channel_name(c)) + " [" + std::string(channel_unit(c)) + "]");
    }
  }
  table.push_back(std::move(head));
  for (int j = 0; j < h.layout.dof; ++j) {
    std::vector<std::string> row{std::to_string(j + 1)};
    for (Channel c : kAllChannels) {
      if (!h.layout.has_channel(c)) continue;
      const auto& ranges = r.ranges[static_cast<size_t>(c)];
      if (static_cast<size_t>(j) < ranges.size() &&
          !std::isnan(ranges[static_cast<size_t>(j)].min)) {
        const JointRange& jr = ranges[static_cast<size_t>(j)];
        row.push_back(num(jr.min) + " .. " + num(jr.max));
      } else {
        row.push_back("n/a");
      }
    }
    table.push_back(std::move(row));
  }
  std::vector<size_t> width(table.front().size(), 0);
  for (const auto& row : table) {
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  out += "  ranges (finite values):\n";
  for (const auto& row : table) {
    std::string s = "    ";
    for (size_t i = 0; i < row.size(); ++i) {
      std::string cell = row[i];
      if (i == 0) {
        cell.insert(0, width[i] - cell.size(), ' ');  // joint numbers right-aligned
      } else if (i + 1 < row.size()) {
        cell.resize(width[i], ' ');
      }
      s += (i == 0 ? "" : "   ") + cell;
    }
    out += s + "\n";
  }
  return out;
}

std::string to_json(const std::vector<InspectReport>& reports) {
  nlohmann::json arr = nlohmann::json::array();
  for (const InspectReport& r : reports) {
    const LogHeader& h = r.header;
    nlohmann::json o;
    o["file"] = h.ref.file.string();
    o["log"] = h.ref.log;
    o["format"] = std::string(format_name(h.ref.format));
    o["robot"] = h.meta.robot;
    o["source"] = h.meta.source;
    o["schema_version"] = h.meta.schema_version;
    o["nominal_rate_hz"] = json_number(h.meta.nominal_rate_hz);
    o["metadata"] = h.meta.extra;
    o["dof"] = h.layout.dof;
    o["samples"] = static_cast<long long>(h.samples);
    o["t_first_s"] = json_number(h.t_first);
    o["t_last_s"] = json_number(h.t_last);
    o["duration_s"] = json_number(r.duration);
    o["median_dt_s"] = json_number(r.median_dt);
    o["rate_hz"] = json_number(r.rate_hz);
    o["jitter_dt_s"] = json_number(r.jitter_dt);
    o["min_dt_s"] = json_number(r.min_dt);
    o["max_dt_s"] = json_number(r.max_dt);
    o["gaps"] = r.gaps;
    o["non_finite"] = r.non_finite;
    nlohmann::json channels = nlohmann::json::array();
    nlohmann::json ranges = nlohmann::json::object();
    for (Channel c : kAllChannels) {
      if (!h.layout.has_channel(c)) continue;
      const std::string name(channel_name(c));
      channels.push_back(name);
      nlohmann::json joints = nlohmann::json::array();
      for (const JointRange& jr : r.ranges[static_cast<size_t>(c)]) {
        joints.push_back({{"min", json_number(jr.min)}, {"max", json_number(jr.max)}});
      }
      ranges[name] = std::move(joints);
    }
    o["channels"] = std::move(channels);
    o["has_state"] = h.layout.has_state;
    o["ranges"] = std::move(ranges);
    // Every kind is listed, zero or not, so consumers can index without checking for the key.
    nlohmann::json labels = nlohmann::json::object();
    long long total = 0;
    for (int k = 0; k < kLabelKindCount; ++k) {
      const long long n = r.label_counts[static_cast<size_t>(k)];
      labels[std::string(to_string(static_cast<LabelKind>(k)))] = n;
      total += n;
    }
    o["labels"] = std::move(labels);
    o["label_total"] = total;
    arr.push_back(std::move(o));
  }
  return arr.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace dteach::log
