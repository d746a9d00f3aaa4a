# Recognizer thresholds tuned by `dteach tune` (docs/tuning.md) from labelled logs.
# The `tuning:` section records the data, split, options and exact metrics; the
# recognizer parameter loader ignores it.
recognizer:
  c1: [2.546407343179531, 2.492211241092473, 1.4869676714260278, 1.093709239547381, 0.5110012038091623, 0.697509667167392, 0.3113089543558473]  # first-peak threshold per joint [Nm]
  a: 0.46457384472411173  # second-peak scale, c2 = a * p1 [-]
  t1: 0.1  # earliest tap interval [s]
  t2: 0.3  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.5161359637936372  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.07460462488237103  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
tuning:
  schema: dteach.tune/1
  command: "dteach tune datasets/ci --prior calibration/paper-dcra.yaml -o calibration/tuned.yaml --fix t1,t2 --val 0.3 --seed 1 --fa-weight 3 --starts 4 --margin off --tune-window off"
  prior: "calibration/paper-dcra.yaml"
  status: ok
  data:
    - {file: "datasets/ci/sim.h5", sha256: 87e7d4132a5c1eb7424c3a263894e224f4478f9638cbefab78fb63d6b5f1f9a3}
  split:
    seed: 1
    val_fraction: 0.3
    train: ["datasets/ci/sim.h5:sim_000001", "datasets/ci/sim.h5:sim_000003", "datasets/ci/sim.h5:sim_000004", "datasets/ci/sim.h5:sim_000006", "datasets/ci/sim.h5:sim_000007", "datasets/ci/sim.h5:sim_000009", "datasets/ci/sim.h5:sim_000010", "datasets/ci/sim.h5:sim_000011", "datasets/ci/sim.h5:sim_000012", "datasets/ci/sim.h5:sim_000013", "datasets/ci/sim.h5:sim_000014", "datasets/ci/sim.h5:sim_000015", "datasets/ci/sim.h5:sim_000016", "datasets/ci/sim.h5:sim_000019", "datasets/ci/sim.h5:sim_000020"]
    validation: ["datasets/ci/sim.h5:sim_000000", "datasets/ci/sim.h5:sim_000002", "datasets/ci/sim.h5:sim_000005", "datasets/ci/sim.h5:sim_000008", "datasets/ci/sim.h5:sim_000017", "datasets/ci/sim.h5:sim_000018", "datasets/ci/sim.h5:sim_000021"]
  fixed: [t1, t2]
  options: {fa_weight: 3, prior_weight: 0.001, shape_weight: 0.1, starts: 4, dedup_tolerance: 0.1, max_iterations: 50, c1_factor: 4, tol: 0.15, temperatures: [0.3, 0.1, 0.03, 0.01]}
  metrics:
    train: {before: {tp: 23, fp: 0, fn: 52, precision: 1, recall: 0.30666666666666664, f1: 0.4693877551020408, fp_per_hour: 0, fa_locked: 0, duration_s: 300}, after: {tp: 71, fp: 0, fn: 4, precision: 1, recall: 0.9466666666666667, f1: 0.9726027397260273, fp_per_hour: 0, fa_locked: 0, duration_s: 300}}
    validation: {before: {tp: 11, fp: 0, fn: 19, precision: 1, recall: 0.36666666666666664, f1: 0.5365853658536585, fp_per_hour: 0, fa_locked: 0, duration_s: 140}, after: {tp: 30, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 140}}
  exact_evaluations: 8
  episodes: {total: 245, double_taps: 75, unreachable_double_taps: 0}
