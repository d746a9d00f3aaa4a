# Committed regression baselines for tests/regression (ctest -L regression). For each recognizer
# calibration the test scores `dataset` (default ScoreOptions: tol 0.15 s) and fails when
#   F1 < f1 - 0.005   or   false activations per hour > fp_per_hour (+1e-9).
# Improvements pass; after one, re-measure and commit the new figures so they cannot be lost.
# Paths are relative to the repository root.
#
# Measured 2026-12-13 on commit 44bb143 (recognizer of c265e77, datasets/ci/signals.h5 of 48a49aa)
# with a Release build, by:
#   build/tools/dteach/dteach score datasets/ci --params calibration/paper-dcra.yaml
# which printed: TP 6 FP 0 FN 18, P 1.000 R 0.250 F1 0.400, 0.00 FP/h over 8 logs, 480 s.
# (Table 2 of the paper misses 18 of the 24 double taps, 17 as second_peak_too_small: its a = 0.99
# asks the second tap to be at least 99 % of the first; datasets/README.md describes the taps.)
baselines:
  - calibration: calibration/paper-dcra.yaml
    dataset: datasets/ci/
    f1: 0.4          # 2 P R / (P + R) with P = 6/6, R = 6/24
    fp_per_hour: 0   # 0 FP in 480 s
    fp: 0
