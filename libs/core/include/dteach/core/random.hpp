#pragma once
/// Explicitly seeded randomness: a counter-based generator whose streams are keyed by
/// (seed, a, b), and the interval types every generator draws from.
///
/// The distributions are implemented here from raw 64-bit draws, not with <random>'s, so the
/// draws are the same on every platform and standard library; normal() goes through std::log
/// and std::sqrt, deterministic run to run on a given libm. There is no global generator:
/// whoever draws holds the stream, so results depend on the seed alone, not on the thread
/// count or the order in which work is handed out.
#include <cstdint>

namespace dteach {

/// SplitMix64: a counter-based generator (state = key + n * golden gamma, output = a bijective
/// mix of it), so a stream is fully defined by its key and independent streams are cheap.
class Rng {
 public:
  explicit Rng(std::uint64_t key) noexcept : state_(key) {}
  /// The stream for (seed, a, b), e.g. (seed, log index, purpose): keys are hashed so nearby
  /// tuples give unrelated streams.
  [[nodiscard]] static Rng stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b) noexcept;

  [[nodiscard]] std::uint64_t next_u64() noexcept;
  /// Uniform on [0, 1) with 53 random bits.
  [[nodiscard]] double uniform() noexcept;
  /// Uniform on [lo, hi] (hi itself only through rounding); exactly lo when lo == hi.
  [[nodiscard]] double uniform(double lo, double hi) noexcept;
  /// Uniform integer in [0, n), unbiased (rejection); n >= 1.
  [[nodiscard]] std::uint64_t below(std::uint64_t n) noexcept;
  /// Standard normal (Marsaglia's polar method; the second value of each pair is kept).
  [[nodiscard]] double normal() noexcept;
  /// +1 or -1 with equal probability.
  [[nodiscard]] double sign() noexcept;

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// A closed interval [lo, hi]; draws are uniform on it.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  friend bool operator==(const Range&, const Range&) = default;
};

enum class IntervalShape : std::uint8_t {
  uniform,  ///< uniform on range
  normal,   ///< normal(mean, stddev) truncated to range (rejection)
};

/// A distribution of intervals (the double tap's, between its two peaks) on a bounded support.
struct IntervalDistribution {
  IntervalShape shape = IntervalShape::uniform;
  Range range{0.1, 0.3};  ///< support [s]
  double mean = 0.2;      ///< [s], normal only; inside range
  double stddev = 0.05;   ///< [s], normal only; > 0
  friend bool operator==(const IntervalDistribution&, const IntervalDistribution&) = default;
};

/// Uniform on the range; takes one draw even when lo == hi (then returns lo).
[[nodiscard]] double draw(Rng& r, const Range& range) noexcept;
/// Uniform on the range, or exactly lo without taking a draw when lo == hi: fixing one quantity
/// then leaves every other draw of the stream unchanged.
[[nodiscard]] double draw_unless_fixed(Rng& r, const Range& range) noexcept;
/// Uniform, or normal truncated to the range by rejection (uniform on the range after 4096
/// rejections, where stddev dwarfs the range and the truncated normal is nearly uniform).
[[nodiscard]] double draw(Rng& r, const IntervalDistribution& d) noexcept;
/// The same, with draw_unless_fixed for the uniform draws (a fixed uniform range takes none; a
/// normal one still rejects, then falls back to the range).
[[nodiscard]] double draw_unless_fixed(Rng& r, const IntervalDistribution& d) noexcept;

}  // namespace dteach
