#pragma once
/// `dteach inspect`: a streaming summary of a log's timing, values and labels.
#include <array>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace dteach::log {

struct JointRange {
  double min = 0.0;
  double max = 0.0;
};

struct InspectReport {
  LogHeader header;
  double duration = 0.0;      ///< t_last - t_first [s]
  double median_dt = 0.0;     ///< [s]
  double rate_hz = 0.0;       ///< 1 / median_dt [Hz]
  double jitter_dt = 0.0;     ///< standard deviation of dt [s]
  double min_dt = 0.0;        ///< [s]
  double max_dt = 0.0;        ///< [s]
  long long gaps = 0;         ///< intervals with dt > 1.5 x median_dt
  long long non_finite = 0;   ///< NaN/Inf values over all channels
  /// Per present channel (indexed by Channel), per joint: finite min/max. Empty when absent.
  std::array<std::vector<JointRange>, kChannelCount> ranges;
  std::array<long long, kLabelKindCount> label_counts{};
};

/// Reads the whole log through `reader` in blocks of `block_rows` samples, in bounded memory.
/// median_dt is exact to 1e-7 s (dts are binned at 100 ns; the bins merge pairwise only if a log
/// uses more than 65536 distinct bins), and gaps are counted on the same bins. jitter_dt is the
/// population standard deviation. The result does not depend on `block_rows`.
[[nodiscard]] InspectReport inspect(LogReader& reader, Index block_rows = 65536);

[[nodiscard]] std::string to_text(const InspectReport& report);
/// JSON array (nlohmann-json dump) with one object per report.
[[nodiscard]] std::string to_json(const std::vector<InspectReport>& reports);

}  // namespace dteach::log
