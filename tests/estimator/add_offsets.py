#!/usr/bin/env python3
"""Adds per-joint standstill offsets (and optionally a slow drift) to the tau_ext columns of a
native dteach CSV log, as a real robot's contact-torque estimate carries them (issue 15: 0.3-0.9 Nm
per joint in libfranka's tau_ext_hat_filtered at rest), with Python's csv module (a writer dteach
did not write). The labels sidecar is copied beside the output. Usage:

  add_offsets.py IN.csv OUT.csv OFFSETS [DRIFT]

OFFSETS: comma-separated [Nm], one per joint; DRIFT: [Nm/s] added as DRIFT * t to every joint.
Every other cell is copied as text, so only tau_ext changes.
"""
import csv
import os
import shutil
import sys


def main():
    src, dst, offsets = sys.argv[1], sys.argv[2], [float(x) for x in sys.argv[3].split(",")]
    drift = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
    with open(src, newline="") as f:
        lines = f.read().splitlines()
    meta = [l for l in lines if l.startswith("#")]
    rows = list(csv.reader(l for l in lines if l and not l.startswith("#")))
    header, data = rows[0], rows[1:]
    cols = {name.strip(): i for i, name in enumerate(header)}
    tcol = cols["t"]
    tau = [cols["tau_ext%d" % (j + 1)] for j in range(len(offsets))]
    if "tau_ext%d" % (len(offsets) + 1) in cols:
        sys.exit("add_offsets.py: the log has more joints than offsets given")
    with open(dst, "w", newline="") as f:
        for m in meta:
            f.write(m + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in data:
            t = float(r[tcol])
            for j, c in enumerate(tau):
                r[c] = repr(float(r[c]) + offsets[j] + drift * t)
            w.writerow(r)
    labels_src = src[: -len(".csv")] + ".labels.csv"
    if os.path.exists(labels_src):
        shutil.copyfile(labels_src, dst[: -len(".csv")] + ".labels.csv")


if __name__ == "__main__":
    main()
