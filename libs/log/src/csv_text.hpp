#pragma once
/// Private to the CSV back-end (docs/formats.md): the text layer its reader and writer share.
/// Bytes (gunzipped on the fly), lines, cells and numbers, the one-line quoting of file text in
/// messages, and the names of columns and metadata keys. The per-cell functions are inline: the
/// reader calls them for every cell of every row.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "dteach/log/io.hpp"

namespace dteach::log::detail::csv {

/// Columns of a labels sidecar, in the order the writer writes them.
inline constexpr std::array<std::string_view, 4> kLabelColumns = {"kind", "t_start", "t_end",
                                                                  "joint"};
/// Metadata keys format v1 defines; any other `# key: value` is extra metadata.
inline constexpr std::array<std::string_view, 5> kMetaKeys = {"robot", "dof", "nominal_rate_hz",
                                                              "source", "schema_version"};

// ---------------------------------------------------------------- text helpers

inline bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

inline std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Cell text for an error message, shortened and with control bytes replaced, so a garbage cell
/// cannot break the one-line message.
[[nodiscard]] std::string quote_cell(std::string_view s);

[[nodiscard]] std::string join(std::span<const std::string_view> names,
                               std::string_view sep = ", ");
/// The behaviour state names, for messages: "locked, force_free, ...".
[[nodiscard]] std::string state_names();
/// The label kind names, for messages.
[[nodiscard]] std::string kind_names();

/// The bytes of a file in order, gunzipped on the fly when the file is gzip: zlib's gzread passes
/// other files through unchanged, so one path reads .csv and .csv.gz, neither unpacked to disk.
class ByteSource {
 public:
  ByteSource(const std::filesystem::path& file, const Where& where);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  /// Reads up to `n` bytes into `dst`; 0 at the end of the file. `row` is the line being read,
  /// for messages.
  size_t read(char* dst, size_t n, long long row);

 private:
  gzFile gz_ = nullptr;
  Where where_;
  std::string path_;  // as zlib names it in its messages
};

/// Splits a ByteSource into lines (LF or CRLF), skipping a leading UTF-8 BOM, counting 1-based
/// lines. Holds one read chunk plus at most one line, so memory does not grow with the file.
class LineReader {
 public:
  /// Longest line taken [bytes, without its line break]: a 16-joint row of every channel in
  /// shortest round-trip form is under 2 KiB; a longer "line" is not a CSV log.
  static constexpr size_t kMaxLineBytes = size_t{1} << 20;

  LineReader(ByteSource& src, const Where& where);

  /// The next line, without its line break; valid until the next call.
  bool next(std::string_view& line) {
    for (;;) {
      const char* base = buf_.get();
      const auto* nl = static_cast<const char*>(std::memchr(base + begin_, '\n', end_ - begin_));
      if (nl != nullptr || eof_) {
        const size_t stop = nl != nullptr ? static_cast<size_t>(nl - base) : end_;
        if (nl == nullptr && begin_ == end_) return false;
        line = std::string_view(base + begin_, stop - begin_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        // A line found whole in a buffer that holds more than the limit (a refill stops only at
        // a line already past it).
        if (line.size() > kMaxLineBytes) refuse_long_line(number_ + 1);
        terminated_ = nl != nullptr;
        begin_ = nl != nullptr ? stop + 1 : end_;
        ++number_;
        return true;
      }
      refill();
    }
  }
  /// Line number of the line last returned by next().
  [[nodiscard]] long long number() const noexcept { return number_; }
  /// Whether the line last returned ended with a line break (false: the file ends inside it).
  [[nodiscard]] bool terminated() const noexcept { return terminated_; }
  /// Bytes the file holds after decompression, so far.
  [[nodiscard]] std::uintmax_t bytes_read() const noexcept { return bytes_; }

 private:
  void refill();
  [[noreturn]] void refuse_long_line(long long row) const;

  ByteSource& src_;
  Where where_;
  std::unique_ptr<char[]> buf_;  // [begin_, end_) not yet returned
  size_t begin_ = 0;
  size_t end_ = 0;
  bool eof_ = false;
  bool terminated_ = true;
  long long number_ = 0;
  std::uintmax_t bytes_ = 0;
};

[[nodiscard]] Where at_row(const Where& base, long long row, std::string_view column = {});

/// Data rows cannot be comments: row numbers in messages are file lines, so rows are contiguous.
void refuse_comment_row(std::string_view trimmed, long long row, const Where& where);

/// Next non-blank line after the header. Blank lines are accepted only at the end of the file
/// (editors and spreadsheets leave them); a gap between rows would make data row i no longer
/// line first+i, which the row numbers of SampleValidator's errors rely on.
bool next_body_line(LineReader& cur, std::string_view& line, const Where& where);

inline size_t count_cells(std::string_view line) noexcept {
  return static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

/// Cuts the next comma-separated cell off `rest` (trimmed).
inline std::string_view next_cell(std::string_view& rest) noexcept {
  const size_t comma = rest.find(',');
  const std::string_view cell = rest.substr(0, comma);
  rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  return trim(cell);
}

enum class NumberStatus { ok, invalid, out_of_range };

inline NumberStatus parse_double(std::string_view cell, double& out) noexcept {
  // from_chars refuses a leading '+', which some spreadsheets write for positive numbers.
  if (cell.size() > 1 && cell.front() == '+' && cell[1] != '+' && cell[1] != '-') {
    cell.remove_prefix(1);
  }
  if (cell.empty()) return NumberStatus::invalid;
  const char* end = cell.data() + cell.size();
  const auto res = std::from_chars(cell.data(), end, out, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
  if (res.ec != std::errc() || res.ptr != end) return NumberStatus::invalid;
  return NumberStatus::ok;
}

template <class Int>
bool parse_int(std::string_view text, Int& out) noexcept {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto res = std::from_chars(text.data(), end, out);
  return res.ec == std::errc() && res.ptr == end;
}

[[nodiscard]] std::string number_error(NumberStatus status, std::string_view cell);

// ---------------------------------------------------------------- metadata keys

/// A metadata key as `# key: value` lines spell it: letters, digits, '_', '-', '.'.
[[nodiscard]] bool is_meta_key(std::string_view key) noexcept;
/// One of the keys format v1 defines (robot, dof, nominal_rate_hz, source, schema_version).
[[nodiscard]] bool is_reserved_key(std::string_view key) noexcept;

}  // namespace dteach::log::detail::csv
