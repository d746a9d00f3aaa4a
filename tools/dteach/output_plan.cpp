// The outputs of one command run (output_plan.hpp).
#include "output_plan.hpp"

#include <algorithm>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace fs = std::filesystem;

namespace {

bool allows(std::initializer_list<LogTarget> allowed, LogTarget t) {
  return std::find(allowed.begin(), allowed.end(), t) != allowed.end();
}

/// "an HDF5 file (.h5, .hdf5), a CSV file (.csv) or a directory ...": the allowed kinds, in
/// that order, joined as a list.
std::string kinds_text(std::initializer_list<LogTarget> allowed) {
  std::vector<std::string> k;
  if (allows(allowed, LogTarget::hdf5)) k.emplace_back("an HDF5 file (.h5, .hdf5)");
  if (allows(allowed, LogTarget::csv)) k.emplace_back("a CSV file (.csv)");
  if (allows(allowed, LogTarget::directory)) {
    k.emplace_back("a directory ending in '/' for one CSV per log");
  }
  std::string s;
  for (std::size_t i = 0; i < k.size(); ++i) {
    s += (i == 0 ? "" : i + 1 == k.size() ? " or " : ", ") + k[i];
  }
  return s;
}

}  // namespace

LogTarget log_target(const fs::path& target, std::initializer_list<LogTarget> allowed,
                     std::string_view note) {
  std::error_code ec;
  if (allows(allowed, LogTarget::directory) &&
      (target.string().ends_with('/') || fs::is_directory(target, ec))) {
    return LogTarget::directory;
  }
  const std::string e = lower_extension(target);
  if (e == ".csv" && allows(allowed, LogTarget::csv)) return LogTarget::csv;
  if ((e == ".h5" || e == ".hdf5") && allows(allowed, LogTarget::hdf5)) return LogTarget::hdf5;
  throw ConfigError("output '" + target.string() + "': name " + kinds_text(allowed) +
                    std::string(note));
}

OutputPlan& OutputPlan::input(const fs::path& file) {
  if (!file.empty()) rule_.add_input(file);
  return *this;
}

OutputPlan& OutputPlan::inputs(const std::vector<fs::path>& files) {
  for (const fs::path& f : files) input(f);
  return *this;
}

OutputPlan& OutputPlan::logs(std::span<const fs::path> paths) {
  rule_.add_inputs(log::input_files(paths));
  return *this;
}

OutputPlan& OutputPlan::output(const fs::path& target, const std::string& option) {
  if (target.empty()) return *this;
  // The run's output directory (directory()) is created before the writes: an output in it, or
  // in one of the parents it is created with, is not checked for its directory.
  const auto within = [](const fs::path& dir, const fs::path& up) {
    const auto norm = [](const fs::path& x) {
      std::error_code e;
      std::string t = fs::weakly_canonical(fs::absolute(x, e), e).lexically_normal().string();
      while (t.size() > 1 && t.back() == '/') t.pop_back();
      return t;
    };
    const std::string d = norm(dir);
    const std::string u = norm(up);
    if (d.empty() || u.empty()) return false;  // unresolvable (e.g. a name too long): checked
    return d == u || d.starts_with(u == "/" ? u : u + "/");  // `up` is dir or an ancestor
  };
  if (dir_.empty() || !within(dir_, target.parent_path())) check_output_directory(target, option);
  rule_.add_output(target, option);
  return *this;
}

OutputPlan& OutputPlan::log(const fs::path& target, LogTarget kind) {
  switch (kind) {
    case LogTarget::directory:
      return directory(target);
    case LogTarget::csv:
      return csv_log(target);
    case LogTarget::hdf5:
      break;
  }
  return output(target);
}

OutputPlan& OutputPlan::csv_log(const fs::path& target) {
  return output(target).output(log::csv_labels_path(target));
}

OutputPlan& OutputPlan::directory(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw IoError("output '" + dir.string() + "' exists and is not a directory");
  }
  dir_ = dir;
  return *this;
}

OutputSet& OutputPlan::set() {
  if (!set_) {
    if (dir_.empty()) {
      set_.emplace();
    } else {
      set_.emplace(dir_);
    }
  }
  return *set_;
}

const fs::path& OutputPlan::stage(const fs::path& target) { return set().add(target); }

void OutputPlan::stage_text(const fs::path& target, std::string text) {
  if (target.empty()) return;
  if (target == "-") {
    stdout_doc_ = std::move(text);
  } else {
    // The set's temporary is the atomic step: written in place, renamed at commit().
    write_text_file(stage(target), text, target);
  }
}

void OutputPlan::stage_logs(const fs::path& target, std::span<const log::JointLog> logs) {
  if (lower_extension(target) == ".csv") {
    if (logs.size() != 1) {
      throw Error("output '" + target.string() + "' is one CSV log, given " +
                  std::to_string(logs.size()));
    }
    log::stage_csv(set(), target, logs.front());
  } else {
    stage_with(target, [&](const fs::path& temp) { log::write_hdf5(temp, logs, hdf5_); });
  }
}

void OutputPlan::remove_stale(const fs::path& target) { set().remove_stale(target); }

void OutputPlan::commit(std::string_view report) {
  if (!stdout_doc_) {
    write_stream(stdout, report);  // the report is the result: a failed write fails the run
    if (set_) set_->commit();
    return;
  }
  // The document first, then the files: when standard output fails, the run's one line says so
  // and no report that reads like a success precedes it. The report, on standard error beside
  // the document, comes last and only informs: a closed or full stderr (`2>&-`) costs nothing
  // the run delivered.
  write_stdout(*stdout_doc_);
  if (set_) set_->commit();
  try {
    write_stream(stderr, report);
  } catch (const IoError&) {
  }
}

}  // namespace dteach::cli
