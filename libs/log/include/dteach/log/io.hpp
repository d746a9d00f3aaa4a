#pragma once
/// Reading and writing joint logs: HDF5 format v1 and CSV interchange (docs/formats.md).
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/log/log.hpp"

namespace dteach::log {

enum class Format { hdf5, csv, rosbag };

/// Detects the format: .h5/.hdf5 -> hdf5, .csv and .csv.gz -> csv, a directory with a
/// metadata.yaml (a rosbag2 bag) or a .mcap / .db3 file -> rosbag, otherwise by the HDF5
/// signature.
/// Throws InputError for a missing or unreadable file.
[[nodiscard]] Format detect_format(const std::filesystem::path& file);

/// One log inside a dataset: an HDF5 group of a file, a CSV file, or a ROS 2 bag (one topic of
/// it, ReadOptions::bag).
struct LogRef {
  std::filesystem::path file;  ///< for a rosbag2 directory, the directory
  std::string log;  ///< HDF5 group name, or the CSV file / bag directory / .mcap stem
  Format format = Format::hdf5;
};

/// Everything about a log except its samples.
struct LogHeader {
  LogRef ref;
  Metadata meta;
  Layout layout;
  Index samples = 0;
  double t_first = 0.0;  ///< first timestamp [s]
  double t_last = 0.0;   ///< last timestamp [s]
  std::vector<Label> labels;
  /// Problems reading survives (a truncated bag read up to its cut), one line each; also
  /// printed once per file on stderr as "dteach: warning: ...".
  std::vector<std::string> warnings;
};

/// Streams one log in blocks, in bounded memory. Every block is validated as it is read
/// (SampleValidator); errors are InputError naming file, log, row and column.
class LogReader {
 public:
  virtual ~LogReader() = default;
  [[nodiscard]] virtual const LogHeader& header() const noexcept = 0;
  /// Reads up to `max_rows` (>= 1) samples following the previous block into `block`
  /// (reusing its storage). Returns false, with block.rows() == 0, at the end of the log.
  virtual bool next(SampleBlock& block, Index max_rows) = 0;
  /// Number of NaN/Inf values seen so far (only non-zero with ReadOptions::allow_nan).
  [[nodiscard]] virtual long long non_finite_count() const noexcept = 0;
};

/// Every log in the given files and directories, in a deterministic order: files in the order
/// given, directories walked (non-recursively) in sorted order taking *.h5, *.hdf5, *.csv and
/// *.mcap (but not *.labels.csv sidecars), the logs of an HDF5 file in name order. A rosbag2
/// directory (one with a metadata.yaml) is one log, not a directory of logs.
[[nodiscard]] std::vector<LogRef> list_logs(std::span<const std::filesystem::path> paths);
/// The files list_logs takes its logs from, in the same order (directories expanded, nothing
/// opened): for callers that go on past a bad file (`score --keep-going`).
[[nodiscard]] std::vector<std::filesystem::path> list_log_files(
    std::span<const std::filesystem::path> paths);

/// Every file reading `refs` opens: each log's file (a bag's metadata.yaml and storage files
/// too) and its labels sidecar whether or not it exists (an output written there would become the log's labels). For OutputRule.
[[nodiscard]] std::vector<std::filesystem::path> files_read(std::span<const LogRef> refs);
/// `paths` themselves and files_read(list_logs(paths)): what a command given `paths` reads.
[[nodiscard]] std::vector<std::filesystem::path> input_files(
    std::span<const std::filesystem::path> paths);

[[nodiscard]] std::unique_ptr<LogReader> open_log(const LogRef& ref, const ReadOptions& options = {});

/// Streams a log held in memory (which must outlive the reader), e.g. to run streaming code on
/// generated data. The log is validated first (InputError). `file`: the file it was read from,
/// which its messages and header name (empty: none).
[[nodiscard]] std::unique_ptr<LogReader> open_memory_log(const JointLog& log,
                                                         const ReadOptions& options = {},
                                                         const std::filesystem::path& file = {});

/// Loads a whole log into memory (for small logs), validated.
[[nodiscard]] JointLog read_log(const LogRef& ref, const ReadOptions& options = {});

/// Loads every log of the given paths.
[[nodiscard]] std::vector<JointLog> read_logs(std::span<const std::filesystem::path> paths,
                                              const ReadOptions& options = {});

// ---------------------------------------------------------------- HDF5

/// The compression of an HDF5 output's sample datasets (docs/formats.md).
enum class Hdf5Codec {
  deflate,  ///< HDF5's built-in gzip filter (deflate_level; 0 = uncompressed): any reader
  lz4,      ///< the registered LZ4 filter plugin (id 32004): readers need the plugin
  zstd,     ///< the registered Zstandard filter plugin (id 32015): readers need the plugin
};

/// Tuning knobs of the HDF5 writer.
struct Hdf5WriteOptions {
  /// samples per chunk, at most: a log's chunks are capped at its length when it is known
  /// (Hdf5Writer::begin_log's rows_hint), so a short log is not padded to a whole chunk
  Index chunk_rows = 4096;
  int deflate_level = 1;  ///< gzip level 0..9 (0 = no compression); for Hdf5Codec::deflate
  bool shuffle = true;    ///< byte-shuffle filter before the compressor
  Hdf5Codec codec = Hdf5Codec::deflate;
  void validate() const;  ///< ConfigError naming the field
};

/// Parses a `--compression` value: `none`, `deflate` (level 1), `deflate:LEVEL` (0..9), `lz4` or
/// `zstd` (each with shuffle). ConfigError naming `option` for a bad value, or for a plugin filter
/// this HDF5 library cannot load (naming the filter id and what to install).
[[nodiscard]] Hdf5WriteOptions parse_hdf5_compression(const std::string& spec,
                                                      const std::string& option = "--compression");
/// The `--compression` spelling of `options` ("deflate:1", "none", "lz4", "zstd").
[[nodiscard]] std::string hdf5_compression_name(const Hdf5WriteOptions& options);

class Hdf5EncodedLog;

/// Writes logs into one new HDF5 file, streaming. The file appears at `target` only on commit();
/// an exception or destruction before commit() leaves nothing behind.
class Hdf5Writer {
 public:
  explicit Hdf5Writer(std::filesystem::path target, Hdf5WriteOptions options = {});
  ~Hdf5Writer();
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  /// Starts a new log (group) named meta.name; the previous log must have been ended.
  /// `rows_hint` > 0: the log's length when known, which caps its chunk rows (more rows may
  /// still be appended).
  void begin_log(const Metadata& meta, const Layout& layout, Index rows_hint = 0);
  /// Appends samples (every channel of the layout present, dof columns).
  void append(const SampleBlock& block);
  /// Ends the current log, writing its labels.
  void end_log(std::span<const Label> labels);
  /// Writes a whole log compressed beforehand by encode_hdf5_log with this writer's options:
  /// the same file as begin_log + append + end_log of encoded.log().
  void write_encoded(const Hdf5EncodedLog& encoded);
  /// Closes the file and renames it onto the target.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A log with its sample chunks already compressed (encode_hdf5_log), so that worker threads
/// compress and one thread writes (Hdf5Writer::write_encoded). Lz4 / zstd chunks are left to the
/// HDF5 plugin on the writing thread.
class Hdf5EncodedLog {
 public:
  Hdf5EncodedLog();
  ~Hdf5EncodedLog();
  Hdf5EncodedLog(Hdf5EncodedLog&&) noexcept;
  Hdf5EncodedLog& operator=(Hdf5EncodedLog&&) noexcept;
  [[nodiscard]] const JointLog& log() const noexcept;

 private:
  friend class Hdf5Writer;
  friend Hdf5EncodedLog encode_hdf5_log(JointLog log, const Hdf5WriteOptions& options);
  struct Data;
  std::unique_ptr<Data> d_;
};

/// Compresses `log`'s samples as an Hdf5Writer with `options` would; calls no HDF5 function, so
/// it may run on any thread. The log is validated when written.
[[nodiscard]] Hdf5EncodedLog encode_hdf5_log(JointLog log, const Hdf5WriteOptions& options);

/// Writes whole logs into a new HDF5 file (atomically).
void write_hdf5(const std::filesystem::path& target, std::span<const JointLog> logs,
                const Hdf5WriteOptions& options = {});

// ---------------------------------------------------------------- CSV

/// Path of the labels sidecar of a CSV log: "dir/run.csv" -> "dir/run.labels.csv"; a gzipped
/// log's sidecar is plain CSV too: "dir/run.csv.gz" -> "dir/run.labels.csv".
[[nodiscard]] std::filesystem::path csv_labels_path(const std::filesystem::path& csv);
/// The labels sidecar of a log file: `<stem>.labels.csv` beside a CSV log (csv_labels_path) or
/// beside a one-log HDF5 file (`d.h5` -> `d.labels.csv`), whose logs have no labels of their own.
[[nodiscard]] std::filesystem::path labels_sidecar_path(const std::filesystem::path& file);

/// How a CSV log is written.
struct CsvWriteOptions {
  /// The header row only, without the `# key: value` metadata preamble (docs/formats.md): for
  /// PlotJuggler and spreadsheets. dteach reads it back, but without robot, rate and source.
  bool plain = false;
};

/// Writes one log as CSV, streaming: the metadata and header row at construction, samples block
/// by block (memory bounded by one block plus a 1 MiB text buffer), the labels sidecar at
/// commit(). Nothing appears at `target` or its sidecar before commit(); an exception or
/// destruction before it leaves no file behind. Doubles are written in shortest round-trip form,
/// so CSV -> HDF5 -> CSV is bit-exact. Blocks are validated as they come (NaN/Inf allowed);
/// errors are InputError naming the target, the log and the 0-based sample index.
class CsvWriter {
 public:
  CsvWriter(std::filesystem::path target, const Metadata& meta, const Layout& layout,
            CsvWriteOptions options = {});
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Appends samples (every channel of the layout present, dof columns).
  void append(const SampleBlock& block);
  /// Writes the labels sidecar (or removes a stale one when there are no labels), then renames
  /// both files onto their targets. The labels are checked against the samples written.
  void commit(std::span<const Label> labels);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes one log as CSV (plus its labels sidecar when it has labels), atomically (CsvWriter).
void write_csv(const std::filesystem::path& target, const JointLog& log);

/// Writes one log as CSV into `outs` (its labels sidecar too, or, without labels, the removal
/// of an old one at `target`'s): nothing appears before outs.commit().
void stage_csv(OutputSet& outs, const std::filesystem::path& target, const JointLog& log);
/// Same, streaming the log from `reader` in blocks of `block_rows` (bounded memory).
void stage_csv(OutputSet& outs, const std::filesystem::path& target, LogReader& reader,
               Index block_rows = 65536, CsvWriteOptions options = {});

}  // namespace dteach::log
