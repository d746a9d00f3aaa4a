# The `generalization` profile of `dteach synth signals` (issue #20): logs that test whether
# recognizer thresholds tuned on a few logs carry over to fresh ones. Use it as
#   dteach synth signals --config datasets/signals-generalization.yaml --seed S --logs N -o OUT.h5
# Every key not listed keeps the generator's default (`dteach synth signals --help`,
# libs/sim/include/dteach/sim/signals.hpp); the numbers are argued in docs/simulator.md,
# section "Signal-level generator", and datasets/signals-heldout/README.md.
# datasets/signals-heldout/ was generated from this file with seed 20000; never tune on it.
duration_s: 120
events:
  double_tap: {per_minute: 5}
  single_tap: {per_minute: 3}
  fast_double_tap: {per_minute: 1.5}   # two taps closer than t1: negatives (pseudo_double_tap)
  pseudo_double_tap: {per_minute: 1}
  push: {per_minute: 1}
  teaching: {per_minute: 1}
tap:
  duration_s: [0.015, 0.05]
  interval: {range: [0.12, 0.28]}      # genuine double taps, inside Table 2's (0.1, 0.3) s
  second_ratio: [0.4, 1.1]             # second tap 40-110 % of the first
  fast_interval: [0.05, 0.08]          # under t1 = 0.1 s by two 100 Hz samples
  # The Panda's transmission (calibration/panda.yaml): zeta = D / (2 sqrt(K B)) = 0.07 at
  # sqrt(K/B) / 2 pi = 29 Hz (joints 1-4) and 44 Hz (5-7); the link inertia raises the
  # frequency. Half to twice that damping, and 25-50 Hz (50 Hz = the 100 Hz link's Nyquist).
  resonance_hz: [25, 50]
  damping_ratio: [0.03, 0.15]
  rebound: [0.2, 0.8]                  # the default: the first rebound may pass a * p1
stop:
  ramp_s: [0.2, 0.4]
  cruise_s: [0.2, 0.6]
  stop_s: [0.3, 0.6]
  settle_s: [0.3, 0.6]
teaching:
  duration_s: [1.6, 4.0]
