# Recognizer thresholds tuned by `dteach tune` (docs/tuning.md) from labelled logs.
# The `tuning:` section records the data, split, options and exact metrics; the
# recognizer parameter loader ignores it.
recognizer:
  c1: [2.4705611380958983, 2.234963680799893, 1.2269408759501341, 1.1825846954675832, 1.3349910956571245, 1.843312431526202, 1.056217537014885]  # first-peak threshold per joint [Nm]
  a: 0.10000000000000002  # second-peak scale, c2 = a * p1 [-]
  t1: 0.1  # earliest tap interval [s]
  t2: 0.3  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.6108223439285133  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.4626607509921964  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
tuning:
  schema: dteach.tune/1
  command: "dteach tune datasets/ci-real --prior calibration/paper-dcra.yaml -o calibration/tuned-real.yaml --fix t1,t2 --val 0.3 --seed 1 --fa-weight 3 --starts 4 --zero-offset standstill --margin off --tune-window off"
  prior: "calibration/paper-dcra.yaml"
  status: ok
  data:
    - {file: "datasets/ci-real/sim.h5", sha256: 041d5bead52160a56fe221a40530216c3377027ab5cd22ff66281b15821244e6}
  split:
    seed: 1
    val_fraction: 0.3
    train: ["datasets/ci-real/sim.h5:sim_000001", "datasets/ci-real/sim.h5:sim_000002", "datasets/ci-real/sim.h5:sim_000003", "datasets/ci-real/sim.h5:sim_000005", "datasets/ci-real/sim.h5:sim_000006", "datasets/ci-real/sim.h5:sim_000007", "datasets/ci-real/sim.h5:sim_000008", "datasets/ci-real/sim.h5:sim_000011"]
    validation: ["datasets/ci-real/sim.h5:sim_000000", "datasets/ci-real/sim.h5:sim_000004", "datasets/ci-real/sim.h5:sim_000009", "datasets/ci-real/sim.h5:sim_000010"]
  fixed: [t1, t2]
  options: {fa_weight: 3, prior_weight: 0.001, shape_weight: 0.1, starts: 4, dedup_tolerance: 0.1, max_iterations: 50, c1_factor: 4, tol: 0.15, temperatures: [0.3, 0.1, 0.03, 0.01]}
  metrics:
    train: {before: {tp: 9, fp: 0, fn: 20, precision: 1, recall: 0.3103448275862069, f1: 0.4736842105263158, fp_per_hour: 0, fa_locked: 0, duration_s: 160}, after: {tp: 28, fp: 0, fn: 1, precision: 1, recall: 0.9655172413793104, f1: 0.9824561403508771, fp_per_hour: 0, fa_locked: 0, duration_s: 160}}
    validation: {before: {tp: 7, fp: 0, fn: 14, precision: 1, recall: 0.3333333333333333, f1: 0.5, fp_per_hour: 0, fa_locked: 0, duration_s: 80}, after: {tp: 20, fp: 1, fn: 1, precision: 0.9523809523809523, recall: 0.9523809523809523, f1: 0.9523809523809523, fp_per_hour: 45, fa_locked: 0, duration_s: 80}}
  exact_evaluations: 11
  episodes: {total: 102, double_taps: 28, unreachable_double_taps: 1}
