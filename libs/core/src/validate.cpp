#include "dteach/core/validate.hpp"

#include <cmath>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach {

void Validator::fail(std::string_view field, std::string_view value, std::string_view rule) const {
  throw ConfigError(owner_ + " " + std::string(field) + " = " + std::string(value) + ": " +
                    std::string(rule));
}

void Validator::fail(std::string_view field, double value, std::string_view rule) const {
  fail(field, format_shortest(value), rule);
}

void Validator::fail(std::string_view field, std::string_view what) const {
  throw ConfigError(owner_ + " " + std::string(field) + ": " + std::string(what));
}

bool Validator::within(double v, Bound lo, Bound hi) noexcept {
  if (!std::isfinite(v)) return false;
  if (std::isfinite(lo.value) && (lo.open ? !(v > lo.value) : !(v >= lo.value))) return false;
  if (std::isfinite(hi.value) && (hi.open ? !(v < hi.value) : !(v <= hi.value))) return false;
  return true;
}

std::string Validator::rule(Bound lo, Bound hi) {
  const bool has_lo = std::isfinite(lo.value);
  const bool has_hi = std::isfinite(hi.value);
  if (has_lo && has_hi) {
    return std::string("must be in ") + (lo.open ? "(" : "[") + format_shortest(lo.value) + ", " +
           format_shortest(hi.value) + (hi.open ? ")" : "]");
  }
  if (has_lo) return std::string("must be a finite number ") + (lo.open ? "> " : ">= ") +
                     format_shortest(lo.value);
  if (has_hi) return std::string("must be a finite number ") + (hi.open ? "< " : "<= ") +
                     format_shortest(hi.value);
  return "must be finite";
}

void Validator::finite(std::string_view field, double v) const {
  if (!std::isfinite(v)) fail(field, v, "must be finite");
}

void Validator::positive(std::string_view field, double v) const {
  in_range(field, v, above(0.0), unbounded());
}

void Validator::non_negative(std::string_view field, double v) const {
  in_range(field, v, at_least(0.0), unbounded());
}

void Validator::in_range(std::string_view field, double v, Bound lo, Bound hi) const {
  if (!within(v, lo, hi)) fail(field, v, rule(lo, hi));
}

void Validator::size(std::string_view field, std::size_t n, int dof) const {
  if (n != static_cast<std::size_t>(dof)) {
    fail(field, "has " + std::to_string(n) + " entries but the robot has " + std::to_string(dof) +
                    " joints");
  }
}

void Validator::positive_each(std::string_view field, std::span<const double> values) const {
  in_range_each(field, values, above(0.0), unbounded());
}

void Validator::non_negative_each(std::string_view field, std::span<const double> values) const {
  in_range_each(field, values, at_least(0.0), unbounded());
}

void Validator::in_range_each(std::string_view field, std::span<const double> values, Bound lo,
                              Bound hi) const {
  for (std::size_t j = 0; j < values.size(); ++j) in_range(joint(field, j), values[j], lo, hi);
}

std::string Validator::joint(std::string_view field, std::size_t j) {
  return std::string(field) + "[" + std::to_string(j + 1) + "]";
}

}  // namespace dteach
