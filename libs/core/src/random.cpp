#include "dteach/core/random.hpp"

#include <cmath>

namespace dteach {

namespace {

/// 2^64 / golden ratio: SplitMix64's counter increment.
constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ULL;

/// SplitMix64's output mix (a bijection of 64-bit words).
std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

Rng Rng::stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b) noexcept {
  // Each component goes through a full mix before the next is added, so (a, b) = (1, 0) and
  // (0, 1), or consecutive seeds, give unrelated keys.
  std::uint64_t k = mix64(seed + kGolden);
  k = mix64(k ^ (a * kGolden + 0x632BE59BD9B4E019ULL));
  k = mix64(k ^ (b * kGolden + 0x85157AF5ULL));
  return Rng(k);
}

std::uint64_t Rng::next_u64() noexcept {
  state_ += kGolden;
  return mix64(state_);
}

double Rng::uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

double Rng::uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

std::uint64_t Rng::below(std::uint64_t n) noexcept {
  if (n <= 1) return 0;
  // Reject the lowest 2^64 mod n values so every residue is equally likely.
  const std::uint64_t threshold = (0 - n) % n;
  for (;;) {
    const std::uint64_t r = next_u64();
    if (r >= threshold) return r % n;
  }
}

double Rng::normal() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  for (;;) {
    const double u = 2.0 * uniform() - 1.0;
    const double v = 2.0 * uniform() - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) {
      const double m = std::sqrt(-2.0 * std::log(s) / s);
      spare_ = v * m;
      has_spare_ = true;
      return u * m;
    }
  }
}

double Rng::sign() noexcept { return (next_u64() >> 63) != 0 ? -1.0 : 1.0; }

double draw(Rng& r, const Range& range) noexcept { return r.uniform(range.lo, range.hi); }

double draw_unless_fixed(Rng& r, const Range& range) noexcept {
  return range.lo == range.hi ? range.lo : draw(r, range);
}

namespace {

/// Truncated normal by rejection, `uniform(r, range)` for the uniform shape and as the fallback.
template <class Uniform>
double draw_interval(Rng& r, const IntervalDistribution& d, Uniform uniform) noexcept {
  if (d.shape == IntervalShape::uniform) return uniform(r, d.range);
  for (int i = 0; i < 4096; ++i) {
    const double x = d.mean + d.stddev * r.normal();
    if (x >= d.range.lo && x <= d.range.hi) return x;
  }
  return uniform(r, d.range);
}

}  // namespace

double draw(Rng& r, const IntervalDistribution& d) noexcept {
  return draw_interval(r, d, [](Rng& g, const Range& x) { return draw(g, x); });
}

double draw_unless_fixed(Rng& r, const IntervalDistribution& d) noexcept {
  return draw_interval(r, d, [](Rng& g, const Range& x) { return draw_unless_fixed(g, x); });
}

}  // namespace dteach
