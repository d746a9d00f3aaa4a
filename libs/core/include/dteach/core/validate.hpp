#pragma once
/// The one validator every options/params `validate()` uses, so that every violated constraint
/// reads the same way: "<owner> <field> = <value>: <rule>" (e.g. "recognizer parameter c1[3] =
/// -1: must be a finite number > 0"), thrown as ConfigError. Joint numbers in field names are
/// 1-based, as the paper numbers joints.
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace dteach {

/// One end of an allowed interval: `open` excludes the value itself.
struct Bound {
  double value = std::numeric_limits<double>::infinity();
  bool open = false;
};
[[nodiscard]] constexpr Bound above(double v) noexcept { return {v, true}; }     ///< > v
[[nodiscard]] constexpr Bound at_least(double v) noexcept { return {v, false}; }  ///< >= v
[[nodiscard]] constexpr Bound below(double v) noexcept { return {v, true}; }      ///< < v
[[nodiscard]] constexpr Bound at_most(double v) noexcept { return {v, false}; }   ///< <= v
/// No limit on this side (only finiteness is required).
[[nodiscard]] constexpr Bound unbounded() noexcept {
  return {std::numeric_limits<double>::infinity(), true};
}

class Validator {
 public:
  /// `owner` starts every message: "recognizer parameter", "signal option", "tune option", ...
  explicit Validator(std::string owner) : owner_(std::move(owner)) {}

  [[nodiscard]] const std::string& owner() const noexcept { return owner_; }

  /// Throws ConfigError "<owner> <field> = <value>: <rule>".
  [[noreturn]] void fail(std::string_view field, std::string_view value,
                         std::string_view rule) const;
  /// As above with the value in shortest round-trip form.
  [[noreturn]] void fail(std::string_view field, double value, std::string_view rule) const;
  /// Throws ConfigError "<owner> <field>: <what>" (no value to show: sizes, missing entries).
  [[noreturn]] void fail(std::string_view field, std::string_view what) const;

  /// Finite, nothing else ("must be finite").
  void finite(std::string_view field, double v) const;
  /// Finite and > 0 ("must be a finite number > 0").
  void positive(std::string_view field, double v) const;
  /// Finite and >= 0 ("must be a finite number >= 0").
  void non_negative(std::string_view field, double v) const;
  /// Finite and within [lo, hi] with open or closed ends; the rule is written as an interval
  /// ("must be in (0, 1]") or, with one side unbounded, as "must be a finite number >= 0".
  void in_range(std::string_view field, double v, Bound lo, Bound hi) const;

  /// `values` has `dof` entries ("has N entries but the robot has D joints").
  void size(std::string_view field, std::size_t n, int dof) const;
  /// Every entry positive; entry j named "<field>[j+1]".
  void positive_each(std::string_view field, std::span<const double> values) const;
  /// Every entry non-negative; entry j named "<field>[j+1]".
  void non_negative_each(std::string_view field, std::span<const double> values) const;
  /// Every entry within the interval; entry j named "<field>[j+1]".
  void in_range_each(std::string_view field, std::span<const double> values, Bound lo,
                     Bound hi) const;

  /// "<field>[j+1]": the name of joint j (0-based index) in messages.
  [[nodiscard]] static std::string joint(std::string_view field, std::size_t j);
  /// The rule text of in_range() for these bounds.
  [[nodiscard]] static std::string rule(Bound lo, Bound hi);
  /// Whether v satisfies the bounds (false for NaN and infinities).
  [[nodiscard]] static bool within(double v, Bound lo, Bound hi) noexcept;

 private:
  std::string owner_;
};

}  // namespace dteach
