#include "dteach/core/error.hpp"

namespace dteach {

std::string Where::str() const {
  std::string out;
  auto add = [&out](const std::string& part) {
    if (!out.empty()) out += ", ";
    out += part;
  };
  if (!file.empty()) add("file '" + file + "'");
  if (!log.empty()) add("log '" + log + "'");
  if (row >= 0) add("row " + std::to_string(row));
  if (!column.empty()) add("column '" + column + "'");
  return out;
}

std::string context_message(const Where& where, const std::string& what) {
  const std::string w = where.str();
  return w.empty() ? what : w + ": " + what;
}

}  // namespace dteach
