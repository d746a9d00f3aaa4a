#pragma once
/// Whole-or-nothing output files: write to a temporary sibling, then rename over the target.
#include <compare>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace dteach {

class Error;  // error.hpp

/// Extension of `p` in lower case, with its dot (".h5"); empty when there is none.
[[nodiscard]] std::string lower_extension(const std::filesystem::path& p);

/// The one output rule of every command: an output may not be a file the command reads, nor
/// another output of the same run, nor a directory; an existing output is replaced only with
/// `force`. Files are compared by identity (device and inode, so a symlink, a hard link or another
/// spelling of an input is still that input); paths that do not exist yet by their canonical form.
/// Checked before any work, so a typo costs nothing and --force never replaces an input.
class OutputRule {
 public:
  explicit OutputRule(bool force) : force_(force) {}

  /// A file (or directory) the command reads. It need not exist: a CSV log's labels sidecar is
  /// read whenever it is present, so an output written there would become the log's labels.
  void add_input(const std::filesystem::path& file);
  void add_inputs(const std::vector<std::filesystem::path>& files);
  /// Checks `target` and records it as an output of this run (IoError naming it, and `option`
  /// when given, e.g. "--json"). "-" is standard output, which at most one output may use.
  void add_output(const std::filesystem::path& target, const std::string& option = {});
  [[nodiscard]] bool force() const noexcept { return force_; }

  /// What a file is compared by: device and inode when it exists, else its canonical path.
  struct Identity {
    bool exists = false;
    unsigned long long device = 0;
    unsigned long long inode = 0;
    std::string path;
    friend bool operator==(const Identity&, const Identity&) = default;
    /// Every field in order, so identities can key a std::set.
    friend auto operator<=>(const Identity&, const Identity&) = default;
  };

 private:
  struct Entry {
    std::filesystem::path given;
    Identity id;
    std::string option;
  };
  bool force_;
  bool stdout_taken_ = false;
  std::string stdout_option_;
  std::vector<Entry> inputs_;
  std::vector<Entry> outputs_;
};

/// The file identity OutputRule compares.
[[nodiscard]] OutputRule::Identity file_identity(const std::filesystem::path& p);

/// A temporary path beside `target`; commit() renames it onto target, the destructor removes it
/// if commit() was not reached (so an error never leaves a partial output).
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path target);
  /// Adopts `temp`, written (or not yet) by someone else (e.g. a CSV log's labels sidecar).
  AtomicOutput(std::filesystem::path target, std::filesystem::path temp);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();

  /// Path to write to.
  [[nodiscard]] const std::filesystem::path& temp_path() const noexcept { return temp_; }
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  /// Renames the temporary file onto the target (IoError on failure).
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
  int signal_slot_ = -1;  ///< registration for removal on SIGINT/SIGTERM (interrupt.hpp)
};

/// Several outputs of one run (e.g. a log, its timeline, a trajectory) as one set: each is
/// written to a temporary beside its target, commit() renames them all onto their targets and
/// removes the targets this run does not produce (an old trajectory.h5 after a run that taught
/// nothing). A failure before commit() leaves no output of the set, and no directory it created.
class OutputSet {
 public:
  /// Outputs anywhere (each target's directory must exist).
  OutputSet() = default;
  /// Creates `dir` (and its parents) when missing (IoError naming it).
  explicit OutputSet(std::filesystem::path dir);
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  /// Not committed: the temporaries go (AtomicOutput), the directory too if created and empty.
  ~OutputSet();
  /// Where to write `target`'s content (a temporary until commit()).
  [[nodiscard]] const std::filesystem::path& add(const std::filesystem::path& target);
  /// `temp`, which a writer may create (a CSV log's labels sidecar beside its temporary), is
  /// removed from now on if the set fails or a signal ends the run; at commit() it becomes
  /// `target` if it was written, else an existing `target` is removed (it would describe another
  /// run), just before the output added before it (its log) is renamed. Called before the
  /// writer starts, so no moment leaves it unregistered.
  void adopt_if_written(const std::filesystem::path& temp, const std::filesystem::path& target);
  /// `target` is not produced by this run: an existing file there is removed at commit().
  void remove_stale(const std::filesystem::path& target);
  /// Renames every temporary onto its target (each adopt_if_written() file just before the
  /// output added before it), then removes the stale targets (IoError).
  void commit();

 private:
  std::filesystem::path dir_;
  bool created_dir_ = false;
  int signal_slot_ = -1;  ///< the created directory, for removal on a signal (interrupt.hpp)
  bool committed_ = false;
  std::vector<std::unique_ptr<AtomicOutput>> outs_;
  std::vector<bool> optional_;  ///< per outs_ entry: from adopt_if_written()
  std::vector<std::filesystem::path> stale_;
};

/// Writes `text` to `target` atomically (IoError naming it when the write fails).
void write_text_file_atomic(const std::filesystem::path& target, const std::string& text);
/// Writes `text` to `file` in place (a temporary of someone's: OutputSet, AtomicOutput); an
/// IoError names `shown` (the output the user asked for) and the system's reason.
void write_text_file(const std::filesystem::path& file, const std::string& text,
                     const std::filesystem::path& shown);
/// IoError unless the directory `target` goes in exists, naming `option` ("--json") when given:
/// checked before any work, as the write would fail only at the end.
void check_output_directory(const std::filesystem::path& target, const std::string& option = "");

/// Rethrows `e` with its own type (InputError, ConfigError, IoError or Error), every mention of
/// `temp`, and of an AtomicOutput temporary beside `temp` or `target`, replaced by `target`: a
/// writer knows only the temporary it writes (".x.tmp-PID-N.h5"), the user only the output they
/// asked for. `temp` may be `target` (a writer that makes its own temporary). `also`: more such
/// (written, target) pairs, e.g. a CSV log's labels sidecar written beside its temporary.
[[noreturn]] void rethrow_for_target(
    const Error& e, const std::filesystem::path& temp, const std::filesystem::path& target,
    std::span<const std::pair<std::filesystem::path, std::filesystem::path>> also = {});

}  // namespace dteach
