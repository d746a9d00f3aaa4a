// Format-independent entry points: format detection, dataset listing, whole-log loading.
#include <algorithm>
#include <fstream>
#include <map>
#include <utility>

#include "dteach/core/atomic_file.hpp"
#include "dteach/log/io.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;

namespace {
bool is_labels_sidecar(const fs::path& p) {
  const std::string name = p.filename().string();
  const std::string suffix = ".labels.csv";
  return name.size() > suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}
// AtomicOutput's temporaries (".run.tmp-PID-N.csv"): another run's output in the making.
bool is_temporary(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.starts_with('.') && name.find(".tmp-") != std::string::npos;
}
// "session_bag/" -> "session_bag": the bag's name, and its sidecar beside it, need the last part.
fs::path without_trailing_separator(const fs::path& p) {
  return (!p.has_filename() && p.has_parent_path()) ? p.parent_path() : p;
}
}  // namespace

bool detail::has_hdf5_signature(const fs::path& file) {
  static constexpr unsigned char kSig[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::ifstream f(file, std::ios::binary);
  unsigned char buf[8] = {};
  f.read(reinterpret_cast<char*>(buf), 8);
  return f.gcount() == 8 && std::equal(buf, buf + 8, kSig);
}

Format detect_format(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError("file '" + file.string() + "': does not exist");
  if (detail::is_bag_directory(file)) return Format::rosbag;
  if (fs::is_directory(file, ec)) {
    throw InputError("directory '" + file.string() +
                     "': not a rosbag2 bag (it has no metadata.yaml); give the log files in it");
  }
  if (!fs::is_regular_file(file, ec))
    throw InputError("file '" + file.string() + "': not a regular file");
  const std::string e = lower_extension(file);
  if (e == ".h5" || e == ".hdf5") return Format::hdf5;
  if (e == ".csv" || detail::is_gzip_csv_name(file)) return Format::csv;
  if (detail::is_bag_file_name(file)) return Format::rosbag;
  if (detail::has_hdf5_signature(file)) return Format::hdf5;
  throw InputError("file '" + file.string() +
                   "': unknown format; expected an HDF5 file (.h5, .hdf5), a CSV log (.csv, "
                   ".csv.gz) or a ROS 2 bag (a rosbag2 directory, .mcap, .db3)");
}

std::vector<fs::path> list_log_files(std::span<const fs::path> paths) {
  std::vector<fs::path> out;
  std::vector<std::size_t> from;  // out[k] came from paths[from[k]]
  for (std::size_t g = 0; g < paths.size(); from.resize(out.size(), g), ++g) {
    const fs::path& given = paths[g];
    const fs::path p = without_trailing_separator(given);
    std::error_code ec;
    if (detail::is_bag_directory(p)) {
      out.push_back(p);
    } else if (fs::is_directory(p, ec)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(p)) {
        if (detail::is_bag_directory(entry.path())) {
          files.push_back(entry.path());
          continue;
        }
        if (!entry.is_regular_file()) continue;
        const std::string e = lower_extension(entry.path());
        const bool csv = e == ".csv" || detail::is_gzip_csv_name(entry.path());
        if ((e == ".h5" || e == ".hdf5" || e == ".mcap" || csv) && !is_labels_sidecar(entry.path()) &&
            !is_temporary(entry.path())) {
          files.push_back(entry.path());
        }
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) {
        throw InputError("directory '" + p.string() +
                         "': contains no .h5, .hdf5, .csv, .csv.gz or .mcap logs and no rosbag2 bags");
      }
      out.insert(out.end(), files.begin(), files.end());
    } else {
      out.push_back(p);
    }
  }
  // A file given twice (or given and in a directory given, or through a link) would have its logs
  // read, scored or tuned on twice, each counted as another log.
  // A bag directory counts with its storage files (a bag and its .mcap are the same data).
  const auto as_given = [&](std::size_t k) {
    const fs::path& g = paths[from[k]];
    return "'" + out[k].string() + "'" +
           (g == out[k] ? std::string() : " (in directory '" + g.string() + "')");
  };
  // Compared as outputs are (device and inode, else the canonical path): spellings, symbolic
  // and hard links alike.
  std::map<OutputRule::Identity, std::size_t> seen;
  for (std::size_t k = 0; k < out.size(); ++k) {
    std::vector<fs::path> files{out[k]};
    for (const fs::path& f : detail::bag_files_read(out[k])) {
      if (f.filename() != "metadata.yaml") files.push_back(f);
    }
    for (const fs::path& f : files) {
      const std::size_t first = seen.emplace(file_identity(f), k).first->second;
      if (first != k) {
        throw InputError("file " + as_given(k) + " is also given as " + as_given(first) +
                         ": its logs would count twice; give each file or directory once");
      }
    }
  }
  return out;
}

std::vector<LogRef> list_logs(std::span<const fs::path> paths) {
  std::vector<LogRef> out;
  for (const fs::path& f : list_log_files(paths)) {
    const Format fmt = detect_format(f);
    if (fmt == Format::csv) {
      out.push_back({f, detail::csv_log_name(f), Format::csv});
    } else if (fmt == Format::rosbag) {
      out.push_back({f, detail::bag_log_name(f), Format::rosbag});
    } else {
      for (auto& name : detail::list_hdf5_logs(f)) out.push_back({f, std::move(name), Format::hdf5});
    }
  }
  return out;
}

std::vector<fs::path> files_read(std::span<const LogRef> refs) {
  std::vector<fs::path> out;
  for (const LogRef& r : refs) {
    if (std::find(out.begin(), out.end(), r.file) == out.end()) out.push_back(r.file);
    for (const fs::path& f : detail::bag_files_read(r.file)) {
      if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    }
    const fs::path side = labels_sidecar_path(r.file);
    if (std::find(out.begin(), out.end(), side) == out.end()) out.push_back(side);
  }
  return out;
}

std::vector<fs::path> input_files(std::span<const fs::path> paths) {
  // Without opening a log: a corrupt file is the reader's to report (or score --keep-going's to
  // skip), not a reason to fail while collecting the files an output must not replace.
  std::vector<fs::path> out(paths.begin(), paths.end());
  for (const fs::path& f : list_log_files(paths)) {
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    for (const fs::path& b : detail::bag_files_read(f)) out.push_back(b);
    try {
      (void)detect_format(f);
    } catch (const InputError&) {
      continue;  // unreadable or of no known format: still an input, with no sidecar
    }
    out.push_back(labels_sidecar_path(f));
  }
  return out;
}

namespace {
/// rethrow_for_target for a CSV log written to `temp`, its labels sidecar beside it too.
[[noreturn]] void rethrow_csv_for_target(const Error& e, const fs::path& temp,
                                         const fs::path& target) {
  const std::pair<fs::path, fs::path> sidecar{csv_labels_path(temp), csv_labels_path(target)};
  rethrow_for_target(e, temp, target, std::span(&sidecar, 1));
}

/// A temporary of `outs` for the CSV log `target`, with the labels sidecar its writer derives
/// from it already in the set: a signal or an error while writing removes it too, and an old
/// sidecar of `target` goes at commit when the new log has none (it would give the log labels it
/// does not have).
fs::path add_csv(OutputSet& outs, const fs::path& target) {
  const fs::path temp = outs.add(target);
  outs.adopt_if_written(csv_labels_path(temp), csv_labels_path(target));
  return temp;
}
}  // namespace

void stage_csv(OutputSet& outs, const fs::path& target, const JointLog& log) {
  const fs::path temp = add_csv(outs, target);
  try {
    write_csv(temp, log);
  } catch (const Error& e) {
    rethrow_csv_for_target(e, temp, target);
  }
}

void stage_csv(OutputSet& outs, const fs::path& target, LogReader& reader, Index block_rows,
               CsvWriteOptions options) {
  const fs::path temp = add_csv(outs, target);
  try {
    const LogHeader& h = reader.header();
    CsvWriter writer(temp, h.meta, h.layout, options);
    SampleBlock block;
    while (reader.next(block, block_rows)) writer.append(block);
    writer.commit(h.labels);
  } catch (const Error& e) {
    rethrow_csv_for_target(e, temp, target);
  }
}

std::unique_ptr<LogReader> open_log(const LogRef& ref, const ReadOptions& options) {
  switch (ref.format) {
    case Format::hdf5: return detail::open_hdf5_log(ref, options);
    case Format::csv: return detail::open_csv_log(ref, options);
    case Format::rosbag: return detail::open_bag_log(ref, options);
  }
  return detail::open_csv_log(ref, options);
}

namespace {
class MemoryLogReader final : public LogReader {
 public:
  MemoryLogReader(const JointLog& log, const ReadOptions& options, const fs::path& file)
      : log_(log) {
    Where w;
    w.file = file.string();
    w.log = log.meta.name;
    validate(log, options, w);
    header_.ref.file = file;
    header_.ref.log = log.meta.name;
    header_.meta = log.meta;
    header_.layout = log.layout;
    header_.samples = log.size();
    header_.t_first = log.t()[0];
    header_.t_last = log.t()[log.size() - 1];
    header_.labels = log.labels;
    for (Channel c : kAllChannels) {
      if (!log.layout.has_channel(c)) continue;
      non_finite_ += (log.samples[c].array().isFinite() == false).count();
    }
  }
  const LogHeader& header() const noexcept override { return header_; }
  bool next(SampleBlock& block, Index max_rows) override {
    const Index n = std::min(std::max<Index>(max_rows, 1), log_.size() - pos_);
    block.resize(log_.layout, n);
    block.first = pos_;
    if (n == 0) return false;
    block.t = log_.samples.t.segment(pos_, n);
    for (Channel c : kAllChannels) {
      if (log_.layout.has_channel(c)) block[c] = log_.samples[c].middleRows(pos_, n);
    }
    if (log_.layout.has_state) block.state = log_.samples.state.segment(pos_, n);
    pos_ += n;
    return true;
  }
  long long non_finite_count() const noexcept override { return non_finite_; }

 private:
  const JointLog& log_;
  LogHeader header_;
  Index pos_ = 0;
  long long non_finite_ = 0;
};
}  // namespace

std::unique_ptr<LogReader> open_memory_log(const JointLog& log, const ReadOptions& options,
                                           const fs::path& file) {
  return std::make_unique<MemoryLogReader>(log, options, file);
}

JointLog read_log(const LogRef& ref, const ReadOptions& options) {
  auto reader = open_log(ref, options);
  const LogHeader& h = reader->header();
  JointLog log;
  log.meta = h.meta;
  log.layout = h.layout;
  log.labels = h.labels;
  // One block holding the whole log: readers validate as they go.
  const Index n = std::max<Index>(h.samples, 1);
  if (!reader->next(log.samples, n)) log.samples.resize(h.layout, 0);
  SampleBlock rest;
  if (reader->next(rest, 1)) {
    throw InputError(
        context_message(detail::where_of(ref), "more samples than the header announced"));
  }
  log.samples.first = 0;
  return log;
}

std::vector<JointLog> read_logs(std::span<const fs::path> paths, const ReadOptions& options) {
  std::vector<JointLog> out;
  for (const auto& ref : list_logs(paths)) out.push_back(read_log(ref, options));
  return out;
}

}  // namespace dteach::log
