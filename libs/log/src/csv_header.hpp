#pragma once
/// Private to the CSV back-end: what the first lines of a CSV log say. The `# key: value`
/// metadata and the header row (native names, or a column map's), turned into one Column per
/// cell and the Layout they imply. The reader (csv_reader.cpp) then only parses data rows.
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "csv_text.hpp"
#include "dteach/log/columns.hpp"
#include "internal.hpp"

namespace dteach::log::detail::csv {

inline constexpr std::string_view kExpectedColumns =
    "t, q1..qN, dq1..dqN, tau_J1..tau_JN and/or tau_ext1..tau_extN, optionally "
    "tau_ext_true1..tau_ext_trueN and state";

/// Collects `# key: value` lines. A '#' line whose text before the first ':' is not a key
/// (letters, digits, '_', '-', '.') is a plain comment, so prose comments stay harmless.
class MetadataParser {
 public:
  MetadataParser(Metadata& meta, const Where& where) : meta_(meta), where_(where) {}

  /// One comment line (starting with '#') of file row `row`.
  void line(std::string_view comment, long long row);

 private:
  Metadata& meta_;
  const Where& where_;
  std::map<std::string, long long, std::less<>> seen_;
};

/// What one header cell holds.
struct Column {
  enum class Kind { t, channel, state, ignored } kind = Kind::t;
  Channel channel = Channel::q;
  int joint = 0;  ///< 0-based
  double scale = 1.0;  ///< a column map's sign and angle unit; 1 in a native log
  std::string name;
};

/// Parses a native header row into one Column per cell and the layout they imply; every
/// unknown column in one message, with the preset whose layout the header has.
[[nodiscard]] std::vector<Column> parse_header(std::string_view line, const Where& where, Layout& layout);

/// A header read through a column map: every cell's role from match_header.
[[nodiscard]] std::vector<Column> parse_mapped_header(std::string_view line, const Where& where,
                                                      Layout& layout, const ColumnMap& map);

}  // namespace dteach::log::detail::csv
