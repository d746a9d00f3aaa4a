// What each path of `dteach report` is, and the session files read beside a log.
#include <cmath>
#include <cstdio>
#include <string>
#include <system_error>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "internal.hpp"

namespace dteach::report {

namespace fs = std::filesystem;

const char* to_string(SourceKind k) noexcept {
  switch (k) {
    case SourceKind::logs: return "logs";
    case SourceKind::teach: return "teach";
    case SourceKind::replay: return "replay";
    case SourceKind::audit: return "audit";
  }
  return "logs";
}

void Options::validate() const {
  const Validator v("report option");
  if (columns < 16) v.fail("columns", std::to_string(columns), "must be an integer >= 16");
  v.non_negative("full_resolution_s", full_resolution_s);
  params.validate();
  session_params.validate();
  if (force_free) recognizer::ParamSets{params, *force_free}.validate();
  if (session_force_free) recognizer::ParamSets{session_params, *session_force_free}.validate();
}

Source classify(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError("report: '" + path.string() + "' does not exist");
  Source src;
  src.path = path;
  if (fs::is_directory(path, ec)) {
    // The files `dteach teach` and `dteach replay` write (tools/dteach teach.cpp, replay.cpp):
    // their trajectory.h5 is not a log to draw, so the directory is not read as logs.
    const bool timeline = fs::is_regular_file(path / "timeline.csv", ec);
    const bool log = fs::is_regular_file(path / "log.h5", ec);
    const bool decided = fs::is_regular_file(path / "decided.h5", ec);
    if (timeline && (log || decided)) {
      src.timeline = path / "timeline.csv";
      const fs::path file = log ? path / "log.h5" : path / "decided.h5";
      if (decided && !log) {
        src.kind = SourceKind::audit;
      } else if (fs::is_regular_file(path / "stats.json", ec)) {
        src.kind = SourceKind::replay;
        src.stats = path / "stats.json";
      } else {
        src.kind = SourceKind::teach;
      }
      const fs::path one[] = {file};
      src.logs = log::list_logs(one);
      return src;
    }
  }
  const fs::path one[] = {path};
  src.logs = log::list_logs(one);
  if (src.logs.empty()) throw InputError("report: no log in '" + path.string() + "'");
  return src;
}

namespace detail {

Table read_timeline(const fs::path& file) {
  const std::string text = read_text_file(file, "timeline");
  Table table;
  std::vector<std::string> row;
  std::string cell;
  bool quoted = false;
  long long line = 1;
  auto end_row = [&] {
    row.push_back(cell);
    cell.clear();
    if (table.header.empty()) {
      table.header = row;
    } else if (row.size() != table.header.size()) {
      throw InputError("file '" + file.string() + "' row " + std::to_string(line) + ": " +
                       std::to_string(row.size()) + " cells, expected " +
                       std::to_string(table.header.size()) + " as in the header");
    } else {
      table.rows.push_back(row);
    }
    row.clear();
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(cell);
      cell.clear();
    } else if (c == '\n') {
      end_row();
      ++line;
    } else if (c != '\r') {
      cell += c;
    }
  }
  if (!cell.empty() || !row.empty()) end_row();
  if (table.header.empty()) throw InputError("file '" + file.string() + "': empty timeline");
  return table;
}

void append_fixed(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  // A fixed-point double can have 309 digits before the point (c1 = 1e308): a 64-byte buffer was
  // read past its end, putting stack bytes in the page.
  const std::string text = format_fixed(v, decimals);
  std::string_view s(text);
  if (s.find('.') != std::string_view::npos) {
    while (s.back() == '0') s.remove_suffix(1);
    if (s.back() == '.') s.remove_suffix(1);
  }
  if (s == "-0") s = "0";
  out += s;
}

void append_json_string(std::string& out, const std::string& s) {
  out += '"';
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

}  // namespace detail

}  // namespace dteach::report
