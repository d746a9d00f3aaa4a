#!/usr/bin/env python3
"""Write bench/README.md from Google Benchmark JSON outputs (called by `scripts/bench --table`).

usage: bench_table.py OUT.md JSON...   (scripts/bench --table; or by hand on the build-bench/bench/*.json
                                       of several runs, each program's section naming its own run)

Each bench/<name>_bench.cpp says what it measures in its opening comment paragraph, and may name
the limit its figure is compared with in a line starting "// Limit:" (continued on the following
lines of that paragraph). The table quotes medians of
the repetitions when there are any (single-iteration benchmarks: their one run), with the counters
the benchmark reports, and the machine the figures come from: figures from another machine, or
from another run, are not comparable with these.
"""
import json
import os
import platform
import re
import sys


def describe(cpp):
    """The opening comment paragraph, and the Limit: line if any, of a benchmark source."""
    what, limit = [], []
    in_limit = False
    with open(cpp, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("//"):
                break
            text = line[2:].strip()
            if text.startswith("Limit:"):
                in_limit = True
                text = text[len("Limit:"):].strip()
                if not text:
                    continue  # its text on the next lines
            if not text:
                if what or limit:
                    break
                continue
            # The Limit: line and its continuation lines end the paragraph.
            (limit if in_limit else what).append(text)
    return " ".join(what), " ".join(limit)


def cpu_model():
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def human(value, unit=""):
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(value) >= scale:
            return f"{value / scale:.3g} {prefix}{unit}".strip()
    return f"{value:.3g} {unit}".strip()


SKIP = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads",
        "iterations", "real_time", "cpu_time", "time_unit", "family_index",
        "per_family_instance_index", "aggregate_name", "aggregate_unit", "error_occurred",
        "error_message", "label"}


def rows_of(doc):
    """(name, real, cpu, unit, counters) per benchmark: the median aggregate when repeated."""
    by_name = {}
    for b in doc.get("benchmarks", []):
        if b.get("error_occurred"):
            by_name[b["run_name"]] = (b["run_name"], None, None, "", {"error": b.get("error_message", "")})
            continue
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        if b.get("run_type") == "iteration" and name in by_name:
            continue  # keep the median aggregate, which comes after the iterations
        counters = {k: v for k, v in b.items() if k not in SKIP and isinstance(v, (int, float))}
        by_name[name] = (name, b["real_time"], b["cpu_time"], b["time_unit"], counters)
    return list(by_name.values())


def main():
    if len(sys.argv) < 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    out, files = sys.argv[1], sys.argv[2:]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    lines = ["# Benchmarks", "",
             "Written by `scripts/bench --table` (do not edit by hand). Figures are medians of the",
             "repetitions on the machine below; compare ratios within one program's section (one run),",
             "not across runs or machines: this machine's speed varied by more than 2x between runs.", ""]
    context = None
    sections = []
    for path in files:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        context = context or doc.get("context", {})
        prog = os.path.splitext(os.path.basename(path))[0]
        name = re.sub(r"^bench_", "", prog)
        what, limit = describe(os.path.join(root, "bench", f"{name}_bench.cpp"))
        sec = [f"## {prog}", "", what, ""]
        if limit:
            sec += [f"Limit: {limit}", ""]
        # Programs may come from separate runs (scripts/bench NAME... then this script on all the
        # JSON files): each says when it ran and how loaded the machine was.
        ctx = doc.get("context", {})
        sec += [f"Run {ctx.get('date', '?')}, load average at start "
                f"{', '.join(f'{x:.2f}' for x in ctx.get('load_avg', [])) or '?'}.", ""]
        sec += ["| benchmark | real time | CPU time | counters |", "|---|---|---|---|"]
        for bname, real, cpu, unit, counters in rows_of(doc):
            if real is None:
                sec.append(f"| {bname} | error | | {counters['error']} |")
                continue
            cs = ", ".join(f"{k} {human(v, '/s' if k.endswith('per_second') else '')}"
                           for k, v in sorted(counters.items()))
            sec.append(f"| {bname} | {real:.4g} {unit} | {cpu:.4g} {unit} | {cs} |")
        sections += sec + [""]
    if context:
        caches = ", ".join(f"L{c['level']} {c['size'] // 1024} KiB" for c in context.get("caches", [])
                           if c.get("type") in ("Data", "Unified")) or "not reported"
        lines += [f"Machine: {context.get('num_cpus')} x {cpu_model()}, caches {caches}.", ""]
    text = "\n".join(lines + sections).rstrip() + "\n"
    tmp = out + ".tmp-bench"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
