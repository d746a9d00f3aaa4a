#pragma once
/// Whole-or-nothing output files: write to a temporary sibling, then rename over the target.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace dteach {

/// Extension of `p` in lower case, with its dot (".h5"); empty when there is none.
[[nodiscard]] std::string lower_extension(const std::filesystem::path& p);

/// Refuses an output path that is a directory, or that exists unless `force` (IoError naming it
/// and, for an existing file, the --force flag).
void refuse_existing_output(const std::filesystem::path& target, bool force);

/// Refuses `output` when it names the same file as any of `inputs` (IoError naming both).
void ensure_not_an_input(const std::filesystem::path& output,
                         const std::vector<std::filesystem::path>& inputs);

/// A temporary path beside `target`; commit() renames it onto target, the destructor removes it
/// if commit() was not reached (so an error never leaves a partial output).
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path target);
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
  /// Creates `dir` (and its parents) when missing (IoError naming it).
  explicit OutputSet(std::filesystem::path dir);
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  /// Not committed: the temporaries go (AtomicOutput), the directory too if created and empty.
  ~OutputSet();
  /// Where to write `target`'s content (a temporary until commit()).
  [[nodiscard]] const std::filesystem::path& add(const std::filesystem::path& target);
  /// `target` is not produced by this run: an existing file there is removed at commit().
  void remove_stale(const std::filesystem::path& target);
  /// Renames every temporary onto its target, then removes the stale targets (IoError).
  void commit();

 private:
  std::filesystem::path dir_;
  bool created_dir_ = false;
  int signal_slot_ = -1;  ///< the created directory, for removal on a signal (interrupt.hpp)
  bool committed_ = false;
  std::vector<std::unique_ptr<AtomicOutput>> outs_;
  std::vector<std::filesystem::path> stale_;
};

/// Writes `text` to `target` atomically.
void write_text_file_atomic(const std::filesystem::path& target, const std::string& text);

}  // namespace dteach
