#pragma once
/// Signal conditioning for identification (docs/identification.md, "Signals"): resampling of
/// jittery logs onto a uniform grid, the cell average of a zero-order-held command, and the
/// zero-phase low-pass (Butterworth, run forward and backward) with central differences that
/// gives accelerations.
#include <Eigen/Core>
#include <span>

namespace dteach::identification {

/// Zero-phase low-pass: a 2nd-order Butterworth section run forward then backward (4th order
/// magnitude, no phase lag; -6 dB at the cut-off). The ends are padded by odd reflection over
/// 3 / cutoff seconds and the filter starts in its steady state, as MATLAB/SciPy filtfilt do.
struct FilterOptions {
  double cutoff_hz = 15.0;  ///< cut-off [Hz], > 0 and < 0.45 x the sample rate
  /// ConfigError naming the field (and the rate when given).
  void validate(double rate_hz = 0.0) const;
};

/// Filters x in place, sampled at rate_hz [Hz] (uniform). x may be any length >= 1.
void zero_phase_lowpass(Eigen::Ref<Eigen::VectorXd> x, double rate_hz, double cutoff_hz);

/// Central-difference derivative of a uniform signal (step h [s]); one-sided at the ends.
void central_difference(const Eigen::Ref<const Eigen::VectorXd>& x, double h,
                        Eigen::Ref<Eigen::VectorXd> dx);

/// Linear interpolation of the samples (t, x) at the times `tu` (t strictly increasing; tu inside
/// [t.front(), t.back()]).
void interpolate_linear(std::span<const double> t, std::span<const double> x,
                        std::span<const double> tu, std::span<double> out);

/// Average over the cell [tu - h/2, tu + h/2] of a zero-order-held signal (value x[k] from t[k]
/// until t[k + 1]; x.back() holds after t.back()), at each grid time tu. A motor torque command
/// applied at t[k] and held is what the robot's motor actually sees; averaging it over the grid
/// cell centred on the sample matches the central-difference acceleration at that sample.
void zoh_cell_average(std::span<const double> t, std::span<const double> x,
                      std::span<const double> tu, double h, std::span<double> out);

}  // namespace dteach::identification
