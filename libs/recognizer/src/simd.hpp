#pragma once
// Which form of the block path's kernels runs: the SSE2 baseline every x86-64 CPU has, or the
// four-row AVX2 forms (avx2.hpp) where the CPU has AVX2. Both give the same events and state bit
// for bit; DTEACH_SIMD=sse2 in the environment keeps the baseline (tests run the block path both
// ways), DTEACH_SIMD=avx2 insists on AVX2, unset or empty takes the best the CPU has.
namespace dteach::recognizer::detail {

/// True when this CPU (and its OS) runs AVX2 code (read once per process).
[[nodiscard]] bool cpu_has_avx2() noexcept;

/// True when the AVX2 kernels run (decided once per process).
[[nodiscard]] bool use_avx2() noexcept;

/// ConfigError naming DTEACH_SIMD when its value is not sse2, avx2 or empty, or asks for AVX2 on
/// a CPU without it.
void check_simd_setting();

}  // namespace dteach::recognizer::detail
