#include "dteach/core/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <fstream>
#include <system_error>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/interrupt.hpp"

namespace dteach {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

OutputRule::Identity file_identity(const fs::path& p) {
  OutputRule::Identity id;
  struct stat st {};
  if (::stat(p.c_str(), &st) == 0) {
    id.exists = true;
    id.device = static_cast<unsigned long long>(st.st_dev);
    id.inode = static_cast<unsigned long long>(st.st_ino);
    return id;
  }
  // Not there yet: the canonical form still resolves symlinked directories and "a/./b".
  std::error_code ec;
  fs::path abs = fs::absolute(p, ec);
  if (ec) abs = p;
  fs::path canon = fs::weakly_canonical(abs, ec);
  id.path = (ec ? abs.lexically_normal() : canon).string();
  return id;
}

namespace {
std::string named(const fs::path& p, const std::string& option) {
  return (option.empty() ? "" : option + " ") + "output '" + p.string() + "'";
}
}  // namespace

void OutputRule::add_input(const fs::path& file) {
  inputs_.push_back({file, file_identity(file), {}});
}

void OutputRule::add_inputs(const std::vector<fs::path>& files) {
  for (const auto& f : files) add_input(f);
}

void OutputRule::add_output(const fs::path& target, const std::string& option) {
  if (target == "-") {
    if (stdout_taken_) {
      throw IoError((option.empty() ? std::string("an output") : option) +
                    " '-': standard output is already taken by " +
                    (stdout_option_.empty() ? std::string("another output") : stdout_option_) +
                    "; send one of them to a file");
    }
    stdout_taken_ = true;
    stdout_option_ = option;
    return;
  }
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    throw IoError(named(target, option) + " is a directory; expected a file path");
  }
  const Identity id = file_identity(target);
  for (const Entry& in : inputs_) {
    if (in.id == id) {
      throw IoError(named(target, option) + " is the input file '" + in.given.string() +
                    "'; refusing to overwrite an input");
    }
  }
  for (const Entry& out : outputs_) {
    if (out.id == id) {
      throw IoError(named(target, option) + " is also " + named(out.given, out.option) +
                    " of this command; give each output its own file");
    }
  }
  // The output is renamed into place: over a symbolic link it would replace the link, not write
  // the file it points to, and over a device or FIFO (`-o /dev/null --force`, as root) it would
  // put a regular file where the device was.
  if (fs::is_symlink(target, ec)) {
    const fs::path to = fs::read_symlink(target, ec);
    throw IoError(named(target, option) + " is a symbolic link" +
                  (ec ? std::string() : " to '" + to.string() + "'") +
                  "; give the file it points to, or another path ('-' for standard output)");
  }
  if (fs::exists(target, ec) && !fs::is_regular_file(target, ec)) {
    throw IoError(named(target, option) +
                  " is not a regular file (a device, FIFO or socket); expected a file path");
  }
  if (!force_ && id.exists) {
    throw IoError(named(target, option) + " already exists; pass --force to overwrite it");
  }
  outputs_.push_back({target, id, option});
}

AtomicOutput::AtomicOutput(fs::path target) : target_(std::move(target)) {
  // PID + address make the name unique per process and object; the dot hides it in listings.
  // The extension stays last, so writers that derive sibling names from it (a CSV log's
  // labels sidecar) derive them from the temporary too.
  const auto name = "." + target_.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                    std::to_string(reinterpret_cast<std::uintptr_t>(this)) +
                    target_.extension().string();
  temp_ = target_.parent_path() / name;
  signal_slot_ = detail::register_temporary(temp_);
}

AtomicOutput::AtomicOutput(fs::path target, fs::path temp)
    : target_(std::move(target)), temp_(std::move(temp)) {
  signal_slot_ = detail::register_temporary(temp_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  detail::unregister_temporary(signal_slot_);
}

void AtomicOutput::commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) {
    throw IoError("cannot rename '" + temp_.string() + "' to '" + target_.string() +
                  "': " + ec.message());
  }
  committed_ = true;
  detail::unregister_temporary(std::exchange(signal_slot_, -1));
}

void write_text_file(const fs::path& file, const std::string& text, const fs::path& shown) {
  errno = 0;
  std::ofstream f(file, std::ios::binary | std::ios::trunc);
  f << text;
  f.flush();
  if (!f) {
    const int err = errno;  // the system's reason, when the stream left one
    throw IoError("cannot write '" + shown.string() + "'" +
                  (err != 0 ? " (" + std::generic_category().message(err) + ")" : std::string()));
  }
}

void write_text_file_atomic(const fs::path& target, const std::string& text) {
  AtomicOutput out(target);
  write_text_file(out.temp_path(), text, target);
  out.commit();
}

void check_output_directory(const fs::path& target, const std::string& option) {
  const fs::path dir = target.parent_path();
  std::error_code ec;
  if (target == "-" || dir.empty() || fs::is_directory(dir, ec)) return;
  throw IoError((option.empty() ? std::string() : option + " ") + "output '" + target.string() +
                "': " +
                (fs::exists(dir, ec) ? "'" + dir.string() + "' is not a directory"
                                     : "directory '" + dir.string() + "' does not exist"));
}

namespace {
/// `m` with every `from` replaced by `to`.
void replace_all(std::string& m, const std::string& from, const std::string& to) {
  for (std::size_t at = from.empty() ? std::string::npos : m.find(from); at != std::string::npos;
       at = m.find(from, at + to.size())) {
    m.replace(at, from.size(), to);
  }
}

/// `m` with every AtomicOutput temporary of `written` (".<stem>.tmp-PID-N<ext>" beside it)
/// replaced by `target`.
void replace_temporaries(std::string& m, const fs::path& written, const fs::path& target) {
  const std::string ext = written.extension().string();
  const std::string head =
      (written.parent_path() / ("." + written.stem().string() + ".tmp-")).string();
  const std::string to = target.string();
  for (std::size_t at = m.find(head); at != std::string::npos;) {
    std::size_t end = at + head.size();
    while (end < m.size() && ((m[end] >= '0' && m[end] <= '9') || m[end] == '-')) ++end;
    std::size_t next = at + 1;  // past what was replaced, so a replacement is never read again
    if (m.compare(end, ext.size(), ext) == 0) {
      m.replace(at, end + ext.size() - at, to);
      next = at + to.size();
    }
    at = m.find(head, next);
  }
}
}  // namespace

void rethrow_for_target(const Error& e, const fs::path& temp, const fs::path& target,
                        std::span<const std::pair<fs::path, fs::path>> also) {
  std::string m = e.what();
  const auto rename = [&m](const fs::path& written, const fs::path& to) {
    // A writer given `written` may write its own temporary beside it (a temporary of the
    // temporary); one given the target itself, beside that.
    replace_temporaries(m, written, to);
    replace_temporaries(m, to, to);
    replace_all(m, written.string(), to.string());
  };
  rename(temp, target);
  for (const auto& [written, to] : also) rename(written, to);
  if (dynamic_cast<const InputError*>(&e) != nullptr) throw InputError(m);
  if (dynamic_cast<const ConfigError*>(&e) != nullptr) throw ConfigError(m);
  if (dynamic_cast<const IoError*>(&e) != nullptr) throw IoError(m);
  throw Error(m);
}

OutputSet::OutputSet(std::filesystem::path dir) : dir_(std::move(dir)) {
  if (dir_.empty()) return;
  std::error_code ec;
  if (std::filesystem::exists(dir_, ec)) {
    if (!std::filesystem::is_directory(dir_, ec))
      throw IoError("output '" + dir_.string() + "' exists and is not a directory");
    return;
  }
  // Registered first: a signal just after the directory appears must remove it too.
  signal_slot_ = detail::register_temporary(dir_);
  std::filesystem::create_directories(dir_, ec);
  if (ec) {
    detail::unregister_temporary(std::exchange(signal_slot_, -1));
    throw IoError("cannot create directory '" + dir_.string() + "': " + ec.message());
  }
  created_dir_ = true;
}

OutputSet::~OutputSet() {
  outs_.clear();  // removes the temporaries that were not committed
  if (!committed_ && created_dir_) {
    std::error_code ec;
    std::filesystem::remove(dir_, ec);  // only if empty
  }
  detail::unregister_temporary(signal_slot_);
}

const std::filesystem::path& OutputSet::add(const std::filesystem::path& target) {
  outs_.push_back(std::make_unique<AtomicOutput>(target));
  optional_.push_back(false);
  return outs_.back()->temp_path();
}

void OutputSet::adopt_if_written(const std::filesystem::path& temp,
                                 const std::filesystem::path& target) {
  outs_.push_back(std::make_unique<AtomicOutput>(target, temp));
  optional_.push_back(true);
}

void OutputSet::remove_stale(const std::filesystem::path& target) { stale_.push_back(target); }

void OutputSet::commit() {
  const detail::SignalBlock whole;  // a signal cannot cut the renames short (interrupt.hpp)
  std::vector<bool> written(outs_.size());
  for (std::size_t i = 0; i < outs_.size(); ++i) {
    std::error_code ec;
    written[i] = std::filesystem::exists(outs_[i]->temp_path(), ec);
    if (!written[i] && !optional_[i])
      throw IoError("output '" + outs_[i]->target().string() + "' was not written");
  }
  const auto remove_file = [](const std::filesystem::path& p) {
    std::error_code ec;
    std::filesystem::remove(p, ec);
    if (ec) throw IoError("cannot remove the stale output '" + p.string() + "': " + ec.message());
  };
  // An optional output not written leaves no old file behind under its name.
  const auto commit_or_remove = [&](std::size_t i) {
    if (written[i]) {
      outs_[i]->commit();
    } else {
      remove_file(outs_[i]->target());
    }
  };
  // Each output with the files adopt_if_written() named right after it (a CSV log's labels
  // sidecar): those change first, as CsvWriter does. Should the log's rename then fail, the old
  // log meets labels meant for the new one (which validation at open usually refuses) or, when
  // the new log has none, has lost its old ones; never does a new log silently meet old labels.
  for (std::size_t i = 0; i < outs_.size();) {
    std::size_t end = i + 1;
    while (end < outs_.size() && optional_[end]) ++end;
    for (std::size_t k = i + 1; k < end; ++k) commit_or_remove(k);
    commit_or_remove(i);
    i = end;
  }
  committed_ = true;
  detail::unregister_temporary(std::exchange(signal_slot_, -1));
  for (const std::filesystem::path& p : stale_) remove_file(p);
}

}  // namespace dteach
