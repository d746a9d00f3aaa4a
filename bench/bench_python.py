#!/usr/bin/env python3
"""dteach.recognize from Python over 1e7 samples against the C++ benchmark, in the same run.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--cxx build/bench/bench_recognizer]

The signal is bench/recognizer_bench.cpp's (1 kHz, 7 joints, sensor noise everywhere, a double tap
every 2 s and a single tap between, on joint 4 with 20 % crosstalk), so both exercise every
phase. Prints both rates [samples/s] and their ratio; the target is a ratio within 1.2 (issue 17).
A benchmark, not a test: the machine's load decides the figures.
"""
import argparse
import json
import pathlib
import subprocess
import sys
import time

import numpy as np

import dteach

DOF = 7


def signal(n):
    rng = np.random.default_rng(1)
    t = 0.001 * np.arange(n)
    ph = np.fmod(t, 2.0)
    tap = np.zeros(n)
    for c in (0.5, 0.7, 1.5):
        u = (ph - c + 0.015) / 0.03
        inside = (u > 0) & (u < 1)
        tap[inside] += 10.0 * np.sin(np.pi * u[inside])
    dq = 0.01 * (rng.random((n, DOF)) - 0.5) * 0.1
    f = (rng.random((n, DOF)) - 0.5) * 0.1 + 0.2 * tap[:, None]
    f[:, 3] += 0.8 * tap
    return t, dq, f


def python_rate(n, repeats):
    t, dq, f = signal(n)
    params = dteach.Params()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        events = dteach.recognize(t, dq, f, params)
        best = min(best, time.perf_counter() - start)
    return n / best, len(events)


def cxx_rate(exe):
    out = subprocess.run([exe, "--benchmark_filter=BM_RecognizerStep", "--benchmark_format=json",
                          "--benchmark_repetitions=3"], capture_output=True, text=True, check=True)
    runs = [b for b in json.loads(out.stdout)["benchmarks"] if b.get("run_type") == "iteration"]
    return max(b["items_per_second"] for b in runs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cxx", default="build/bench/bench_recognizer", help="the C++ benchmark binary")
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    py, events = python_rate(args.samples, args.repeats)
    print(f"python dteach.recognize: {py / 1e6:.1f} M samples/s ({args.samples:.0e} samples, {events} events, best of {args.repeats})")
    if not pathlib.Path(args.cxx).exists():
        print(f"no C++ benchmark at {args.cxx} (build it: cmake --build build --target bench_recognizer)")
        return 1
    cxx = cxx_rate(args.cxx)
    print(f"C++ Recognizer::step:    {cxx / 1e6:.1f} M samples/s (bench_recognizer, best of 3)")
    print(f"ratio C++ / Python: {cxx / py:.3f} (target <= 1.2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
