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
    """Best rates of `repeats` calls [samples/s]: by the calling thread's CPU time (the recognizer
    runs in it, GIL released) and by the wall clock."""
    t, dq, f = signal(n)
    params = dteach.Params()
    cpu = wall = float("inf")
    for _ in range(repeats):
        c0, w0 = time.thread_time(), time.perf_counter()
        events = dteach.recognize(t, dq, f, params)
        cpu = min(cpu, time.thread_time() - c0)
        wall = min(wall, time.perf_counter() - w0)
    return n / cpu, n / wall, len(events)


def cxx_rate(exe):
    """Best rates of Google Benchmark's repetitions [samples/s]: items_per_second (CPU time, as
    Google Benchmark counts it) and items over the iterations' real time."""
    out = subprocess.run([exe, "--benchmark_filter=BM_RecognizerBlock$", "--benchmark_format=json",
                          "--benchmark_repetitions=3"], capture_output=True, text=True, check=True)
    runs = [b for b in json.loads(out.stdout)["benchmarks"] if b.get("run_type") == "iteration"]
    cpu = max(b["items_per_second"] for b in runs)
    # real_time is per iteration in the run's time unit (ms); items per iteration = cpu rate x cpu_time.
    wall = max(b["items_per_second"] * b["cpu_time"] / b["real_time"] for b in runs)
    return cpu, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cxx", default="build/bench/bench_recognizer", help="the C++ benchmark binary")
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if not pathlib.Path(args.cxx).exists():
        print(f"no C++ benchmark at {args.cxx} (build it: cmake -DDTEACH_BUILD_BENCH=ON, "
              "cmake --build build --target bench_recognizer)")
        return 1
    cxx_cpu, cxx_wall = cxx_rate(args.cxx)
    py_cpu, py_wall, events = python_rate(args.samples, args.repeats)
    print(f"python dteach.recognize:    {py_cpu / 1e6:.1f} M samples/s CPU, {py_wall / 1e6:.1f} M/s wall "
          f"({args.samples:.0e} samples, {events} events, best of {args.repeats})")
    print(f"C++ Recognizer::step_block: {cxx_cpu / 1e6:.1f} M samples/s CPU, {cxx_wall / 1e6:.1f} M/s wall "
          "(bench_recognizer, best of 3)")
    # CPU time is the figure that does not depend on what else the machine runs.
    print(f"ratio C++ / Python: {cxx_cpu / py_cpu:.3f} by CPU time, {cxx_wall / py_wall:.3f} by wall "
          "time (target <= 1.2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
