#pragma once
/// The output files of one session (log, timeline, trajectory, statistics) as one set: each is
/// written to a temporary beside its target, commit() renames them all onto their targets and
/// removes the targets this run does not produce (an old trajectory.h5 after a run that taught
/// nothing). A failure before commit() leaves no output of the set, and no directory it created.
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dteach/behavior/events.hpp"
#include "dteach/core/atomic_file.hpp"

namespace dteach::behavior {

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
  bool committed_ = false;
  std::vector<std::unique_ptr<AtomicOutput>> outs_;
  std::vector<std::filesystem::path> stale_;
};

/// The timeline as the text of `target`'s format (.csv or .json; ConfigError otherwise).
[[nodiscard]] std::string timeline_text(const std::filesystem::path& target,
                                        std::span<const Event> events);

}  // namespace dteach::behavior
