#pragma once
/// `dteach report`: one self-contained interactive HTML page for logs, datasets and the output
/// directories of `dteach teach` / `dteach replay` (docs/report.md). The page embeds uPlot and
/// its data; it needs no network and no other file to open.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::report {

/// What a path given to `dteach report` is.
enum class SourceKind {
  logs,    ///< a log file, a dataset file or a directory of logs
  teach,   ///< `dteach teach -o DIR`: log.h5, timeline.csv (trajectory.h5)
  replay,  ///< `dteach replay TRAJ --scenario F -o DIR`: log.h5, timeline.csv, stats.json
  audit,   ///< `dteach replay --log F -o DIR`: decided.h5, timeline.csv (trajectory.h5)
};
[[nodiscard]] const char* to_string(SourceKind k) noexcept;

/// One path of the command line, recognized.
struct Source {
  std::filesystem::path path;
  SourceKind kind = SourceKind::logs;
  std::vector<log::LogRef> logs;    ///< the logs to draw (a session directory's log only)
  std::filesystem::path timeline;   ///< DIR/timeline.csv of a session; empty otherwise
  std::filesystem::path stats;      ///< DIR/stats.json of a closed-loop replay; empty otherwise
};

/// Recognizes `path`: a directory holding timeline.csv and log.h5 or decided.h5 is a session
/// output (replay when stats.json is there too); anything else is read as logs (log::list_logs).
/// InputError for a path that does not exist or a directory without any log.
[[nodiscard]] Source classify(const std::filesystem::path& path);

/// Options of a page.
struct Options {
  /// recognizer of plain logs (the tool: --params, else the paper's Table 2)
  recognizer::Params params;
  /// recognizer of session outputs (the tool: --params, else the behaviour's default, which is
  /// what the state machine ran)
  recognizer::Params session_params;
  /// per-state sets (`recognizer.force_free:`, paper Section III.B): the force-free set of plain
  /// logs and of session outputs, `params` / `session_params` being the locked sets. A log with a
  /// state channel then takes each candidate from the set of the state it began in, as `dteach
  /// score` does; empty or equal to the locked set: one set, as without per-state sets.
  std::optional<recognizer::Params> force_free;
  std::optional<recognizer::Params> session_force_free;
  log::ReadOptions read;
  /// pixel columns of the decimation: buckets per log over its whole duration; >= 16
  int columns = 2000;
  /// half-width of the full-resolution window around each candidate [s]; >= 0
  double full_resolution_s = 1.0;
  /// shown in the page's footer (the tool: "dteach 0.1.0 (abc123)")
  std::string generator = "dteach";
  /// ConfigError naming the field, its value and the rule.
  void validate() const;
};

/// What a page holds, for the command's one-line report and for tests.
struct PageStats {
  long long logs = 0;
  long long samples = 0;     ///< samples read
  long long rows = 0;        ///< rows embedded: the envelope's plus the full-resolution samples
  long long window_rows = 0; ///< of which full-resolution samples (the windows around candidates)
  long long candidates = 0;  ///< markers (every recognizer candidate)
  long long false_negatives = 0;
  long long bytes = 0;       ///< size of the page
  /// logs recognized with the locked set alone although per-state sets were given (they have no
  /// state channel), and the first of them ("file 'F', log 'L'")
  long long locked_only = 0;
  std::string first_locked_only;
};

struct Page {
  std::string html;
  PageStats stats;
};

/// Whether uPlot was compiled in (scripts/setup had installed it when the build was configured).
[[nodiscard]] bool have_uplot() noexcept;
/// The embedded uPlot version ("1.6.32"); empty without it.
[[nodiscard]] std::string uplot_version();

/// Reads every log of `sources`, runs the recognizer, scores it against its labels and builds
/// the page. ConfigError "built without uPlot: run scripts/setup and reconfigure" when
/// !have_uplot(); InputError / ConfigError naming the file and log otherwise.
[[nodiscard]] Page build_page(const std::vector<Source>& sources, const Options& options);

/// The page's data block (the JSON inside <script id="dteach-data">), for tests: build_page's
/// content without the HTML around it. Same errors as build_page, except that it needs no uPlot.
[[nodiscard]] std::string page_data(const std::vector<Source>& sources, const Options& options,
                                    PageStats* stats = nullptr);

}  // namespace dteach::report
