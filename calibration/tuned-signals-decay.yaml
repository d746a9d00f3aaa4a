# Recognizer thresholds tuned by `dteach tune` (docs/tuning.md) from labelled logs.
# The `tuning:` section records the data, split, options and exact metrics; the
# recognizer parameter loader ignores it.
# Safe margin: distance to the nearest value at which the exact training result gets
# worse, the other thresholds held (docs/tuning.md, "Safe margin"):
#   c1[1] 2.83673 Nm: none down to 2 Nm, none up to 32 Nm (below lets more through)
#   c1[2] 2.9975 Nm: none down to 2 Nm, 1.72118 Nm above (below lets more through)
#   c1[3] 1.75873 Nm: none down to 1 Nm, none up to 16 Nm (below lets more through)
#   c1[4] 1.45365 Nm: none down to 1 Nm, none up to 16 Nm (below lets more through)
#   c1[5] 1.4042 Nm: 0.83458 Nm below, none up to 8 Nm (below lets more through)
#   c1[6] 0.591966 Nm: none down to 0.5 Nm, none up to 8 Nm (below lets more through)
#   c1[7] 0.542609 Nm: none down to 0.25 Nm, none up to 4 Nm (below lets more through)
#   a 1.5: 0.0287828 below, none up to 1.5 (below lets more through)
#   e_v 0.677002 deg: 0.414522 deg below, none up to 20 deg (above lets more through)
#   e_f 0.0468939 Nm s: 0.0164081 Nm s below, none up to 20 Nm s (above lets more through)
#   a_min/a 0.228814: 0.072239 below, 0.0309528 above (below lets more through)
#   dip 1: 0.45 below, none up to 1 (above lets more through)
#   s 0.1 s: 0.05 s below, none up to 0.2 s (below lets more through)
recognizer:
  c1: [2.8367328142173576, 2.997503762269543, 1.7587342969190307, 1.453647074691986, 1.4041998412851568, 0.5919660421641194, 0.5426092560069288]  # first-peak threshold per joint [Nm]
  a: 1.5  # second-peak scale, c2 = a * p1 [-]
  t1: 0.1  # earliest tap interval [s]
  t2: 0.3  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.6770022854588917  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.046893935352871556  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
  c2_mode: decay  # second threshold: constant (c2 = a p1, the paper's) or decay
  a_min: 0.34322058767543967  # decay: c2 = p1 max(a_min, a exp(-t_v / tau_r)) [-]
  tau_r: 0.07792207792207792  # decay: ringing time constant [s]
tuning:
  schema: dteach.tune/1
  command: "dteach tune /tmp/rd/train8.h5 --prior calibration/paper-dcra.yaml -o calibration/tuned-signals-decay.yaml --fix t1,t2 --val 0.3 --seed 1 --fa-weight 3 --starts 4 --c2-mode decay"
  prior: "calibration/paper-dcra.yaml"
  status: ok
  data:
    - {file: "/tmp/rd/train8.h5", sha256: 2590fecba128e38c0194def7126f098feeb74ae298d4d1878d33449e00493d94}
  split:
    seed: 1
    val_fraction: 0.3
    train: ["/tmp/rd/train8.h5:signals_000", "/tmp/rd/train8.h5:signals_002", "/tmp/rd/train8.h5:signals_003", "/tmp/rd/train8.h5:signals_005", "/tmp/rd/train8.h5:signals_006", "/tmp/rd/train8.h5:signals_007"]
    validation: ["/tmp/rd/train8.h5:signals_001", "/tmp/rd/train8.h5:signals_004"]
  fixed: [t1, t2]
  options: {fa_weight: 3, prior_weight: 0.001, shape_weight: 0.1, starts: 4, dedup_tolerance: 0.1, max_iterations: 50, c1_factor: 4, tol: 0.15, temperatures: [0.3, 0.1, 0.03, 0.01], tune_window: true, dip_range: [0.3, 1], dip_step: 0.05, s_range: [0.05, 0.2]}
  metrics:
    train: {before: {tp: 52, fp: 0, fn: 8, precision: 1, recall: 0.8666666666666667, f1: 0.9285714285714286, fp_per_hour: 0, fa_locked: 0, duration_s: 720}, after: {tp: 60, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 720}}
    validation: {before: {tp: 19, fp: 0, fn: 1, precision: 1, recall: 0.95, f1: 0.9743589743589743, fp_per_hour: 0, fa_locked: 0, duration_s: 240}, after: {tp: 20, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 240}}
  exact_evaluations: 11
  window:
    exact_evaluations: 239
    train_before: {tp: 60, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 720}
  margin:
    fraction: 0.75
    rounds: 3
    exact_evaluations: 683
    train_before: {tp: 60, fp: 0, fn: 0, precision: 1, recall: 1, f1: 1, fp_per_hour: 0, fa_locked: 0, duration_s: 720}
    thresholds:
      - {name: "c1[1]", before: 2.8367328142173576, value: 2.8367328142173576, fails_below: null, fails_above: null, margin_below: null, margin_above: null}
      - {name: "c1[2]", before: 2.997503762269543, value: 2.997503762269543, fails_below: null, fails_above: 4.7186836031215265, margin_below: null, margin_above: 1.7211798408519834}
      - {name: "c1[3]", before: 1.7587342969190307, value: 1.7587342969190307, fails_below: null, fails_above: null, margin_below: null, margin_above: null}
      - {name: "c1[4]", before: 1.453647074691986, value: 1.453647074691986, fails_below: null, fails_above: null, margin_below: null, margin_above: null}
      - {name: "c1[5]", before: 1.4041998412851568, value: 1.4041998412851568, fails_below: 0.569619438214905, fails_above: null, margin_below: 0.8345804030702518, margin_above: null}
      - {name: "c1[6]", before: 0.5919660421641194, value: 0.5919660421641194, fails_below: null, fails_above: null, margin_below: null, margin_above: null}
      - {name: "c1[7]", before: 0.5426092560069288, value: 0.5426092560069288, fails_below: null, fails_above: null, margin_below: null, margin_above: null}
      - {name: "a", before: 1.5, value: 1.5, fails_below: 1.471217233443774, fails_above: null, margin_below: 0.028782766556225914, margin_above: null}
      - {name: "e_v", before: 0.6770022854588917, value: 0.6770022854588917, fails_below: 0.2624799370353077, fails_above: null, margin_below: 0.41452234842358404, margin_above: null}
      - {name: "e_f", before: 0.046893935352871556, value: 0.046893935352871556, fails_below: 0.03048587180901708, fails_above: null, margin_below: 0.016408063543854476, margin_above: null}
      - {name: "a_min/a", before: 0.20600660782711186, value: 0.22881372511695977, fails_below: 0.15657470512168672, fails_above: 0.2597665245546914, margin_below: 0.07223901999527305, margin_above: 0.030952799437731632}
      - {name: "dip", before: 1, value: 1, fails_below: 0.55, fails_above: null, margin_below: 0.44999999999999996, margin_above: null}
      - {name: "s", before: 0.1, value: 0.1, fails_below: 0.05, fails_above: null, margin_below: 0.05, margin_above: null}
  episodes: {total: 491, double_taps: 60, unreachable_double_taps: 0}
