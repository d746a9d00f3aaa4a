// The choice simd.hpp describes, read from the CPU and DTEACH_SIMD once.
#include "simd.hpp"

#include <cstdlib>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::recognizer::detail {

namespace {
enum class Setting { best, sse2, avx2, unknown };

/// DTEACH_SIMD's value ("" when unset) and what it asks for.
Setting setting(std::string& value) {
  const char* v = std::getenv("DTEACH_SIMD");
  value = v == nullptr ? std::string() : std::string(v);
  if (value.empty()) return Setting::best;
  if (value == "sse2") return Setting::sse2;
  if (value == "avx2") return Setting::avx2;
  return Setting::unknown;
}
}  // namespace

bool cpu_has_avx2() noexcept {
  static const bool has = [] {
#if defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();  // may run before libgcc's own initialisation (a static initializer)
    return __builtin_cpu_supports("avx2") != 0;
#else
    return false;
#endif
  }();
  return has;
}

bool use_avx2() noexcept {
  // An unknown setting is refused when a Recognizer is made (check_simd_setting); here it keeps
  // the baseline.
  static const bool avx2 = [] {
    std::string value;
    const Setting s = setting(value);
    return (s == Setting::best || s == Setting::avx2) && cpu_has_avx2();
  }();
  return avx2;
}

void check_simd_setting() {
  std::string value;
  const Setting s = setting(value);
  if (s == Setting::unknown) {
    throw ConfigError("environment variable DTEACH_SIMD: '" + value +
                      "' is not one of sse2, avx2 (unset or empty: the best this CPU has)");
  }
  if (s == Setting::avx2 && !cpu_has_avx2()) {
    throw ConfigError("environment variable DTEACH_SIMD: avx2 asked for, but this CPU has no AVX2");
  }
}

}  // namespace dteach::recognizer::detail
