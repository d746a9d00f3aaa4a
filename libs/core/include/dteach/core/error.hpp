#pragma once
/// dteach's error hierarchy. Thrown at API boundaries (readers, writers, parameter validation);
/// never from per-sample step() functions, which are noexcept.
#include <stdexcept>
#include <cstddef>
#include <string>
#include <string_view>

namespace dteach {

/// Base of every error dteach throws. what() is one line meant for the end user.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Malformed or inconsistent input data: a file, a log, a row, a column.
/// The message names all of those that are known, and what was expected.
class InputError : public Error {
 public:
  using Error::Error;
};

/// An options or params struct violates a constraint: names the field, the value and the rule.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// The operating system or a library refused an operation (open, write, rename).
class IoError : public Error {
 public:
  using Error::Error;
};

/// Builds "file 'F', log 'L', row R, column 'C': " prefixes; empty parts are left out.
struct Where {
  std::string file;
  std::string log;
  long long row = -1;  ///< 1-based row in the file (CSV) or 0-based sample index (HDF5); -1 = none
  std::string column;  ///< column or dataset name

  [[nodiscard]] std::string str() const;
};

/// A value read from a file, fit for a one-line message: control bytes (ESC, CR, NUL, ...) escaped
/// as \xNN (\n, \r, \t by name), then cut to `max_chars` with "..." (a 10 MB header cell must
/// not become a 10 MB message). Every reader quotes file content through it.
[[nodiscard]] std::string display_value(std::string_view value, std::size_t max_chars = 60);

/// Formats "<where>: <what>" as one line.
[[nodiscard]] std::string context_message(const Where& where, const std::string& what);

}  // namespace dteach
