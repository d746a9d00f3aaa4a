// The choice simd.hpp describes, read from the CPU and DTEACH_SIMD once.
#include "simd.hpp"

#include <cstdlib>
#include <string>
#include <string_view>

#include "dteach/core/error.hpp"

namespace dteach::recognizer::detail {

namespace {
enum class Setting { best, sse2, avx2, unknown };

Setting setting() noexcept {
  const char* v = std::getenv("DTEACH_SIMD");
  const std::string_view s = v == nullptr ? std::string_view{} : std::string_view{v};
  if (s.empty()) return Setting::best;
  if (s == "sse2") return Setting::sse2;
  if (s == "avx2") return Setting::avx2;
  return Setting::unknown;
}

bool cpu_has_avx2() noexcept {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();  // may run before libgcc's own initialisation (a static initializer)
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}
}  // namespace

bool use_avx2() noexcept {
  // An unknown setting is refused when a Recognizer is made (check_simd_setting); here it keeps
  // the baseline.
  static const bool avx2 = [] {
    const Setting s = setting();
    return (s == Setting::best || s == Setting::avx2) && cpu_has_avx2();
  }();
  return avx2;
}

void check_simd_setting() {
  const Setting s = setting();
  if (s == Setting::unknown) {
    throw ConfigError("environment variable DTEACH_SIMD: '" +
                      std::string(std::getenv("DTEACH_SIMD")) +
                      "' is not one of sse2, avx2 (unset or empty: the best this CPU has)");
  }
  if (s == Setting::avx2 && !cpu_has_avx2()) {
    throw ConfigError("environment variable DTEACH_SIMD: avx2 asked for, but this CPU has no AVX2");
  }
}

}  // namespace dteach::recognizer::detail
