// CSV back-end: the text layer of csv_text.hpp (bytes, lines, messages) and the file names of
// CSV logs and their labels sidecars.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>

#include "csv_text.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;

namespace detail::csv {

namespace {

constexpr std::string_view kBom = "\xEF\xBB\xBF";
// Reading holds one chunk of this size plus at most one line: the bound on a reader's text
// buffer whatever the file size. Lines beyond LineReader::kMaxLineBytes are refused.
constexpr size_t kReadChunk = size_t{1} << 20;
constexpr size_t kMaxLineBytes = LineReader::kMaxLineBytes;
constexpr size_t kBufferBytes = kReadChunk + kMaxLineBytes;
constexpr unsigned kGzBufferBytes = 256u << 10;

}  // namespace

std::string quote_cell(std::string_view s) {
  constexpr size_t kMax = 40;
  const bool cut = s.size() > kMax;
  std::string out = "'";
  for (char c : s.substr(0, kMax)) {
    out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  }
  out += cut ? "...'" : "'";
  return out;
}

std::string join(std::span<const std::string_view> names, std::string_view sep) {
  std::string out;
  for (auto n : names) {
    if (!out.empty()) out += sep;
    out += n;
  }
  return out;
}

std::string state_names() {
  std::string out;
  for (int i = 0; i < kBehaviorStateCount; ++i) {
    if (i > 0) out += ", ";
    out += to_string(static_cast<BehaviorState>(i));
  }
  return out;
}

std::string kind_names() {
  std::string out;
  for (int i = 0; i < kLabelKindCount; ++i) {
    if (i > 0) out += ", ";
    out += to_string(static_cast<LabelKind>(i));
  }
  return out;
}

ByteSource::ByteSource(const fs::path& file, const Where& where)
    : where_(where), path_(file.string()) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError(context_message(where, "file does not exist"));
  if (!fs::is_regular_file(file, ec)) throw InputError(context_message(where, "not a regular file"));
  errno = 0;
  gz_ = gzopen(file.c_str(), "rb");
  if (gz_ == nullptr) {
    throw IoError(context_message(
        where, "cannot open for reading: " + std::generic_category().message(errno)));
  }
  gzbuffer(gz_, kGzBufferBytes);  // before the first read, or it has no effect
}

ByteSource::~ByteSource() { gzclose(gz_); }

size_t ByteSource::read(char* dst, size_t n, long long row) {
  const int got = gzread(gz_, dst, static_cast<unsigned>(n));
  int code = Z_OK;
  const char* msg = gzerror(gz_, &code);
  // gzread returns what it has when the input ends inside a gzip stream and flags Z_BUF_ERROR:
  // a truncated .gz must not read as a shorter log.
  if (got == 0 && code == Z_BUF_ERROR) {
    // Everything before the cut has been handed out, so the line in progress is where it is.
    Where w = where_;
    w.row = row;
    throw InputError(context_message(
        w, "gzip data is truncated (the file ends inside the compressed stream); expected a "
           "complete .gz file"));
  }
  if (got < 0) {
    if (code == Z_ERRNO) {
      throw IoError(context_message(where_, "cannot read: " + std::generic_category().message(errno)));
    }
    // No row: zlib checks a chunk of up to 1 MiB at a time (the CRC only at the end), so the
    // line being read says little about where the damage is.
    std::string why = msg;
    const std::string prefix = path_ + ": ";
    if (why.starts_with(prefix)) why.erase(0, prefix.size());
    throw InputError(context_message(where_, "gzip data is corrupt (zlib: " + why +
                                                 "); expected a complete .gz file"));
  }
  return static_cast<size_t>(got);
}

LineReader::LineReader(ByteSource& src, const Where& where)
    : src_(src), where_(where), buf_(std::make_unique_for_overwrite<char[]>(kBufferBytes)) {
  refill();
  if (std::string_view(buf_.get(), end_).substr(0, kBom.size()) == kBom) begin_ = kBom.size();
}

void LineReader::refuse_long_line(long long row) const {
  Where w = where_;
  w.row = row;
  throw InputError(context_message(w, "line is longer than " + std::to_string(kMaxLineBytes >> 20) +
                                          " MiB; expected CSV rows of at most that length"));
}

void LineReader::refill() {
  const size_t pending = end_ - begin_;
  // A line of the limit's length may still have its '\r' here (CRLF): next() checks it exactly.
  if (pending > kMaxLineBytes + 1) refuse_long_line(number_ + 1);
  std::memmove(buf_.get(), buf_.get() + begin_, pending);
  begin_ = 0;
  end_ = pending;
  const size_t got = src_.read(buf_.get() + end_, kBufferBytes - end_, number_ + 1);
  eof_ = got == 0;
  end_ += got;
  bytes_ += got;
}

Where at_row(const Where& base, long long row, std::string_view column) {
  Where w = base;
  w.row = row;
  w.column = std::string(column);
  return w;
}

void refuse_comment_row(std::string_view trimmed, long long row, const Where& where) {
  if (!trimmed.empty() && trimmed.front() == '#') {
    throw InputError(context_message(
        at_row(where, row),
        "'#' line after the header; comments and metadata are allowed only before the header"));
  }
}

bool next_body_line(LineReader& cur, std::string_view& line, const Where& where) {
  long long blank = -1;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) {
      if (blank < 0) blank = cur.number();
      continue;
    }
    if (blank >= 0) {
      throw InputError(context_message(
          at_row(where, blank), "blank line between data rows; blank lines are allowed only before "
                                "the header and at the end of the file"));
    }
    refuse_comment_row(t, cur.number(), where);
    return true;
  }
  return false;
}

std::string number_error(NumberStatus status, std::string_view cell) {
  if (status == NumberStatus::out_of_range) {
    return "value " + quote_cell(cell) + " is outside the range of a double";
  }
  return quote_cell(cell) + " is not a number; expected a decimal number such as 0.25, -1e-3, nan or inf";
}

bool is_meta_key(std::string_view key) noexcept {
  if (key.empty()) return false;
  return std::all_of(key.begin(), key.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

bool is_reserved_key(std::string_view key) noexcept {
  return std::find(kMetaKeys.begin(), kMetaKeys.end(), key) != kMetaKeys.end();
}

}  // namespace detail::csv

bool detail::is_gzip_csv_name(const fs::path& file) {
  const std::string name = file.filename().string();
  constexpr std::string_view kSuffix = ".csv.gz";
  if (name.size() <= kSuffix.size()) return false;
  std::string tail = name.substr(name.size() - kSuffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return tail == kSuffix;
}

std::string detail::csv_log_name(const fs::path& file) {
  // "run7.csv.gz" -> "run7": the log keeps its name when its file is compressed.
  return is_gzip_csv_name(file) ? file.stem().stem().string() : file.stem().string();
}

fs::path csv_labels_path(const fs::path& csv) {
  return csv.parent_path() / (detail::csv_log_name(csv) + ".labels.csv");
}

fs::path labels_sidecar_path(const fs::path& file) {
  const std::string e = lower_extension(file);
  if (e == ".h5" || e == ".hdf5") return file.parent_path() / (file.stem().string() + ".labels.csv");
  return csv_labels_path(file);
}

}  // namespace dteach::log
