#pragma once
/// Decimation of a report's signals: a min/max envelope per pixel column, full resolution in
/// the windows around candidates (docs/report.md, "Decimation").
#include <cstddef>
#include <span>
#include <vector>

namespace dteach::report {

/// A time interval kept at full resolution [s], closed.
struct Window {
  double t0 = 0.0;
  double t1 = 0.0;
};

/// `keep` sorted by start, overlapping windows merged into one.
[[nodiscard]] std::vector<Window> merge_windows(std::span<const Window> keep);

/// Signals sharing one time axis: `t` and one value per sample in every `y[k]`.
struct Series {
  std::vector<double> t;               ///< [s], increasing
  std::vector<std::vector<double>> y;  ///< y[k].size() == t.size()
};

/// Decimates `in` to about 2 * `columns` rows outside `keep` (each sorted or not, overlapping or
/// not). The time range [t.front(), t.back()] is cut into `columns` equal buckets; the samples of
/// a bucket that lie outside every window become two rows, at the time of its first and of its
/// last sample, holding for every series its bucket minimum and maximum in the order they
/// occurred (so the drawn line spans the envelope and no spike is lost, whatever the zoom).
/// A bucket of one or two samples, and every sample inside a window, is kept as it is. NaN
/// values are ignored in a bucket's extremes (NaN when a series has no finite value there).
/// ConfigError when `columns` < 1 or the series have different lengths.
[[nodiscard]] Series decimate(const Series& in, int columns, std::span<const Window> keep);

/// decimate() on a stream of samples, for logs too long to hold in memory: the time range
/// [t_first, t_last] must be known in advance (a log header's); samples come in time order.
class Decimator {
 public:
  Decimator(double t_first, double t_last, int columns, std::span<const Window> keep,
            std::size_t series);
  /// One sample: its time and one value per series.
  void add(double t, std::span<const double> y);
  /// The decimated rows (call once, after the last add()).
  [[nodiscard]] Series finish();

 private:
  void flush();
  void push_raw(double t, std::span<const double> y);
  double t0_, width_;
  int columns_;
  std::vector<Window> windows_;
  std::size_t w_ = 0;  ///< first window that does not end before the last sample
  Series out_;
  // The bucket being filled: the first two samples as they are, then per series the extremes
  // and the sample counts at which they occurred.
  long long bucket_ = -1;
  std::size_t n_ = 0;
  double t_first_ = 0.0, t_second_ = 0.0, t_last_ = 0.0;
  std::vector<double> first_, second_, lo_, hi_;
  std::vector<std::size_t> lo_at_, hi_at_;
};

}  // namespace dteach::report
