#include "dteach/core/error.hpp"

namespace dteach {

std::string Where::str() const {
  std::string out;
  auto add = [&out](const std::string& part) {
    if (!out.empty()) out += ", ";
    out += part;
  };
  // Log and column names come from file content (HDF5 group names, CSV header cells): escaped and
  // shortened like any quoted value. Paths are only escaped: a long path is still the path.
  if (!file.empty()) add("file '" + display_value(file, 4096) + "'");
  if (!log.empty()) add("log '" + display_value(log, 120) + "'");
  if (row >= 0) add("row " + std::to_string(row));
  if (!column.empty()) add("column '" + display_value(column) + "'");
  return out;
}

std::string display_value(std::string_view value, std::size_t max_chars) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    std::string piece;
    if (c == '\n') {
      piece = "\\n";
    } else if (c == '\r') {
      piece = "\\r";
    } else if (c == '\t') {
      piece = "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      piece = std::string("\\x") + kHex[c >> 4] + kHex[c & 0xf];
    } else {
      piece = std::string(1, ch);
    }
    if (out.size() + piece.size() > max_chars) {
      // Not in the middle of a UTF-8 sequence: drop continuation bytes at the cut.
      while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xc0) == 0x80) out.pop_back();
      if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xc0) out.pop_back();
      return out + "...";
    }
    out += piece;
  }
  return out;
}

std::string context_message(const Where& where, const std::string& what) {
  const std::string w = where.str();
  return w.empty() ? what : w + ": " + what;
}

}  // namespace dteach
