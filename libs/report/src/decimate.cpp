// Min/max envelope per pixel column; full resolution inside the windows around candidates.
#include "dteach/report/decimate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::vector<Window> merge_windows(std::span<const Window> keep) {
  std::vector<Window> w(keep.begin(), keep.end());
  std::sort(w.begin(), w.end(), [](const Window& a, const Window& b) { return a.t0 < b.t0; });
  std::vector<Window> out;
  for (const Window& x : w) {
    if (!out.empty() && x.t0 <= out.back().t1) {
      out.back().t1 = std::max(out.back().t1, x.t1);
    } else {
      out.push_back(x);
    }
  }
  return out;
}

Decimator::Decimator(double t_first, double t_last, int columns, std::span<const Window> keep,
                     std::size_t series)
    : t0_(t_first),
      width_((t_last - t_first) / std::max(columns, 1)),
      columns_(columns),
      windows_(merge_windows(keep)),
      first_(series),
      second_(series),
      lo_(series),
      hi_(series),
      lo_at_(series),
      hi_at_(series) {
  if (columns < 1) {
    throw ConfigError("decimate columns = " + std::to_string(columns) + ": must be >= 1");
  }
  out_.y.resize(series);
}

void Decimator::push_raw(double t, std::span<const double> y) {
  out_.t.push_back(t);
  for (std::size_t k = 0; k < y.size(); ++k) out_.y[k].push_back(y[k]);
}

void Decimator::flush() {
  if (n_ == 0) return;
  if (n_ <= 2) {
    push_raw(t_first_, first_);
    if (n_ == 2) push_raw(t_second_, second_);
  } else {
    // Two rows per bucket: each series' extremes in the order they occurred.
    out_.t.push_back(t_first_);
    out_.t.push_back(t_last_);
    for (std::size_t k = 0; k < lo_.size(); ++k) {
      const bool any = std::isfinite(lo_[k]);
      const bool lo_first = lo_at_[k] <= hi_at_[k];
      out_.y[k].push_back(!any ? kNaN : lo_first ? lo_[k] : hi_[k]);
      out_.y[k].push_back(!any ? kNaN : lo_first ? hi_[k] : lo_[k]);
    }
  }
  n_ = 0;
}

void Decimator::add(double t, std::span<const double> y) {
  if (y.size() != lo_.size()) {
    throw ConfigError("decimate: a sample has " + std::to_string(y.size()) + " values for " +
                      std::to_string(lo_.size()) + " series");
  }
  while (w_ < windows_.size() && windows_[w_].t1 < t) ++w_;
  if (w_ < windows_.size() && windows_[w_].t0 <= t) {
    flush();
    push_raw(t, y);
    return;
  }
  long long b = width_ > 0 ? static_cast<long long>(std::floor((t - t0_) / width_)) : 0;
  b = std::clamp<long long>(b, 0, columns_ - 1);
  if (b != bucket_) {
    flush();
    bucket_ = b;
  }
  if (n_ == 0) {
    t_first_ = t;
    std::copy(y.begin(), y.end(), first_.begin());
    std::fill(lo_.begin(), lo_.end(), kNaN);
    std::fill(hi_.begin(), hi_.end(), kNaN);
  } else if (n_ == 1) {
    t_second_ = t;
    std::copy(y.begin(), y.end(), second_.begin());
  }
  t_last_ = t;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double v = y[k];
    if (!std::isfinite(v)) continue;
    if (!std::isfinite(lo_[k]) || v < lo_[k]) {
      lo_[k] = v;
      lo_at_[k] = n_;
    }
    if (!std::isfinite(hi_[k]) || v > hi_[k]) {
      hi_[k] = v;
      hi_at_[k] = n_;
    }
  }
  ++n_;
}

Series Decimator::finish() {
  flush();
  return std::move(out_);
}

Series decimate(const Series& in, int columns, std::span<const Window> keep) {
  for (const auto& y : in.y) {
    if (y.size() != in.t.size()) {
      throw ConfigError("decimate: a series has " + std::to_string(y.size()) + " values for " +
                        std::to_string(in.t.size()) + " times");
    }
  }
  if (in.t.empty()) {
    Series out;
    out.y.resize(in.y.size());
    return out;
  }
  Decimator d(in.t.front(), in.t.back(), columns, keep, in.y.size());
  std::vector<double> row(in.y.size());
  for (std::size_t i = 0; i < in.t.size(); ++i) {
    for (std::size_t k = 0; k < row.size(); ++k) row[k] = in.y[k][i];
    d.add(in.t[i], row);
  }
  return d.finish();
}

}  // namespace dteach::report
