// Zero-phase Butterworth low-pass, central differences, resampling (docs/identification.md).
#include "dteach/identification/filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"
#include "validate_unit.hpp"

namespace dteach::identification {

void FilterOptions::validate(double rate_hz) const {
  const Validator v("filter option");
  detail::check(v, "cutoff_hz", cutoff_hz, above(0.0), unbounded(), "[Hz]");
  if (rate_hz > 0.0 && !(cutoff_hz < 0.45 * rate_hz)) {
    v.fail("cutoff_hz", cutoff_hz,
           "must be < 0.45 x the sample rate " + format_shortest(rate_hz) + " Hz");
  }
}

namespace {

struct Biquad {
  double b0, b1, b2, a1, a2;
};

// Bilinear transform of the analog 2nd-order Butterworth with a pre-warped cut-off.
Biquad butterworth2(double rate_hz, double cutoff_hz) {
  const double k = std::tan(std::numbers::pi * cutoff_hz / rate_hz);
  const double q = std::numbers::sqrt2;  // 1/Q with Q = 1/sqrt(2)
  const double norm = 1.0 / (1.0 + q * k + k * k);
  Biquad f{};
  f.b0 = k * k * norm;
  f.b1 = 2.0 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2.0 * (k * k - 1.0) * norm;
  f.a2 = (1.0 - q * k + k * k) * norm;
  return f;
}

// Direct form II transposed, started in the steady state of its first input.
void run(const Biquad& f, std::vector<double>& x) {
  if (x.empty()) return;
  const double x0 = x.front();
  double z2 = (f.b2 - f.a2) * x0;
  double z1 = (f.b1 - f.a1) * x0 + z2;
  for (double& v : x) {
    const double in = v;
    const double out = f.b0 * in + z1;
    z1 = f.b1 * in - f.a1 * out + z2;
    z2 = f.b2 * in - f.a2 * out;
    v = out;
  }
}

}  // namespace

void zero_phase_lowpass(Eigen::Ref<Eigen::VectorXd> x, double rate_hz, double cutoff_hz) {
  const Eigen::Index n = x.size();
  if (n < 2) return;
  const Biquad f = butterworth2(rate_hz, cutoff_hz);
  const auto pad = static_cast<Eigen::Index>(
      std::min<double>(static_cast<double>(n - 1), std::ceil(3.0 * rate_hz / cutoff_hz)));
  std::vector<double> buf(static_cast<std::size_t>(n + 2 * pad));
  // Odd reflection about the end points keeps the value and slope continuous there.
  for (Eigen::Index i = 0; i < pad; ++i) buf[static_cast<std::size_t>(i)] = 2.0 * x(0) - x(pad - i);
  for (Eigen::Index i = 0; i < n; ++i) buf[static_cast<std::size_t>(pad + i)] = x(i);
  for (Eigen::Index i = 0; i < pad; ++i) {
    buf[static_cast<std::size_t>(pad + n + i)] = 2.0 * x(n - 1) - x(n - 2 - i);
  }
  run(f, buf);
  std::reverse(buf.begin(), buf.end());
  run(f, buf);
  std::reverse(buf.begin(), buf.end());
  for (Eigen::Index i = 0; i < n; ++i) x(i) = buf[static_cast<std::size_t>(pad + i)];
}

void central_difference(const Eigen::Ref<const Eigen::VectorXd>& x, double h,
                        Eigen::Ref<Eigen::VectorXd> dx) {
  const Eigen::Index n = x.size();
  if (n < 2) {
    dx.setZero();
    return;
  }
  for (Eigen::Index i = 1; i + 1 < n; ++i) dx(i) = (x(i + 1) - x(i - 1)) / (2.0 * h);
  dx(0) = (x(1) - x(0)) / h;
  dx(n - 1) = (x(n - 1) - x(n - 2)) / h;
}

void interpolate_linear(std::span<const double> t, std::span<const double> x,
                        std::span<const double> tu, std::span<double> out) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < tu.size(); ++i) {
    const double ti = tu[i];
    while (k + 2 < t.size() && t[k + 1] < ti) ++k;
    if (t.size() == 1) {
      out[i] = x[0];
      continue;
    }
    const double s = std::clamp((ti - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    out[i] = x[k] + s * (x[k + 1] - x[k]);
  }
}

void zoh_cell_average(std::span<const double> t, std::span<const double> x,
                      std::span<const double> tu, double h, std::span<double> out) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < tu.size(); ++i) {
    const double lo = tu[i] - 0.5 * h;
    const double hi = tu[i] + 0.5 * h;
    while (k + 1 < t.size() && t[k + 1] <= lo) ++k;
    double acc = 0.0;
    double from = lo;
    std::size_t j = k;
    while (from < hi) {
      const double until = j + 1 < t.size() ? std::min(hi, t[j + 1]) : hi;
      // Before the first sample the first value is assumed held backwards.
      acc += x[j] * (until - from);
      from = until;
      if (from < hi) ++j;
      if (j >= t.size()) break;
    }
    out[i] = acc / h;
  }
}

}  // namespace dteach::identification
