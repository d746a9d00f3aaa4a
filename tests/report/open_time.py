"""Open time of `dteach report` pages in headless chromium (docs/report.md, "Decimation and size").

Usage: open_time.py [--runs N] PAGE.html... Opens each page N times (default 5) from disk, each in
a fresh profile, and prints per page its size, the median (and range) of the time the page says
it took to its first full draw of every panel (data-dteach-drawn.ms: performance.now() at that
moment, i.e. since navigation start) and of chromium's wall time (process start to DOM dump,
which includes the browser's own start-up). The pages are opened in turn (page 1, page 2, ...,
page 1, ...) so that machine load falls on all of them alike: compare pages within one run.
Not a test (timings depend on the machine); /usr/bin/python3, chromium on PATH.
"""
import html.parser
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


class Attrs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.attrs = {}

    def handle_starttag(self, tag, attrs):
        if tag in ("html", "body"):
            self.attrs.update(dict(attrs))


def open_once(path):
    profile = tempfile.mkdtemp(prefix="dteach-open-")
    try:
        t0 = time.monotonic()
        r = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--user-data-dir=" + profile, "--virtual-time-budget=30000",
             "--dump-dom", "file://" + os.path.abspath(path)],
            capture_output=True, text=True, timeout=300)
        wall = time.monotonic() - t0
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    p = Attrs()
    p.feed(r.stdout)
    drawn = json.loads(p.attrs.get("data-dteach-drawn", "null") or "null")
    errors = p.attrs.get("data-js-errors")
    return (drawn or {}).get("ms"), wall, (drawn or {}).get("pending"), errors


def main(argv):
    runs = 5
    if argv[:1] == ["--runs"]:
        runs, argv = int(argv[1]), argv[2:]
    res = {p: [] for p in argv}
    for _ in range(runs):
        for p in argv:
            res[p].append(open_once(p))
    for p in argv:
        ms = [r[0] for r in res[p] if r[0] is not None]
        wall = [r[1] for r in res[p]]
        bad = [r for r in res[p] if r[0] is None or r[2] or r[3]]
        print("%s: %.2f MB; drawn after %s ms (median of %d; %s..%s); chromium wall %.2f s "
              "(median; %.2f..%.2f)%s" % (
                  p, os.path.getsize(p) / 1e6,
                  int(statistics.median(ms)) if ms else "n/a", len(ms),
                  min(ms) if ms else "-", max(ms) if ms else "-", statistics.median(wall),
                  min(wall), max(wall),
                  "; %d run(s) not drawn / pending / with errors: %s" % (len(bad), bad) if bad else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
