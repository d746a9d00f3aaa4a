# Committed regression baselines for tests/regression (ctest -L regression). For each recognizer
# calibration the test scores `dataset` (default ScoreOptions: tol 0.15 s) and fails when
#   F1 < f1 - 0.005   or   false activations per hour > fp_per_hour (+1e-9).
# Improvements pass; after one, re-measure and commit the new figures so they cannot be lost.
# Paths are relative to the repository root.
#
# Measured 2026-12-13 on datasets/ci/sim.h5 (dteach-sim-dataset v1, scenario v3; command in
# datasets/README.md) with a Release build, by:
#   build/tools/dteach/dteach score datasets/ci --params calibration/paper-dcra.yaml
# which printed: TP 34 FP 0 FN 71, P 1.000 R 0.324 F1 0.489, 0.00 FP/h over 22 logs, 440 s.
# (Table 2's a = 0.99 loses 55 of the 71 misses as second_peak_too_small: the simulated human's
# second tap is 85-110 % of the first.)
#   build/tools/dteach/dteach score datasets/ci --params calibration/panda-sim.yaml   (a = 0.8)
# printed: TP 84 FP 0 FN 21, P 1.000 R 0.800 F1 0.889, 0.00 FP/h.
#   build/tools/dteach/dteach score datasets/ci --params calibration/tuned.yaml
# printed: TP 101 FP 0 FN 4, P 1.000 R 0.962 F1 0.981, 0.00 FP/h (tuned.yaml was fitted by
# `dteach tune` on 15 of these logs with t1/t2 held at 0.1/0.3 s: validation F1 0.537 -> 1.000;
# its command and data hash are in its `tuning:` section).
baselines:
  - calibration: calibration/paper-dcra.yaml
    dataset: datasets/ci/
    f1: 0.489        # 2 P R / (P + R) with P = 34/34, R = 34/105 (0.48921)
    fp_per_hour: 0   # 0 FP in 440 s
    fp: 0
  - calibration: calibration/panda-sim.yaml
    dataset: datasets/ci/
    f1: 0.888        # P = 84/84, R = 84/105 (0.88889)
    fp_per_hour: 0
    fp: 0
  - calibration: calibration/tuned.yaml
    dataset: datasets/ci/
    f1: 0.980        # P = 101/101, R = 101/105 (0.98095)
    fp_per_hour: 0
    fp: 0
# --- Held-out generalization set (issue #20): datasets/signals-heldout/ (4 logs of the
# `generalization` profile, seed 20000; command in its README; never tuned on). Measured
# 2026-12-17 with a Release build by
#   build/tools/dteach/dteach score datasets/signals-heldout/ --params calibration/paper-dcra.yaml
# which printed: TP 11 FP 0 FN 29, P 1.000 R 0.275 F1 0.431, 0.00 FP/h over 4 logs, 480 s
# (second taps of 40-110 % of the first are mostly below a = 0.99), and with
# calibration/tuned.yaml: TP 33 FP 0 FN 7, P 1.000 R 0.825 F1 0.904, 0.00 FP/h.
  - calibration: calibration/paper-dcra.yaml
    dataset: datasets/signals-heldout/
    f1: 0.431        # P = 11/11, R = 11/40 (0.43137)
    fp_per_hour: 0   # 0 FP in 480 s
    fp: 0
  - calibration: calibration/tuned.yaml
    dataset: datasets/signals-heldout/
    f1: 0.904        # P = 33/33, R = 33/40 (0.90411)
    fp_per_hour: 0
    fp: 0
# Issue #20's target, decay mode (docs/tuning.md): calibration/tuned-signals-decay.yaml was tuned
# on 8 logs of the same profile, never on these, by
#   dteach synth signals --config datasets/signals-generalization.yaml --seed 1 --logs 8 -o /tmp/rd/train8.h5
#   dteach tune /tmp/rd/train8.h5 --prior calibration/paper-dcra.yaml --fix t1,t2 --seed 1 \
#     --c2-mode decay -o calibration/tuned-signals-decay.yaml
# and scored 2026-12-17: TP 39 FP 0 FN 1, P 1.000 R 0.975 F1 0.987, 0.00 FP/h.
  - calibration: calibration/tuned-signals-decay.yaml
    dataset: datasets/signals-heldout/
    f1: 0.987        # P = 39/39, R = 39/40 (0.98734)
    fp_per_hour: 0
    fp: 0

# The realistic CI dataset, datasets/ci-real/sim.h5 (dteach-sim-dataset v1 on scenario v3 with
# `--realism panda`; command in datasets/README.md): the same generator with the shipped realism
# profile (model error, 0.3-0.9 Nm tau_ext offsets with drift, a low-passed estimate, encoders).
# Each entry is scored with the offset removal in `zero_offset` (ScoreOptions::offset), as
#   build/tools/dteach/dteach score datasets/ci-real --params CAL --zero-offset standstill
# Measured 2026-12-17 with a Release build:
#   paper-dcra.yaml:  TP 16 FP 0 FN 34, P 1.000 R 0.320 F1 0.485, 0.00 FP/h over 12 logs, 240 s
#   panda-sim.yaml:   TP 38 FP 0 FN 12, P 1.000 R 0.760 F1 0.864, 0.00 FP/h
#   tuned.yaml:       TP 45 FP 0 FN 5,  P 1.000 R 0.900 F1 0.947, 0.00 FP/h
#     (without --zero-offset: TP 0 FP 0 FN 50: the offsets keep the zero-force integral above
#     its e_f of 0.075 Nm s, every double tap is rejected `loaded`; not a baseline, F1 0 guards
#     nothing)
#   tuned-real.yaml:  TP 48 FP 1 FN 2,  P 0.980 R 0.960 F1 0.970, 15.00 FP/h (1 FP in 240 s;
#     fitted by `dteach tune` on 8 of these logs with --zero-offset standstill, its command and
#     data hash in its `tuning:` section)
realistic:
  - calibration: calibration/paper-dcra.yaml
    dataset: datasets/ci-real/
    zero_offset: standstill
    f1: 0.484        # P = 16/16, R = 16/50 (0.48485)
    fp_per_hour: 0
    fp: 0
  - calibration: calibration/panda-sim.yaml
    dataset: datasets/ci-real/
    zero_offset: standstill
    f1: 0.863        # P = 38/38, R = 38/50 (0.86364)
    fp_per_hour: 0
    fp: 0
  - calibration: calibration/tuned.yaml
    dataset: datasets/ci-real/
    zero_offset: standstill
    f1: 0.947        # P = 45/45, R = 45/50 (0.94737)
    fp_per_hour: 0
    fp: 0
  - calibration: calibration/tuned-real.yaml
    dataset: datasets/ci-real/
    zero_offset: standstill
    f1: 0.969        # P = 48/49, R = 48/50 (0.96970)
    fp_per_hour: 15  # 1 FP in 240 s
    fp: 1
