#pragma once
/// Whole-or-nothing output files: write to a temporary sibling, then rename over the target.
#include <filesystem>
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
};

/// Writes `text` to `target` atomically.
void write_text_file_atomic(const std::filesystem::path& target, const std::string& text);

}  // namespace dteach
