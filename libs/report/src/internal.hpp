#pragma once
/// Private pieces of the report library shared between its sources.
#include <filesystem>
#include <string>
#include <vector>

#include "dteach/report/decimate.hpp"
#include "dteach/report/report.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::report::detail {

/// A session's timeline.csv (docs/formats.md "Behaviour timeline") as text cells: the header
/// and one row per event. InputError naming the file and row for a row with another cell count.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
[[nodiscard]] Table read_timeline(const std::filesystem::path& file);

/// Appends `v` to `out` as a JSON number with `decimals` digits after the point at most
/// (trailing zeros dropped), or `null` when not finite.
void append_fixed(std::string& out, double v, int decimals);
/// Appends `s` as a JSON string; "</" becomes "<\/" so the text can sit inside a <script>.
void append_json_string(std::string& out, const std::string& s);

/// Rows [begin, end) of `s`, packed for the page (docs/report.md, "Encoding"): the time column
/// as ticks of 10^-t_decimals s from `t0`, then every series as integers of 10^-y_decimals[k];
/// each column's values as differences from the previous finite one, zigzag-coded plus 1 (0 =
/// NaN), unsigned LEB128 varints; the columns one after another, zlib-deflated, base64.
[[nodiscard]] std::string pack_window(const Series& s, std::size_t begin, std::size_t end,
                                      double t0, int t_decimals, const std::vector<int>& y_decimals);

/// One log drawn in the page: its JSON object and its score.
struct LogPart {
  std::string json;
  scoring::LogScore score;
  long long samples = 0;
  long long rows = 0;         ///< envelope rows plus full-resolution samples
  long long window_rows = 0;  ///< of which full-resolution samples (in windows)
  long long candidates = 0;
  bool per_state = false;     ///< recognized per state (per-state sets and a state channel)
};
/// Reads, recognizes (scoring::recognize_by_state), scores and decimates one log (log_data.cpp).
[[nodiscard]] LogPart log_part(const log::LogRef& ref, const recognizer::ParamSets& sets,
                               const Options& options, int index);

}  // namespace dteach::report::detail
