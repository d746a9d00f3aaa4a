#pragma once
/// Private glue between the format back-ends and the format-independent entry points.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace dteach::log::detail {

/// Names of the log groups of an HDF5 dataset file, sorted. InputError for non-HDF5/truncated files.
[[nodiscard]] std::vector<std::string> list_hdf5_logs(const std::filesystem::path& file);

[[nodiscard]] std::unique_ptr<LogReader> open_hdf5_log(const LogRef& ref, const ReadOptions& options);
[[nodiscard]] std::unique_ptr<LogReader> open_csv_log(const LogRef& ref, const ReadOptions& options);
[[nodiscard]] std::unique_ptr<LogReader> open_bag_log(const LogRef& ref, const ReadOptions& options);

/// A rosbag2 directory: a directory with a metadata.yaml.
[[nodiscard]] bool is_bag_directory(const std::filesystem::path& p);
/// A bare bag storage file: *.mcap or *.db3.
[[nodiscard]] bool is_bag_file_name(const std::filesystem::path& p);
/// The log name of a bag: the directory's name, or the storage file's stem.
[[nodiscard]] std::string bag_log_name(const std::filesystem::path& bag);
/// What reading a bag directory opens besides the directory: metadata.yaml and the storage files
/// it names (those that exist). Empty for a bare file.
[[nodiscard]] std::vector<std::filesystem::path> bag_files_read(const std::filesystem::path& bag);

/// True for a gzip-compressed CSV log name: *.csv.gz, any case.
[[nodiscard]] bool is_gzip_csv_name(const std::filesystem::path& file);
/// Name of the log of a CSV file: its stem, without .csv or .csv.gz ("run7.csv.gz" -> "run7").
[[nodiscard]] std::string csv_log_name(const std::filesystem::path& file);

/// True when the file starts with the HDF5 signature (at offset 0; user blocks are not produced
/// by dteach and not searched).
[[nodiscard]] bool has_hdf5_signature(const std::filesystem::path& file);

/// Reads and validates a `.labels.csv` sidecar for the log of `header` (its time range and dof).
[[nodiscard]] std::vector<Label> read_labels_sidecar(const std::filesystem::path& sidecar,
                                                     const LogRef& ref, const LogHeader& header);

/// Where-context for a log.
[[nodiscard]] inline Where where_of(const LogRef& ref) {
  Where w;
  w.file = ref.file.string();
  w.log = ref.log;
  return w;
}

}  // namespace dteach::log::detail
