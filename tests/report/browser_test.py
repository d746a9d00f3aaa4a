"""`dteach report` pages in a real headless browser (Debian's chromium).

Usage: browser_test.py DTEACH SOURCE_DIR OUT_DIR. Exit 0 pass, 1 fail, 77 skipped (chromium
absent, or a build without uPlot), with the reason on stdout.

For each page: no JavaScript error (the page's window.onerror hook writes them into the DOM as
data-js-errors), every log drawn with the panels, series and candidate markers the page's data
and `dteach recognize --json` say it must have (read from the page's data-dteach-drawn
attribute through --dump-dom), and a screenshot that is not blank (a PNG of the right size
with hundreds of distinct pixel rows where a blank page has a few). On a 1 kHz log, the lazy
full-resolution windows: the page zoomed (its '#zoom=' hook) onto 1 s around a candidate shows
every sample of the log in that second (counted in `dteach convert --plain`'s CSV), where the
envelope alone has a few rows.
"""
import html.parser
import itertools
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

DTEACH, SRC, OUT = sys.argv[1], sys.argv[2], sys.argv[3]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if not CHROMIUM:
    print("SKIP: chromium not found (scripts/setup installs Debian's chromium)")
    sys.exit(77)
os.makedirs(OUT, exist_ok=True)
failures = []


def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


def run(*args, ok=True):
    r = subprocess.run([DTEACH, *args], capture_output=True, text=True)
    if ok and r.returncode != 0:
        print("FAIL: dteach " + " ".join(args) + ": exit " + str(r.returncode) + "\n" + r.stderr)
        sys.exit(1)
    return r


def chromium(url, *extra):
    profile = tempfile.mkdtemp(prefix="dteach-chromium-")
    try:
        r = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--user-data-dir=" + profile, "--virtual-time-budget=2000",
             *extra, url],
            capture_output=True, text=True, timeout=120)
        return r
    finally:
        shutil.rmtree(profile, ignore_errors=True)


class Attrs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.attrs = {}

    def handle_starttag(self, tag, attrs):
        if tag in ("html", "body"):
            self.attrs.update(dict(attrs))


def png_rows(path):
    """(width, height, distinct scanlines) of a PNG: its image data inflated, split into rows
    (filter byte + pixels). A blank page's rows are all alike (a few distinct ones); a page of
    plots has hundreds."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width, height, bpp = 8, b"", 0, 0, 4
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            bpp = {2: 3, 6: 4, 0: 1, 4: 2}.get(color, 4) * depth // 8
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = 1 + width * bpp
    rows = {raw[i:i + stride] for i in range(0, len(raw), stride)}
    return width, height, len(rows)


def page(name, args, expect_logs, draw_all=True, shot=None, zoom=None):
    html_file = os.path.join(OUT, name + ".html")
    r = run("report", *args, "-o", html_file, "--force", ok=False)
    if r.returncode == 2 and "built without uPlot" in r.stderr:
        print("SKIP: " + r.stderr.strip())
        sys.exit(77)
    if r.returncode != 0:
        print("FAIL: dteach report: " + r.stderr)
        sys.exit(1)
    data_text = open(html_file, encoding="utf-8").read()
    start = data_text.index('<script id="dteach-data" type="application/json">') + 49
    data = json.loads(data_text[start:data_text.index("</script>", start)])
    extra = ["--dump-dom"]
    if shot:
        extra += ["--screenshot=" + shot, "--window-size=1400,1800", "--hide-scrollbars"]
    anchor = "&".join((["draw-all"] if draw_all else []) + ([zoom] if zoom else []))
    dom = chromium("file://" + os.path.abspath(html_file) + ("#" + anchor if anchor else ""),
                   *extra)
    p = Attrs()
    p.feed(dom.stdout)
    check("data-js-errors" not in p.attrs,
          name + ": no JavaScript error (" + p.attrs.get("data-js-errors", "none") + ")")
    drawn = json.loads(p.attrs.get("data-dteach-drawn", "null") or "null")
    check(drawn is not None, name + ": the page published what it drew")
    if drawn is None:
        return data
    check(drawn["errors"] == [], name + ": no error recorded by the page")
    print("%s: published after %s ms" % (name, drawn.get("ms")))
    if draw_all:
        check(drawn["pending"] == 0 and len(drawn["logs"]) == expect_logs,
              name + ": %d logs drawn, %d pending (expected %d, 0)" %
              (len(drawn["logs"]), drawn["pending"], expect_logs))
    else:  # drawn as they scroll into view: the first ones now, the rest pending
        check(len(drawn["logs"]) >= 1 and len(drawn["logs"]) + drawn["pending"] == expect_logs,
              name + ": %d logs drawn, %d pending (expected >= 1, %d in all)" %
              (len(drawn["logs"]), drawn["pending"], expect_logs))
    for d in drawn["logs"]:
        L = data["logs"][d["id"]]
        # Panels: ||dq||, ||tau_ext||, tau_ext, activation, states/labels, range selector;
        # series: 2 + 2 + dof + 1 + 1 + 1.
        ok = d["charts"] == 6 and d["series"] == 7 + L["dof"] and d["markers"] == len(L["events"])
        if not ok or d["id"] == 0:
            check(ok, "%s log %s: %d panels, %d series, %d markers (expected 6, %d, %d)" %
                  (name, L["log"], d["charts"], d["series"], d["markers"], 7 + L["dof"],
                   len(L["events"])))
    data["drawn"] = drawn
    return data


# 1. The Section III.C scenario: 8 candidates, as `dteach recognize` lists them independently.
sc = os.path.join(OUT, "sc.h5")
run("synth", "scenario", os.path.join(SRC, "datasets/scenarios/paper-section3c.yaml"), "--seed",
    "1", "-o", sc, "--force")
params = os.path.join(SRC, "calibration/paper-dcra.yaml")
events = json.loads(run("recognize", sc, "--params", params, "--json", "-").stdout)
n_events = sum(len(g["events"]) for g in events["logs"])
shot = os.path.join(OUT, "section3c.png")
if os.path.exists(shot):
    os.remove(shot)
data = page("section3c", [sc, "--params", params], 1, shot=shot)
check(len(data["logs"][0]["events"]) == n_events == 8,
      "section3c: the page holds the %d candidates dteach recognize lists (8 in docs/simulator.md)"
      % n_events)
reasons = sorted(e["reason"] for e in data["logs"][0]["events"] if e["outcome"] == "rejected")
check(reasons == ["moving", "moving", "timeout"], "section3c: rejected by reason " + str(reasons))
check(os.path.exists(shot), "screenshot written")
if os.path.exists(shot):
    w, h, distinct = png_rows(shot)
    check((w, h) == (1400, 1800), "screenshot is 1400x1800 (%dx%d)" % (w, h))
    check(distinct > 200, "screenshot not blank: %d distinct pixel rows of %d" % (distinct, h))

# 2. The shipped dataset, 22 logs, as a viewer opens it: the panels in view are drawn at once,
# the others when scrolled to.
ci = os.path.join(SRC, "datasets/ci")
data = page("ci", [ci], 22, draw_all=False)
listed = sum(len(g["events"]) for g in json.loads(run("recognize", ci, "--json", "-").stdout)["logs"])
held = sum(len(L["events"]) for L in data["logs"])
check(held == listed, "ci: the page holds the %d candidates dteach recognize lists (%d)" % (held, listed))

# 3. One minute at 1 kHz: 30 samples a pixel column, so the envelope has ~67 rows a second; the
# windows around the candidates hold every sample, packed, and the page inflates one only when
# a view needs it.
sig = os.path.join(OUT, "sig.h5")
run("synth", "signals", "--seed", "1", "--duration", "60", "--rate", "1000", "-o", sig, "--force")
csv = os.path.join(OUT, "csv", "sig.csv")
os.makedirs(os.path.dirname(csv), exist_ok=True)
run("convert", sig, "-o", csv, "--plain", "--force")
times = [float(line.split(",", 1)[0]) for line in open(csv).readlines()[1:]]
html_file = os.path.join(OUT, "sig.html")
run("report", sig, "-o", html_file, "--force")
text = open(html_file, encoding="utf-8").read()
start = text.index('<script id="dteach-data" type="application/json">') + 49
L = json.loads(text[start:text.index("</script>", start)])["logs"][0]
check(len(L["events"]) >= 1 and len(L["sig"]["windows"]) >= 1,
      "sig: %d candidates, %d windows" % (len(L["events"]), len(L["sig"]["windows"])))
p1 = L["events"][0]["t_p1"]
t0, t1 = round(p1 - 0.4995, 4), round(p1 + 0.5005, 4)  # between samples: no tie at the ends
expect = sum(1 for x in times if t0 <= x <= t1)
envelope = sum(1 for ticks in itertools.accumulate(L["sig"]["dt"])
               if t0 <= L["sig"]["t0"] + ticks * 10 ** -L["sig"]["t_decimals"] <= t1)
data = page("sig", [sig], 1, zoom="zoom=0,%s,%s" % (t0, t1))
z = data["drawn"] and data["drawn"].get("zoom")
check(bool(z) and z.get("windows", 0) >= 1 and z.get("rows") == expect == 1000,
      "sig zoomed onto [%s, %s] s: %s rows drawn in view, the log has %d samples there "
      "(the envelope alone: %d rows)" % (t0, t1, z and z.get("rows"), expect, envelope))

# 4. A log whose name holds "<!--" and then "<script": in the data block that left the block's end
# tag unrecognized, so the page's own scripts became data and it stayed blank without an error.
odd = os.path.join(OUT, "odd")
os.makedirs(odd, exist_ok=True)
odd_csv = os.path.join(odd, "<!--<script>x.csv")
shutil.copyfile(csv, odd_csv)
data = page("odd-name", [odd_csv], 1)
check(data["logs"][0]["log"] == "<!--<script>x", "odd-name: the log's name is kept as it is")

print("%d failure(s)" % len(failures))
sys.exit(1 if failures else 0)
