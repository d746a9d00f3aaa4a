#pragma once
/// The outputs of one command run: planned before any work, written as one set after it.
///
/// libs/core holds the logic: OutputRule (an output is never a file the command reads, nor
/// another output of the run, and replaces an existing file only with --force) and OutputSet
/// (every output renamed into place at once; none left behind on failure). This is how the
/// subcommands use them, which each used to spell out: which options are inputs and outputs,
/// '-' for standard output, the log-file kinds an output may name (libs/log's CSV sidecar
/// included), the output directory, and the order "report to stdout, then rename", so that a
/// lost report leaves no file behind either. It is CLI glue, so it lives with the tools.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"

namespace dteach::cli {

/// What a log output names: OUT.h5 / OUT.hdf5, OUT.csv (one log), or DIR/ (a CSV per log).
enum class LogTarget : std::uint8_t { hdf5, csv, directory };

/// The kind `target` names, if it is one of `allowed`: a directory when it ends in '/' or is one
/// (and a directory is allowed), else by its extension. ConfigError otherwise: "output 'X': name an HDF5 file (.h5, .hdf5), a CSV
/// file (.csv) or a directory ending in '/' for one CSV per log" (the allowed ones), then `note`.
[[nodiscard]] LogTarget log_target(const std::filesystem::path& target,
                                   std::initializer_list<LogTarget> allowed,
                                   std::string_view note = {});

class OutputPlan {
 public:
  explicit OutputPlan(bool force) : rule_(force) {}
  OutputPlan(const OutputPlan&) = delete;
  OutputPlan& operator=(const OutputPlan&) = delete;

  // --- Before the work. Inputs first: an output is compared with the inputs named so far.

  /// A file the command reads (empty: none). It need not exist.
  OutputPlan& input(const std::filesystem::path& file);
  OutputPlan& inputs(const std::vector<std::filesystem::path>& files);
  /// Every file the logs `paths` name are read from (log::input_files: sidecars included).
  OutputPlan& logs(std::span<const std::filesystem::path> paths);

  /// An output file, named by `option` in messages ("--json"; empty for -o). Empty: none;
  /// "-": standard output (at most one output may take it). IoError when refused.
  OutputPlan& output(const std::filesystem::path& target, const std::string& option = {});
  /// A log output of the `kind` log_target() gave it: the file; for a CSV log its labels sidecar
  /// too (write_csv replaces or removes it); for a directory, directory(target) (its files are
  /// planned with csv_log() once their names are known).
  OutputPlan& log(const std::filesystem::path& target, LogTarget kind);
  /// A CSV log and its labels sidecar.
  OutputPlan& csv_log(const std::filesystem::path& target);
  /// The directory the outputs go into: IoError "output 'DIR' exists and is not a directory"
  /// now; created (with its parents) when the first output is staged, removed again when the
  /// run fails before commit().
  OutputPlan& directory(const std::filesystem::path& dir);

  // --- After the work.

  /// Where to write `target`'s content: a temporary until commit().
  [[nodiscard]] const std::filesystem::path& stage(const std::filesystem::path& target);
  /// `write(temp)` into target's temporary; an Error it throws names `target`, not the
  /// temporaries (rethrow_for_target). For writers of their own (trajectories, datasets).
  template <class Write>
  void stage_with(const std::filesystem::path& target, Write&& write) {
    const std::filesystem::path& temp = stage(target);
    try {
      write(temp);
    } catch (const Error& e) {
      rethrow_for_target(e, temp, target);
    }
  }
  /// `text` as the file `target`; "-": standard output, after the report; empty: nothing.
  void stage_text(const std::filesystem::path& target, std::string text);
  /// How stage_logs writes HDF5 (`--compression`, hdf5_write_options).
  OutputPlan& hdf5(const log::Hdf5WriteOptions& options) {
    hdf5_ = options;
    return *this;
  }
  /// Logs as `target`: one CSV log (with its sidecar) or an HDF5 file, by its extension.
  void stage_logs(const std::filesystem::path& target, std::span<const log::JointLog> logs);
  /// `target` is not produced by this run: an existing file there is removed at commit().
  void remove_stale(const std::filesystem::path& target);
  /// Without a staged document on standard output: writes `report` there, then renames every
  /// staged output into place (IoError when the write fails; then no output appears). With one:
  /// writes the document, renames the outputs into place, then writes `report` to standard error,
  /// where a failed write is ignored (the report only informs; the run has delivered).
  void commit(std::string_view report);

 private:
  OutputSet& set();

  OutputRule rule_;
  std::filesystem::path dir_;
  std::optional<OutputSet> set_;
  std::optional<std::string> stdout_doc_;
  log::Hdf5WriteOptions hdf5_;
};

}  // namespace dteach::cli
