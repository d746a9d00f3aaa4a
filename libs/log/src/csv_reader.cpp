// CSV back-end: the streaming reader (CsvReader) of one log; its metadata and header row are
// read by csv_header.cpp, its `<stem>.labels.csv` sidecar by csv_labels.cpp. A scan at open
// finds the extent; next() then parses and validates one block at a time, so the reader never
// holds a whole log.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "csv_header.hpp"
#include "csv_text.hpp"
#include "dteach/log/columns.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::csv;

namespace {

// ---------------------------------------------------------------- reader

/// Parses data rows into a SampleBlock: one (base, stride) per column, bound to the block's
/// storage, so the per-cell work is a parse and a store.
class RowParser {
 public:
  RowParser(const std::vector<Column>& cols, const Layout& layout, const Where& where,
            const ColumnMap* map)
      : cols_(cols), layout_(layout), where_(where), sinks_(cols.size()), map_(map) {
    if (map_) time_.emplace(map_->time_unit, map_->time_origin);
    for (size_t k = 0; k < cols_.size(); ++k) {
      if (cols_[k].kind == Column::Kind::t) t_index_ = k;
    }
  }

  /// A mapped log's time origin, from its first data row (before any row is parsed).
  void start_time(std::string_view first_line, long long row) {
    if (!time_) return;
    std::string_view rest = first_line;
    std::string_view cell;
    for (size_t k = 0; k <= t_index_; ++k) cell = next_cell(rest);
    if (!time_->start(cell)) {
      double v = 0.0;
      const NumberStatus status = parse_double(cell, v);
      throw InputError(context_message(at_row(where_, row, cols_[t_index_].name),
                                       status != NumberStatus::ok ? number_error(status, cell)
                                                                  : "is not a finite time"));
    }
  }

  /// The origin subtracted from a mapped log's times, as text; empty when none.
  [[nodiscard]] std::string time_origin() const { return time_ ? time_->origin_text() : std::string(); }

  /// Points the columns at `block`'s storage; again after every resize.
  void bind(SampleBlock& block) {
    for (size_t k = 0; k < cols_.size(); ++k) {
      const Column& c = cols_[k];
      if (c.kind == Column::Kind::t) {
        sinks_[k] = {block.t.data(), 1};
      } else if (c.kind == Column::Kind::channel) {
        sinks_[k] = {block[c.channel].data() + c.joint, layout_.dof};
      }
    }
    state_ = block.state.data();
  }

  /// Parses file line `row` into block row `r`. `terminated`: the line ended with a line break.
  void parse(std::string_view line, long long row, bool terminated, Index r) const {
    const size_t n = count_cells(line);
    if (n != cols_.size()) {
      throw InputError(context_message(
          at_row(where_, row),
          "row has " + std::to_string(n) + " cells, expected " + std::to_string(cols_.size()) +
              " (one per header column)" +
              (terminated ? "" : "; the file ends inside this row (truncated?)")));
    }
    std::string_view rest = line;
    for (size_t k = 0; k < n; ++k) {
      const std::string_view cell = next_cell(rest);
      const Column& col = cols_[k];
      if (col.kind == Column::Kind::ignored) continue;
      if (col.kind == Column::Kind::state && map_ && !map_->state_values.empty()) {
        const auto it = map_->state_values.find(cell);
        if (it == map_->state_values.end()) {
          std::string known;
          for (const auto& [text, st] : map_->state_values) known += (known.empty() ? "" : ", ") + text;
          throw InputError(context_message(
              at_row(where_, row, col.name),
              "state value " + quote_cell(cell) + " is not in the column map '" + map_->name +
                  "' (it maps " + known + ")"));
        }
        state_[r] = static_cast<int>(it->second);
        continue;
      }
      if (col.kind == Column::Kind::t && time_) {
        double v = 0.0;
        const auto status = parse_double(cell, v);
        if (status != NumberStatus::ok || !time_->convert(cell, v)) {
          throw InputError(context_message(
              at_row(where_, row, col.name),
              status != NumberStatus::ok ? number_error(status, cell)
                                         : "time " + quote_cell(cell) + " is out of range"));
        }
        sinks_[k].base[r * sinks_[k].stride] = v;
        continue;
      }
      if (col.kind == Column::Kind::state) {
        const auto s = parse_behavior_state(cell);
        if (!s) {
          throw InputError(context_message(
              at_row(where_, row, "state"),
              "unknown behaviour state " + quote_cell(cell) + "; expected one of " + state_names() +
                  " or a code 0.." + std::to_string(kBehaviorStateCount - 1)));
        }
        state_[r] = static_cast<int>(*s);
        continue;
      }
      double v = 0.0;
      const auto status = parse_double(cell, v);
      if (status != NumberStatus::ok) {
        throw InputError(
            context_message(at_row(where_, row, cols_[k].name), number_error(status, cell)));
      }
      sinks_[k].base[r * sinks_[k].stride] = col.scale == 1.0 ? v : col.scale * v;
    }
  }

 private:
  struct Sink {
    double* base = nullptr;
    Index stride = 1;
  };
  const std::vector<Column>& cols_;
  Layout layout_;
  Where where_;
  std::vector<Sink> sinks_;
  int* state_ = nullptr;
  const ColumnMap* map_ = nullptr;
  std::optional<TimeConverter> time_;
  size_t t_index_ = 0;
};

/// The first `rows` rows of `block`, for checking the rows before a bad one.
SampleBlock head_rows(const SampleBlock& block, const Layout& layout, Index rows) {
  SampleBlock out;
  out.first = block.first;
  out.t = block.t.head(rows);
  for (Channel c : kAllChannels) {
    if (layout.has_channel(c)) out[c] = block[c].topRows(rows);
  }
  if (layout.has_state) out.state = block.state.head(rows);
  return out;
}

/// Streams a CSV log: open() reads the metadata and header, then scans the file once for its
/// extent (the first and last data rows, parsed and checked, give the sample count and the time
/// range the labels are checked against); next() parses and validates one block at a time. The
/// text buffer and one block are all it holds, whatever the file size.
///
/// Errors are reported for the first bad row in file order whatever the block size: a parse
/// error inside a block is raised only after the rows before it passed validation. The first and
/// last rows are checked at open, so an error in the last row is reported before errors in the
/// rows between.
class CsvReader final : public LogReader {
 public:
  CsvReader(const LogRef& ref, const ReadOptions& options)
      : where_(detail::where_of(ref)), source_(ref.file, where_), lines_(source_, where_) {
    header_.ref = ref;
    Metadata& meta = header_.meta;
    meta.name = detail::csv_log_name(ref.file);
    MetadataParser metadata(meta, where_);

    std::string_view line;
    bool have_header = false;
    while (lines_.next(line)) {
      const std::string_view t = trim(line);
      if (t.empty()) continue;
      if (t.front() == '#') {
        metadata.line(t, lines_.number());
        continue;
      }
      have_header = true;
      break;
    }
    if (!have_header) {
      throw InputError(context_message(
          where_, std::string(lines_.bytes_read() == 0 ? "file is empty" : "file has no header row") +
                      "; expected a header row with " + std::string(kExpectedColumns)));
    }
    header_row_ = lines_.number();
    Layout& layout = header_.layout;
    const ColumnMap* map = options.columns.get();
    if (map) {
      cols_ = parse_mapped_header(line, at_row(where_, header_row_), layout, *map);
      meta.extra.insert_or_assign(kColumnMapKey, map->to_yaml());
      if (meta.robot.empty()) meta.robot = map->robot;
    } else {
      cols_ = parse_header(line, at_row(where_, header_row_), layout);
    }
    validate_layout(layout, meta, at_row(where_, header_row_));
    // Same as the HDF5 reader: a log's metadata always states its dof, from the columns when
    // the file has no `# dof:` line, so conversions do not change the metadata.
    meta.dof = layout.dof;
    parser_.emplace(cols_, layout, where_, map);
    validator_.emplace(layout, options);

    scan_extent(ref, options);
    if (const std::string origin = parser_->time_origin(); !origin.empty()) {
      meta.extra.insert_or_assign(kTimeOriginKey, origin);
    }
    const fs::path sidecar = csv_labels_path(ref.file);
    std::error_code ec;
    if (fs::exists(sidecar, ec)) header_.labels = detail::read_labels_sidecar(sidecar, ref, header_);
  }

  [[nodiscard]] const LogHeader& header() const noexcept override { return header_; }

  bool next(SampleBlock& block, Index max_rows) override {
    if (max_rows < 1) {
      throw ConfigError("LogReader::next: max_rows is " + std::to_string(max_rows) +
                        ", must be >= 1");
    }
    const Index n = std::min(max_rows, header_.samples - pos_);
    block.resize(header_.layout, n);  // same-size resizes keep the caller's storage
    block.first = pos_;
    if (n == 0) {
      finish();
      return false;
    }
    parser_->bind(block);
    const long long first_row = header_row_ + 1 + static_cast<long long>(pos_);
    std::string_view line;
    for (Index r = 0; r < n; ++r) {
      try {
        if (!next_body_line(lines_, line, where_)) changed("has fewer rows");
        parser_->parse(line, lines_.number(), lines_.terminated(), r);
      } catch (const InputError&) {
        // The rows before the bad one may hold an earlier error.
        if (r > 0) validator_->check(head_rows(block, header_.layout, r), where_, first_row);
        throw;
      }
    }
    validator_->check(block, where_, first_row);
    pos_ += n;
    if (pos_ == header_.samples && !same_bits(block.t[n - 1], header_.t_last)) {
      changed("ends with another timestamp");
    }
    return true;
  }

  /// Values seen so far: the total once the log has been read to its end.
  [[nodiscard]] long long non_finite_count() const noexcept override {
    return validator_->non_finite_count();
  }

 private:
  static bool same_bits(double a, double b) noexcept { return std::memcmp(&a, &b, sizeof a) == 0; }

  [[noreturn]] void changed(const std::string& what) const {
    throw InputError(context_message(
        at_row(where_, lines_.number()),
        "the file " + what + " than when it was opened (" + std::to_string(header_.samples) +
            " data rows, t " + fmt_shortest(header_.t_first) + " .. " +
            fmt_shortest(header_.t_last) + " s); was it changed while being read?"));
  }

  static std::string fmt_shortest(double v) {
    std::array<char, 32> buf{};
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
    return std::string(buf.data(), res.ptr);
  }

  /// After the last row only blank lines may follow, as they did at open.
  void finish() {
    if (finished_) return;
    std::string_view line;
    if (next_body_line(lines_, line, where_)) changed("has more rows");
    finished_ = true;
  }

  /// A second pass over the file, from the line after the header to its end: counts the data
  /// rows (the line number of the last non-blank line, since rows may not be interrupted) and
  /// parses the first and last of them for the time range, in the same bounded buffer.
  void scan_extent(const LogRef& ref, const ReadOptions& options) {
    ByteSource source(ref.file, where_);
    LineReader scan(source, where_);
    std::string_view line;
    for (long long i = 0; i < header_row_; ++i) scan.next(line);

    // The first data row, with the errors the stream would raise on it.
    if (!next_body_line(scan, line, where_)) {
      throw InputError(context_message(at_row(where_, header_row_),
                                       "header but no data rows; expected at least one sample"));
    }
    const long long first_row = scan.number();  // header_row_ + 1: next_body_line refuses gaps
    parser_->start_time(line, first_row);
    const double t_first = check_row(line, first_row, scan.terminated(), options);

    long long last_row = first_row;
    std::string last_line;
    bool last_terminated = true;
    while (scan.next(line)) {
      if (trim(line).empty()) continue;
      last_row = scan.number();
      last_line.assign(line);
      last_terminated = scan.terminated();
    }
    double t_last = t_first;
    if (last_row != first_row) {
      t_last = check_row(last_line, last_row, last_terminated, options);
      if (!(t_last > t_first)) {
        throw InputError(context_message(
            at_row(where_, last_row, "t"),
            "timestamp " + fmt_shortest(t_last) + " s of the last row is not after the first one (" +
                fmt_shortest(t_first) + " s, row " + std::to_string(first_row) +
                "); timestamps must be strictly increasing"));
      }
    }
    header_.samples = static_cast<Index>(last_row - header_row_);
    header_.t_first = t_first;
    header_.t_last = t_last;
  }

  /// Parses and validates one row on its own; returns its timestamp.
  double check_row(std::string_view line, long long row, bool terminated,
                   const ReadOptions& options) {
    refuse_comment_row(trim(line), row, where_);
    SampleBlock one;
    one.resize(header_.layout, 1);
    parser_->bind(one);
    parser_->parse(line, row, terminated, 0);
    SampleValidator(header_.layout, options).check(one, where_, row);
    return one.t[0];
  }

  LogHeader header_;
  Where where_;
  ByteSource source_;
  LineReader lines_;
  std::vector<Column> cols_;
  std::optional<RowParser> parser_;
  std::optional<SampleValidator> validator_;
  long long header_row_ = 0;
  Index pos_ = 0;
  bool finished_ = false;
};

}  // namespace

std::unique_ptr<LogReader> detail::open_csv_log(const LogRef& ref, const ReadOptions& options) {
  return std::make_unique<CsvReader>(ref, options);
}
}  // namespace dteach::log
