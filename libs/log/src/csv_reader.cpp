// CSV back-end: the streaming reader (CsvReader) of one log, with its `# key: value` metadata,
// its header row and its `<stem>.labels.csv` sidecar. A scan at open finds the extent; next()
// then parses and validates one block at a time, so the reader never holds a whole log.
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

#include "csv_text.hpp"
#include "dteach/log/columns.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::csv;

namespace {

constexpr std::string_view kExpectedColumns =
    "t, q1..qN, dq1..dqN, tau_J1..tau_JN and/or tau_ext1..tau_extN, optionally "
    "tau_ext_true1..tau_ext_trueN and state";

// ---------------------------------------------------------------- metadata

/// Collects `# key: value` lines. A '#' line whose text before the first ':' is not a key
/// (letters, digits, '_', '-', '.') is a plain comment, so prose comments stay harmless.
class MetadataParser {
 public:
  MetadataParser(Metadata& meta, const Where& where) : meta_(meta), where_(where) {}

  void line(std::string_view comment, long long row) {
    const std::string_view body = trim(comment.substr(1));
    const size_t colon = body.find(':');
    if (colon == std::string_view::npos) return;
    const std::string_view key = trim(body.substr(0, colon));
    const std::string_view value = trim(body.substr(colon + 1));
    if (!is_meta_key(key)) return;
    const Where w = at_row(where_, row);
    const auto [it, fresh] = seen_.emplace(std::string(key), row);
    if (!fresh) {
      throw InputError(context_message(w, "metadata key '" + std::string(key) +
                                              "' given twice (first on row " +
                                              std::to_string(it->second) + ")"));
    }
    if (key == "robot") {
      meta_.robot = std::string(value);
    } else if (key == "source") {
      meta_.source = std::string(value);
    } else if (key == "dof") {
      int dof = 0;
      // Metadata's 0 means "not given"; an explicit dof line must state the joint count.
      if (!parse_int(value, dof) || dof < 1) {
        throw InputError(context_message(w, "metadata 'dof': " + quote_cell(value) +
                                                " is not a joint count; expected a positive integer"));
      }
      meta_.dof = dof;
    } else if (key == "nominal_rate_hz") {
      double hz = 0.0;
      if (parse_double(value, hz) != NumberStatus::ok || !std::isfinite(hz) || hz < 0.0) {
        throw InputError(context_message(w, "metadata 'nominal_rate_hz': " + quote_cell(value) +
                                                " is not a rate; expected a number >= 0 (0 = unknown)"));
      }
      meta_.nominal_rate_hz = hz;
    } else if (key == "schema_version") {
      int v = 0;
      if (!parse_int(value, v) || v < 1 || v > kSchemaVersion) {
        throw InputError(context_message(
            w, "metadata 'schema_version': " + quote_cell(value) + " is not supported; expected 1.." +
                   std::to_string(kSchemaVersion)));
      }
      meta_.schema_version = v;
    } else {
      meta_.extra.emplace(std::string(key), std::string(value));
    }
  }

 private:
  Metadata& meta_;
  const Where& where_;
  std::map<std::string, long long, std::less<>> seen_;
};

// ---------------------------------------------------------------- header row

struct Column {
  enum class Kind { t, channel, state, ignored } kind = Kind::t;
  Channel channel = Channel::q;
  int joint = 0;  ///< 0-based
  double scale = 1.0;  ///< a column map's sign and angle unit; 1 in a native log
  std::string name;
};

/// Recognises t, state and <channel><index>; nullopt for anything else. `index` is 1-based and
/// unchecked beyond being a positive integer without leading zeros.
std::optional<Column> classify_column(std::string_view name, long long& index) {
  Column col;
  col.name = std::string(name);
  if (name == "t") return col;
  if (name == "state") {
    col.kind = Column::Kind::state;
    return col;
  }
  // Longest prefixes first: "tau_ext_true1" must not be read as tau_ext + "_true1".
  static constexpr std::array<Channel, kChannelCount> kByPrefixLength = {
      Channel::tau_ext_true, Channel::tau_ext, Channel::tau_J, Channel::dq, Channel::q};
  for (Channel c : kByPrefixLength) {
    const std::string_view prefix = channel_name(c);
    if (name.substr(0, prefix.size()) != prefix) continue;
    const std::string_view digits = name.substr(prefix.size());
    if (digits.empty() || digits.front() == '0' || digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char d) { return d >= '0' && d <= '9'; })) {
      continue;
    }
    parse_int(digits, index);
    col.kind = Column::Kind::channel;
    col.channel = c;
    col.joint = static_cast<int>(index - 1);
    return col;
  }
  return std::nullopt;
}

std::string range_name(Channel c, int n) {
  const std::string p(channel_name(c));
  return n == 1 ? p + "1" : p + "1.." + p + std::to_string(n);
}

std::vector<std::string> header_names(std::string_view line) {
  std::vector<std::string> names;
  std::string_view rest = line;
  const size_t n = count_cells(line);
  names.reserve(n);
  for (size_t k = 0; k < n; ++k) names.emplace_back(next_cell(rest));
  return names;
}

/// Every column of a native header that is not dteach's, in one message; with the preset whose
/// layout the header has, when one has it (a libfranka CSV read without --columns).
[[noreturn]] void refuse_unknown_columns(std::string_view line, const std::vector<std::string>& unknown,
                                         const Where& where) {
  const std::optional<std::string> preset = suggest_preset(header_names(line));
  const std::string hint =
      preset ? "; the header has the layout of the column preset '" + *preset +
                   "': read it with --columns " + *preset
             : "; for another layout, give a column map (--columns MAP.yaml, docs/formats.md)";
  if (unknown.size() == 1) {
    throw InputError(context_message(at_row(where, where.row, unknown.front()),
                                     "unknown column; expected " + std::string(kExpectedColumns) + hint));
  }
  std::string list;
  const size_t shown = std::min<size_t>(unknown.size(), 8);
  for (size_t i = 0; i < shown; ++i) list += (i ? ", '" : "'") + display_value(unknown[i], 40) + "'";
  if (unknown.size() > shown) list += ", ...";
  throw InputError(context_message(where, std::to_string(unknown.size()) + " unknown columns " + list +
                                              "; expected " + std::string(kExpectedColumns) + hint));
}

/// A header read through a column map: every cell's role from match_header.
std::vector<Column> parse_mapped_header(std::string_view line, const Where& where, Layout& layout,
                                        const ColumnMap& map) {
  const std::vector<std::string> names = header_names(line);
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k].empty()) {
      throw InputError(context_message(where, "header cell " + std::to_string(k + 1) +
                                                  " is empty; expected a column name"));
    }
  }
  const MappedHeader m = match_header(map, names, where);
  std::vector<Column> cols(names.size());
  for (size_t k = 0; k < names.size(); ++k) {
    const ColumnRole& r = m.roles[k];
    Column& c = cols[k];
    c.name = names[k];
    c.channel = r.channel;
    c.joint = r.joint;
    c.scale = r.scale;
    switch (r.kind) {
      case ColumnRole::Kind::time: c.kind = Column::Kind::t; break;
      case ColumnRole::Kind::channel: c.kind = Column::Kind::channel; break;
      case ColumnRole::Kind::state: c.kind = Column::Kind::state; break;
      case ColumnRole::Kind::ignored: c.kind = Column::Kind::ignored; break;
    }
  }
  layout = m.layout;
  return cols;
}

/// Parses the header row into one Column per cell and the layout they imply.
std::vector<Column> parse_header(std::string_view line, const Where& where, Layout& layout) {
  std::vector<Column> cols;
  std::array<std::vector<int>, kChannelCount> pos_of;  // [channel][joint] -> 1-based column, 0 = none
  int t_pos = 0;
  int state_pos = 0;
  std::vector<std::string> unknown;
  std::string_view rest = line;
  const size_t n = count_cells(line);
  for (size_t k = 0; k < n; ++k) {
    const std::string_view name = next_cell(rest);
    const int pos = static_cast<int>(k) + 1;
    if (name.empty()) {
      throw InputError(context_message(where,
                                       "header cell " + std::to_string(pos) +
                                           " is empty; expected a column name (" +
                                           std::string(kExpectedColumns) + ")"));
    }
    const Where w = at_row(where, where.row, name);
    long long index = 0;
    auto col = classify_column(name, index);
    if (!col) {
      unknown.emplace_back(name);
      continue;
    }
    int* slot = nullptr;
    if (col->kind == Column::Kind::t) {
      slot = &t_pos;
    } else if (col->kind == Column::Kind::state) {
      slot = &state_pos;
    } else {
      if (index > kMaxJoints) {
        throw InputError(context_message(w, "joint index " + std::to_string(index) +
                                                " exceeds the maximum of " +
                                                std::to_string(kMaxJoints) + " joints"));
      }
      auto& v = pos_of[static_cast<size_t>(col->channel)];
      if (v.size() < static_cast<size_t>(index)) v.resize(static_cast<size_t>(index), 0);
      slot = &v[static_cast<size_t>(index - 1)];
    }
    if (*slot != 0) {
      throw InputError(context_message(w, "duplicate column (header cells " + std::to_string(*slot) +
                                              " and " + std::to_string(pos) + ")"));
    }
    *slot = pos;
    cols.push_back(std::move(*col));
  }
  if (!unknown.empty()) refuse_unknown_columns(line, unknown, where);

  if (t_pos == 0) {
    throw InputError(context_message(at_row(where, where.row, "t"),
                                     "missing column 't'; expected " + std::string(kExpectedColumns)));
  }
  std::optional<Channel> first;
  int dof = 0;
  for (Channel c : kAllChannels) {
    const auto& v = pos_of[static_cast<size_t>(c)];
    layout.set_channel(c, !v.empty());  // Layout's defaults claim q and dq: set every channel
    if (v.empty()) continue;
    const int count = static_cast<int>(v.size());
    for (int j = 0; j < count; ++j) {
      if (v[static_cast<size_t>(j)] == 0) {
        const std::string missing = std::string(channel_name(c)) + std::to_string(j + 1);
        throw InputError(context_message(
            at_row(where, where.row, missing),
            "missing column; " + std::string(channel_name(c)) + " has columns up to " +
                std::string(channel_name(c)) + std::to_string(count) + ", expected " +
                range_name(c, count) + " without gaps"));
      }
    }
    if (!first) {
      first = c;
      dof = count;
    } else if (count != dof) {
      throw InputError(context_message(
          where, std::string(channel_name(*first)) + " has " + std::to_string(dof) + " joints (" +
                  range_name(*first, dof) + ") but " + std::string(channel_name(c)) + " has " +
                  std::to_string(count) + " (" + range_name(c, count) +
                  "); every channel needs the same joint count"));
    }
  }
  if (!first) {
    throw InputError(context_message(where, "no joint columns; expected " + std::string(kExpectedColumns)));
  }
  layout.dof = dof;
  layout.has_state = state_pos != 0;
  for (Channel c : {Channel::q, Channel::dq}) {
    if (!layout.has_channel(c)) {
      throw InputError(context_message(where, "missing columns " + range_name(c, dof) +
                                               "; q and dq are required"));
    }
  }
  if (!layout.has_channel(Channel::tau_J) && !layout.has_channel(Channel::tau_ext)) {
    throw InputError(context_message(where, "no torque columns; expected " + range_name(Channel::tau_J, dof) +
                                             " and/or " + range_name(Channel::tau_ext, dof)));
  }
  return cols;
}

// ---------------------------------------------------------------- labels sidecar

/// validate_labels names the offending label by index but takes one Where for all labels; on
/// failure, find the culprit so the error also names its line of the sidecar.
void validate_label_rows(const std::vector<Label>& labels, const std::vector<long long>& rows,
                         double t_first, double t_last, int dof, const Where& where) {
  const std::span<const Label> all(labels);
  try {
    validate_labels(all, t_first, t_last, dof, where);
    return;
  } catch (const InputError&) {
    // located below
  }
  for (size_t i = 0; i < all.size(); ++i) {
    try {
      validate_labels(all.subspan(i, 1), t_first, t_last, dof, where);
    } catch (const InputError&) {
      // Labels before i are valid, so this throws for label i with its 1-based index.
      validate_labels(all.first(i + 1), t_first, t_last, dof, at_row(where, rows[i]));
    }
  }
  validate_labels(all, t_first, t_last, dof, where);  // not reached: the loop found the culprit
}

std::vector<Label> read_labels(const fs::path& sidecar, const LogRef& ref, const LogHeader& h) {
  Where where = detail::where_of(ref);
  where.file = sidecar.string();
  ByteSource file(sidecar, where);
  LineReader cur(file, where);
  std::string_view line;
  bool have_header = false;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    have_header = true;
    break;
  }
  const std::string expected = "expected the header " + join(kLabelColumns) + " (any order)";
  if (!have_header) {
    throw InputError(context_message(where, "labels sidecar has no header row; " + expected));
  }
  const long long header_row = cur.number();
  std::array<int, kLabelColumns.size()> field_of_cell{};  // cell k -> field index
  std::array<int, kLabelColumns.size()> cell_of_field{};  // field -> 1-based cell, 0 = none
  const size_t ncells = count_cells(line);
  {
    std::string_view rest = line;
    for (size_t k = 0; k < ncells; ++k) {
      const std::string_view name = next_cell(rest);
      const Where w = at_row(where, header_row, name);
      const auto it = std::find(kLabelColumns.begin(), kLabelColumns.end(), name);
      if (it == kLabelColumns.end()) {
        throw InputError(context_message(w, "unknown column; " + expected));
      }
      const auto f = static_cast<size_t>(it - kLabelColumns.begin());
      if (cell_of_field[f] != 0) {
        throw InputError(context_message(w, "duplicate column (header cells " +
                                                std::to_string(cell_of_field[f]) + " and " +
                                                std::to_string(k + 1) + ")"));
      }
      cell_of_field[f] = static_cast<int>(k) + 1;
      field_of_cell[k] = static_cast<int>(f);
    }
  }
  for (size_t f = 0; f < kLabelColumns.size(); ++f) {
    if (cell_of_field[f] == 0) {
      throw InputError(context_message(at_row(where, header_row, kLabelColumns[f]),
                                       "missing column; " + expected));
    }
  }

  std::vector<Label> labels;
  std::vector<long long> rows;
  while (next_body_line(cur, line, where)) {
    const long long row = cur.number();
    const size_t n = count_cells(line);
    if (n != kLabelColumns.size()) {
      throw InputError(context_message(at_row(where, row),
                                       "row has " + std::to_string(n) + " cells, expected " +
                                           std::to_string(kLabelColumns.size()) + " (" +
                                           join(kLabelColumns) + ")"));
    }
    Label l;
    std::string_view rest = line;
    for (size_t k = 0; k < n; ++k) {
      const std::string_view cell = next_cell(rest);
      const auto f = static_cast<size_t>(field_of_cell[k]);
      const Where w = at_row(where, row, kLabelColumns[f]);
      switch (f) {
        case 0: {
          const auto kind = parse_label_kind(cell);
          if (!kind) {
            throw InputError(context_message(w, "unknown label kind " + quote_cell(cell) +
                                                    "; expected one of " + kind_names()));
          }
          l.kind = *kind;
          break;
        }
        case 1:
        case 2: {
          double v = 0.0;
          const auto status = parse_double(cell, v);
          if (status != NumberStatus::ok) throw InputError(context_message(w, number_error(status, cell)));
          (f == 1 ? l.t_start : l.t_end) = v;
          break;
        }
        default: {
          if (cell.empty()) break;  // joint not given
          if (!parse_int(cell, l.joint) || l.joint < 1) {
            throw InputError(context_message(w, "joint " + quote_cell(cell) +
                                                    " is not a 1-based joint number; expected 1.." +
                                                    std::to_string(h.layout.dof) + " or empty"));
          }
          break;
        }
      }
    }
    labels.push_back(l);
    rows.push_back(row);
  }
  validate_label_rows(labels, rows, h.t_first, h.t_last, h.layout.dof, where);
  return labels;
}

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
    if (fs::exists(sidecar, ec)) header_.labels = read_labels(sidecar, ref, header_);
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

std::vector<Label> detail::read_labels_sidecar(const fs::path& sidecar, const LogRef& ref,
                                              const LogHeader& header) {
  return read_labels(sidecar, ref, header);
}

std::unique_ptr<LogReader> detail::open_csv_log(const LogRef& ref, const ReadOptions& options) {
  return std::make_unique<CsvReader>(ref, options);
}
}  // namespace dteach::log
