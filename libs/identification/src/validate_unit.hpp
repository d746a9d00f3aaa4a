#pragma once
// Private to the identification sources: Validator's interval check with the field's unit in the
// rule ("must be in (0, 5] [Hz]"), which the messages of these options have always carried.
#include <string>
#include <string_view>

#include "dteach/core/validate.hpp"

namespace dteach::identification::detail {

inline void check(const Validator& v, std::string_view field, double x, Bound lo, Bound hi,
                  std::string_view unit) {
  if (!Validator::within(x, lo, hi)) v.fail(field, x, Validator::rule(lo, hi) + " " + std::string(unit));
}

}  // namespace dteach::identification::detail
