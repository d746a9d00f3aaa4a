// CSV back-end: the metadata lines and the header row of a CSV log (csv_header.hpp).
#include "csv_header.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace dteach::log::detail::csv {

namespace {
/// Offset of the first byte of `s` that is not part of well-formed UTF-8 (RFC 3629: no overlong
/// forms, no surrogates, nothing past U+10FFFF), or npos.
std::size_t invalid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    std::size_t len = 0;
    unsigned lo = 0x80;
    unsigned hi = 0xBF;  // the second byte's range
    if (b < 0x80) {
      ++i;
      continue;
    } else if (b >= 0xC2 && b <= 0xDF) {
      len = 2;
    } else if (b >= 0xE0 && b <= 0xEF) {
      len = 3;
      if (b == 0xE0) lo = 0xA0;  // overlong
      if (b == 0xED) hi = 0x9F;  // surrogates
    } else if (b >= 0xF0 && b <= 0xF4) {
      len = 4;
      if (b == 0xF0) lo = 0x90;  // overlong
      if (b == 0xF4) hi = 0x8F;  // past U+10FFFF
    } else {
      return i;
    }
    if (i + len > s.size()) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if (c < (k == 1 ? lo : 0x80) || c > (k == 1 ? hi : 0xBF)) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}
}  // namespace

void MetadataParser::line(std::string_view comment, long long row) {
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
  // CSV logs are UTF-8 (docs/formats.md); the HDF5 writer tags strings UTF-8, so a byte of another
  // encoding would be carried into files that say otherwise.
  if (const std::size_t bad = invalid_utf8(value); bad != std::string_view::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(value[bad]));
    throw InputError(context_message(w, "metadata '" + std::string(key) + "': byte " + hex +
                                            " at byte " + std::to_string(bad + 1) +
                                            " of the value is not UTF-8; CSV logs are UTF-8"));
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

namespace {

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

}  // namespace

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

}  // namespace dteach::log::detail::csv
