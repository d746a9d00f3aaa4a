// CSV back-end: the `<stem>.labels.csv` sidecar of a CSV or HDF5 log (docs/formats.md).
#include <algorithm>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "csv_text.hpp"
#include "internal.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using namespace detail::csv;

namespace {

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

}  // namespace

std::vector<Label> detail::read_labels_sidecar(const fs::path& sidecar, const LogRef& ref,
                                              const LogHeader& header) {
  return read_labels(sidecar, ref, header);
}

}  // namespace dteach::log
