// Randomized simulated datasets: the options' validation (dataset.hpp).
#include <cmath>
#include <string>
#include <string_view>

#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/sim/dataset.hpp"
#include "text.hpp"

namespace dteach::sim {

namespace {

using detail::show;

/// A drawn range: finite, lo <= hi, both within [lo, hi] (the rule of every Range option).
void check_range(const Validator& v, std::string_view f, const Range& r, double lo, double hi,
                 std::string_view unit) {
  if (!(std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo <= r.hi && r.lo >= lo && r.hi <= hi)) {
    v.fail(f, show(r),
           "must be a range lo <= hi within [" + format_shortest(lo) + ", " + format_shortest(hi) + "]" +
               (unit.empty() ? "" : " " + std::string(unit)));
  }
}

}  // namespace

void DatasetOptions::validate() const {
  const Validator v("dataset option");
  hdf5.validate();
  const auto range = [&v](std::string_view f, const Range& r, double lo, double hi,
                          std::string_view unit = "") { check_range(v, f, r, lo, hi, unit); };
  if (count < 1 || count > 1000000) v.fail("count", std::to_string(count), "must be in 1..1000000");
  if (!Validator::within(duration_s, at_least(5.0), at_most(3600.0)))
    v.fail("duration_s", duration_s, "must be in [5, 3600] s");
  if (threads < 1 || threads > 256) v.fail("threads", std::to_string(threads), "must be in 1..256");
  if (!(std::isfinite(log_hz) && log_hz > 0.0 && log_hz <= 1000.0 &&
        std::abs(1000.0 / log_hz - std::round(1000.0 / log_hz)) < 1e-9))
    v.fail("log_hz", log_hz, "must divide the 1000 Hz control rate");
  if (name.empty() || name.find_first_of("/ \t\n") != std::string::npos)
    v.fail("name", "'" + name + "'", "must be non-empty without '/' or spaces");
  v.in_range("pose_margin", pose_margin, at_least(0.0), below(0.5));
  range("lead_in_s", lead_in_s, 0.2, 60.0, "s");
  range("gap_s", gap_s, 0.3, 60.0, "s");
  range("tap_s", tap_s, 0.005, 0.2, "s");
  if (tap_s.lo <= 0.0) v.fail("tap_s", show(tap_s), "must be > 0");
  range("tap_strength", tap_strength, 0.0, 100.0);
  range("tap_peak_n", tap_peak_n, 0.0, 500.0, "N");
  range("interval.range", interval.range, 0.0, 2.0, "s");
  v.in_range("second_duration_jitter", second_duration_jitter, at_least(0.0), below(1.0));
  const double widest = tap_s.hi * (1.0 + 0.5 * second_duration_jitter);
  if (interval.range.lo < widest) {
    v.fail("interval.range", show(interval.range),
           "lo must be >= " + format_shortest(widest) +
               " s (tap_s.hi x (1 + second_duration_jitter / 2)): the "
               "taps must not overlap");
  }
  if (interval.shape == IntervalShape::normal) {
    v.positive("interval.stddev", interval.stddev);
    if (!(interval.mean >= interval.range.lo && interval.mean <= interval.range.hi))
      v.fail("interval.mean", interval.mean,
             "must be inside interval.range " + show(interval.range));
  }
  range("second_ratio", second_ratio, 0.0, 5.0);
  // A second tap of no force leaves a single tap labelled a double tap.
  if (second_ratio.lo <= 0.0) v.fail("second_ratio", show(second_ratio), "must be > 0");
  range("push_peak_n", push_peak_n, 0.0, 500.0, "N");
  range("push_ramp_s", push_ramp_s, 0.0, 10.0, "s");
  range("push_plateau_s", push_plateau_s, 0.0, 60.0, "s");
  range("teach_distance_m", teach_distance_m, 0.0, 0.5, "m");
  range("teach_segment_s", teach_segment_s, 0.2, 30.0, "s");
  if (teach_segment_s.lo <= 0.0) v.fail("teach_segment_s", show(teach_segment_s), "must be > 0");
  if (teach_max_reversals < 0 || teach_max_reversals > 2)
    v.fail("teach_max_reversals", std::to_string(teach_max_reversals), "must be in 0..2");
  range("reversal_s", reversal_s, 0.05, 2.0, "s");
  range("reversal_amplitude_m", reversal_amplitude_m, 0.0, 0.2, "m");
  v.non_negative("locked.double_tap", locked.double_tap);
  v.non_negative("locked.single_tap", locked.single_tap);
  v.non_negative("locked.push", locked.push);
  v.non_negative("locked.squeeze", locked.squeeze);
  v.non_negative("locked.collision", locked.collision);
  if (!(locked.double_tap + locked.single_tap + locked.push + locked.squeeze > 0.0))
    v.fail("locked", "all weights 0", "double_tap, single_tap, push or squeeze needs a weight > 0");
  v.non_negative("force_free.double_tap", force_free.double_tap);
  v.non_negative("force_free.single_tap", force_free.single_tap);
  v.non_negative("force_free.teaching", force_free.teaching);
  v.non_negative("force_free.release", force_free.release);
  if (!(force_free.double_tap + force_free.single_tap + force_free.teaching + force_free.release >
        0.0))
    v.fail("force_free", "all weights 0", "some weight must be > 0");
  range("torque_noise_scale", torque_noise_scale, 0.0, 100.0);
  range("encoder_resolution", encoder_resolution, 0.0, 0.01, "rad");
  range("velocity_noise", velocity_noise, 0.0, 1.0, "rad/s");
  if (!(p_static_estimator >= 0.0 && p_mismatched_observer >= 0.0 &&
        p_static_estimator + p_mismatched_observer <= 1.0))
    v.fail("p_static_estimator + p_mismatched_observer",
           p_static_estimator + p_mismatched_observer, "each must be >= 0 and their sum <= 1");
  range("inertia_scale", inertia_scale, 0.1, 10.0);
  range("mismatched_gain", mismatched_gain, 1.0, 1000.0, "1/s");
  realism.validate();
}

}  // namespace dteach::sim
