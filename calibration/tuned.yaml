# Recognizer thresholds tuned by `dteach tune` (docs/tuning.md) from labelled logs.
# The `tuning:` section records the data, split, options and exact metrics; the
# recognizer parameter loader ignores it.
recognizer:
  c1: [4.139111852052788, 2, 1.985529792386701, 1.5260511039896962, 0.5, 0.9249780417058834, 0.3195194270598035]  # first-peak threshold per joint [Nm]
  a: 0.4691008947781136  # second-peak scale, c2 = a * p1 [-]
  t1: 0.02  # earliest tap interval [s]
  t2: 0.36903280714120285  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.11731878705473678  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.039475230288533746  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
tuning:
  schema: dteach.tune/1
  command: "dteach tune datasets/ci --prior calibration/paper-dcra.yaml -o calibration/tuned.yaml --val 0.3 --seed 1 --fa-weight 3 --starts 4"
  prior: "calibration/paper-dcra.yaml"
  status: ok
  data:
    - {file: "datasets/ci/signals.h5", sha256: 6dde374b3566a2528a7c6f2a209de0c50d1a3d6c3a89e6fba622a7c4df7172ad}
  split:
    seed: 1
    val_fraction: 0.3
    train: ["datasets/ci/signals.h5:signals_000", "datasets/ci/signals.h5:signals_002", "datasets/ci/signals.h5:signals_003", "datasets/ci/signals.h5:signals_005", "datasets/ci/signals.h5:signals_006", "datasets/ci/signals.h5:signals_007"]
    validation: ["datasets/ci/signals.h5:signals_001", "datasets/ci/signals.h5:signals_004"]
  fixed: []
  options: {fa_weight: 3, prior_weight: 0.001, shape_weight: 0.1, starts: 4, max_iterations: 50, c1_factor: 4, tol: 0.15, temperatures: [0.3, 0.1, 0.03, 0.01]}
  metrics:
    train: {before: {tp: 5, fp: 0, fn: 13, precision: 1, recall: 0.2777777777777778, f1: 0.4347826086956522, fp_per_hour: 0, fa_locked: 0, duration_s: 360}, after: {tp: 18, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 360}}
    validation: {before: {tp: 1, fp: 0, fn: 5, precision: 1, recall: 0.16666666666666666, f1: 0.2857142857142857, fp_per_hour: 0, fa_locked: 0, duration_s: 120}, after: {tp: 6, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 120}}
  exact_evaluations: 17
  episodes: {total: 89, double_taps: 18, unreachable_double_taps: 0}
