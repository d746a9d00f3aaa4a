#pragma once
/// Converting joint logs between CSV and HDF5 (`dteach convert`), lossless both ways: CSV holds
/// shortest round-trip doubles, HDF5 raw float64.
///
/// CSV -> HDF5: one CSV log, or a directory of them, into one HDF5 file (a group per log).
/// HDF5 -> CSV: one log into OUTPUT (a .csv file), several into OUTPUT as a directory.
/// ROS 2 bag -> HDF5 (OUTPUT *.h5) or CSV (OUTPUT *.csv or a directory): the bag's topic as one log.
///
/// Two steps, PlanConvert() then Convert(plan), because every decision (direction, which logs,
/// the file each goes to) and every refusal can be taken before a byte is written: a caller (or a
/// test) sees what a conversion would do, and a typo costs nothing. The summary has no status:
/// a conversion is all or nothing (one output set, published at the end), so a failure is an
/// exception with a located one-line message, as for every reader, and leaves no output.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace dteach::log {

struct ConvertOptions {
  std::filesystem::path input;   ///< a CSV log, a directory of CSV logs, or an HDF5 file
  std::filesystem::path output;  ///< *.h5 / *.hdf5 for CSV input; *.csv or a directory for HDF5
  std::string log;               ///< convert only the log of this name (`--log`); empty: all
  bool allow_nan = false;        ///< accept NaN/Inf samples (kept as they are)
  /// Column map of CSV inputs in another layout (columns.hpp); null = dteach's own layout.
  std::shared_ptr<const ColumnMap> columns = nullptr;
  /// ROS 2 bag inputs: topic, clock, joint names (log.hpp BagOptions).
  BagOptions bag = {};
  bool force = false;            ///< replace existing outputs (never an input)
  /// CSV outputs with the header row only, no metadata preamble (`--plain`; CsvWriteOptions)
  bool plain = false;
  /// Rows per block when streaming either way [samples]: a few MB per block for a 7-joint arm.
  Index block_rows = 65536;
  Hdf5WriteOptions hdf5;  ///< chunking and compression of an HDF5 output
  /// ConfigError "convert option <field> = <value>: <rule>" (hdf5: Hdf5WriteOptions::validate).
  void validate() const;
};

/// One log of the input and the file it is written to.
struct ConvertItem {
  LogRef source;
  /// To HDF5: the output file, where the log becomes the group source.log; to CSV: its own file.
  std::filesystem::path target;
};

struct ConvertPlan {
  ConvertOptions options;     ///< as validated
  Format from = Format::csv;  ///< every log of the input has this format
  Format to = Format::hdf5;
  std::vector<ConvertItem> items;  ///< in list_logs order
  /// Every path the conversion writes, replaces or removes, each checked by OutputRule: the HDF5
  /// file, or each CSV and its labels sidecar (rewritten, or removed for a log without labels).
  std::vector<std::filesystem::path> outputs;
  /// To CSV: the logs go into `options.output` as a directory, one `<log>.csv` each.
  bool into_directory = false;
  /// To CSV: the directory of the output set, created when missing (and removed again on failure).
  std::filesystem::path directory;
};

struct ConvertSummary {
  ConvertPlan plan;
  Index samples = 0;         ///< over all logs
  long long non_finite = 0;  ///< NaN/Inf values kept (non-zero only with allow_nan)
  std::string message;       ///< one line: "converted 2 CSV logs (3000 samples) into 'all.h5'"
};

/// Every decision and refusal of a conversion; nothing is written. Throws ConfigError (validate(),
/// an output named for the wrong format), InputError (an unreadable input, a missing or ambiguous
/// `log`, mixed formats, log names unusable as file names) and IoError (OutputRule: an output that
/// is an input, or exists without `force`), each naming the file or log.
[[nodiscard]] ConvertPlan PlanConvert(
    const ConvertOptions& options);  // NOLINT(readability-identifier-naming)

/// Carries out `plan`, right after PlanConvert (its checks are not repeated): streams every log
/// in blocks, validating each. Nothing appears before the end; an error in any log, a full disk
/// or an interruption leaves no output, and no directory this run created.
[[nodiscard]] ConvertSummary Convert(
    const ConvertPlan& plan);  // NOLINT(readability-identifier-naming)

/// PlanConvert(options), then Convert.
[[nodiscard]] ConvertSummary Convert(
    const ConvertOptions& options);  // NOLINT(readability-identifier-naming)

}  // namespace dteach::log
