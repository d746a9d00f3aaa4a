// CSV back-end: the streaming writer (CsvWriter), which writes shortest round-trip doubles so
// that CSV -> HDF5 -> CSV is bit-exact, and publishes the log and its sidecar only on commit().
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "csv_text.hpp"
#include "dteach/core/atomic_file.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::csv;

namespace {

// Output is handed to the stream in chunks of about this size: one syscall per chunk, and memory
// stays bounded however long the log is.
constexpr size_t kWriteChunk = size_t{1} << 20;

void append_double(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";  // the sign and payload of a NaN carry no meaning here
    return;
  }
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);  // shortest round-trip
  out.append(buf.data(), res.ptr);
}

/// Refuses metadata that would not read back as written.
void check_writable_metadata(const Metadata& meta, const Where& where) {
  auto check_value = [&where](std::string_view key, std::string_view value) {
    if (value.find_first_of("\r\n") != std::string_view::npos) {
      throw InputError(context_message(where, "metadata '" + std::string(key) +
                                                  "' contains a line break; CSV metadata is one line"));
    }
    if (value != trim(value)) {
      throw InputError(context_message(where, "metadata '" + std::string(key) +
                                                  "' has leading or trailing spaces, which CSV "
                                                  "metadata cannot preserve"));
    }
  };
  check_value("robot", meta.robot);
  check_value("source", meta.source);
  if (!std::isfinite(meta.nominal_rate_hz) || meta.nominal_rate_hz < 0.0) {
    throw InputError(context_message(where, "metadata 'nominal_rate_hz' must be finite and >= 0"));
  }
  for (const auto& [key, value] : meta.extra) {
    if (!is_meta_key(key) || is_reserved_key(key)) {
      throw InputError(context_message(
          where, "metadata key " + quote_cell(key) +
                     " cannot be written to CSV; keys are letters, digits, '_', '-', '.' and not one "
                     "of " + join(kMetaKeys)));
    }
    check_value(key, value);
  }
}

/// Buffers text and hands it to the file in chunks; IoError on any failure.
class ChunkedFile {
 public:
  explicit ChunkedFile(const fs::path& path) : path_(path), f_(path, std::ios::binary | std::ios::trunc) {
    if (!f_) {
      throw IoError("cannot open '" + path.string() +
                    "' for writing: " + std::generic_category().message(errno));
    }
    buf_.reserve(kWriteChunk + 4096);
  }
  std::string& buf() noexcept { return buf_; }
  void maybe_flush() {
    if (buf_.size() >= kWriteChunk) flush();
  }
  void close() {
    flush();
    errno = 0;
    f_.close();
    if (!f_) fail();
  }

 private:
  void flush() {
    errno = 0;
    f_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    if (!f_) fail();
    buf_.clear();
  }
  /// The stream's failure with the system's reason when it left one (a full disk, a size limit).
  [[noreturn]] void fail() const {
    const int err = errno;
    throw IoError("cannot write '" + path_.string() + "'" +
                  (err != 0 ? " (" + std::generic_category().message(err) + ")" : std::string()));
  }
  fs::path path_;
  std::ofstream f_;
  std::string buf_;
};

void write_header(std::string& s, const Metadata& meta, const Layout& layout, bool plain) {
  auto meta_line = [&s](std::string_view key, std::string_view value) {
    s += "# ";
    s += key;
    s += ':';
    if (!value.empty()) {
      s += ' ';
      s += value;
    }
    s += '\n';
  };
  // A plain file (PlotJuggler, spreadsheets) has the header row alone.
  if (!plain) {
    std::string rate;
    append_double(rate, meta.nominal_rate_hz);
    meta_line("robot", meta.robot);
    meta_line("dof", std::to_string(layout.dof));
    meta_line("nominal_rate_hz", rate);
    meta_line("source", meta.source);
    // The file is written in the current schema whatever the log was read from.
    meta_line("schema_version", std::to_string(kSchemaVersion));
    for (const auto& [key, value] : meta.extra) meta_line(key, value);  // std::map: sorted
  }

  s += 't';
  for (Channel c : kAllChannels) {
    if (!layout.has_channel(c)) continue;
    for (int j = 1; j <= layout.dof; ++j) {
      s += ',';
      s += channel_name(c);
      s += std::to_string(j);
    }
  }
  if (layout.has_state) s += ",state";
  s += '\n';
}

/// Refuses a block whose channels do not match the layout (InputError naming the channel).
void check_block_shape(const SampleBlock& b, const Layout& layout, const Where& where) {
  const Index n = b.rows();
  for (Channel c : kAllChannels) {
    const auto& m = b[c];
    const bool present = layout.has_channel(c);
    if (present ? (m.rows() != n || m.cols() != layout.dof) : m.rows() != 0) {
      throw InputError(context_message(
          where, std::string(channel_name(c)) + " is " + std::to_string(m.rows()) + "x" +
                     std::to_string(m.cols()) + ", expected " + std::to_string(present ? n : 0) +
                     "x" + std::to_string(present ? layout.dof : 0) + " for this block"));
    }
  }
  if (b.state.size() != (layout.has_state ? n : 0)) {
    throw InputError(context_message(where, "state has " + std::to_string(b.state.size()) +
                                                " rows, expected " +
                                                std::to_string(layout.has_state ? n : 0)));
  }
}

void write_labels_file(const fs::path& path, std::span<const Label> labels) {
  ChunkedFile out(path);
  std::string& s = out.buf();
  s += join(kLabelColumns, ",");
  s += '\n';
  for (const Label& l : labels) {
    s += to_string(l.kind);
    s += ',';
    append_double(s, l.t_start);
    s += ',';
    append_double(s, l.t_end);
    s += ',';
    if (l.joint != 0) s += std::to_string(l.joint);
    s += '\n';
    out.maybe_flush();
  }
  out.close();
}

}  // namespace

struct CsvWriter::Impl {
  Impl(fs::path target, const Metadata& meta, const Layout& layout_, bool plain)
      : layout(layout_),
        where(where_of_target(target, meta)),
        validator(layout_, ReadOptions{.allow_nan = true}),
        main_out(std::move(target)) {
    validate_layout(layout, meta, where);
    check_writable_metadata(meta, where);
    file.emplace(main_out.temp_path());
    write_header(file->buf(), meta, layout, plain);
  }

  static Where where_of_target(const fs::path& target, const Metadata& meta) {
    Where w;
    w.file = target.string();
    w.log = meta.name;
    return w;
  }

  void append(const SampleBlock& d) {
    if (!file) throw ConfigError("CsvWriter::append after commit()");
    check_block_shape(d, layout, where);
    validator.check(d, where, rows);
    if (rows == 0 && d.rows() > 0) t_first = d.t[0];
    std::string& s = file->buf();
    for (Index i = 0; i < d.rows(); ++i) {
      append_double(s, d.t[i]);
      for (Channel c : kAllChannels) {
        if (!layout.has_channel(c)) continue;
        const double* row = d[c].data() + i * layout.dof;
        for (int j = 0; j < layout.dof; ++j) {
          s += ',';
          append_double(s, row[j]);
        }
      }
      if (layout.has_state) {
        s += ',';
        s += to_string(static_cast<BehaviorState>(d.state[i]));
      }
      s += '\n';
      file->maybe_flush();
    }
    rows += d.rows();
  }

  void commit(std::span<const Label> labels) {
    if (!file) throw ConfigError("CsvWriter::commit called twice");
    if (rows == 0) throw InputError(context_message(where, "log has no samples"));
    validate_labels(labels, t_first, validator.last_t(), layout.dof, where);
    file->close();
    file.reset();

    const fs::path sidecar = csv_labels_path(main_out.target());
    std::optional<AtomicOutput> labels_out;
    if (!labels.empty()) {
      labels_out.emplace(sidecar);
      write_labels_file(labels_out->temp_path(), labels);
    }
    // Both files are complete before either is renamed. The sidecar changes first: should the
    // log's rename then fail, the old log meets labels meant for the new one, which validation
    // at open usually refuses, rather than the new log silently meeting the old labels. A log
    // without labels must not pick up a stale sidecar left by an earlier write, so that one is
    // removed.
    if (labels_out) {
      labels_out->commit();
    } else {
      std::error_code ec;
      fs::remove(sidecar, ec);  // false without error when there is none
      if (ec) {
        throw IoError("cannot remove the stale labels sidecar '" + sidecar.string() +
                      "': " + ec.message());
      }
    }
    main_out.commit();
  }

  Layout layout;
  Where where;
  SampleValidator validator;
  AtomicOutput main_out;
  std::optional<ChunkedFile> file;  // the temporary; reset once closed
  Index rows = 0;
  double t_first = 0.0;
};

CsvWriter::CsvWriter(fs::path target, const Metadata& meta, const Layout& layout,
                     CsvWriteOptions options)
    : impl_(std::make_unique<Impl>(std::move(target), meta, layout, options.plain)) {}
CsvWriter::~CsvWriter() = default;
void CsvWriter::append(const SampleBlock& block) { impl_->append(block); }
void CsvWriter::commit(std::span<const Label> labels) { impl_->commit(labels); }

void write_csv(const fs::path& target, const JointLog& log) {
  Where where;
  where.file = target.string();
  where.log = log.meta.name;
  validate(log, ReadOptions{.allow_nan = true}, where);
  check_writable_metadata(log.meta, where);
  CsvWriter writer(target, log.meta, log.layout);
  writer.append(log.samples);
  writer.commit(log.labels);
}

}  // namespace dteach::log
