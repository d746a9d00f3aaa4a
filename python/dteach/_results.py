"""Events as a structured array or NamedTuples, and the score result with its HTML table."""
import html
import math
from typing import NamedTuple

import numpy as np

from . import _dteach

REASONS = _dteach.REASONS

EVENT_DTYPE = np.dtype([
    ("recognized", "?"), ("reason", "U21"), ("joint", "i4"),
    ("t_start", "f8"), ("t_p1", "f8"), ("p1", "f8"), ("ratio", "f8"), ("c2", "f8"),
    ("t_p2", "f8"), ("p2", "f8"), ("t_v", "f8"), ("t_decided", "f8"),
    ("int_v", "f8"), ("int_f", "f8"),
])


class Event(NamedTuple):
    """One candidate's outcome (dteach::recognizer::Event; docs/recognizer.md). joint is 1-based
    as in labels, the CSV and JSON outputs; t_p2, p2 and t_v are NaN when there was no second
    peak."""

    recognized: bool
    reason: str       # "recognized", or why not: moving, loaded, too_early, ...
    joint: int        # receptor joint, 1-based
    t_start: float    # first sample of the first peak's excursion [s]
    t_p1: float       # time of the first peak [s]
    p1: float         # first peak |f_k| [Nm]
    ratio: float      # p1 / c1_k [-]
    c2: float         # a * p1 [Nm]
    t_p2: float       # time of the second peak [s]
    p2: float         # second peak |f_k| [Nm]
    t_v: float        # t_p2 - t_p1 [s]
    t_decided: float  # time the outcome was decided [s]
    int_v: float      # integral of ||dq|| over the s-window before t_start [deg]
    int_f: float      # integral of ||tau_ext|| over the s-window before t_start [Nm s]


def event_of(t):
    """An Event from the tuple the compiled module gives (joint 0-based there)."""
    return Event(t[0], t[1], t[2] + 1, *t[3:])


def events_array(cols):
    """The structured array of the columns the compiled module gives."""
    n = len(cols["recognized"])
    out = np.empty(n, dtype=EVENT_DTYPE)
    for name in EVENT_DTYPE.names:
        if name == "reason":
            out["reason"] = np.asarray(REASONS, dtype="U21")[cols["reason"]] if n else []
        elif name == "joint":
            out["joint"] = cols["joint"] + 1
        else:
            out[name] = cols[name]
    return out


def _fmt(v):
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return "inf" if math.isinf(v) else f"{v:.4g}"
    return str(v)


class ScoreResult:
    """dteach.score's result: `data` is the JSON document of `dteach score --json` (schema
    dteach.score/1) as a dict; the totals are attributes (precision, recall, f1, tp, fp, fn,
    fp_per_hour, joint_accuracy, latency); `brief` and `report` are the CLI's text reports."""

    def __init__(self, d):
        self.data = d["json"]
        self.brief = d["brief"]
        self.report = d["full"]
        self.warnings = list(d["warnings"])
        self.skipped = list(d["skipped"])

    total = property(lambda self: self.data["total"])
    logs = property(lambda self: self.data["logs"])
    by_state = property(lambda self: self.data["by_state"])
    tp = property(lambda self: self.total["tp"])
    fp = property(lambda self: self.total["fp"])
    fn = property(lambda self: self.total["fn"])
    precision = property(lambda self: self.total["precision"])
    recall = property(lambda self: self.total["recall"])
    f1 = property(lambda self: self.total["f1"])
    fp_per_hour = property(lambda self: self.total["fp_per_hour"])
    joint_accuracy = property(lambda self: self.total["joint_accuracy"])
    latency = property(lambda self: self.total["latency"])

    def misses(self, kind=None):
        """Every FP and FN as dicts (type fp|fn, t_s, t_end_s, joint 1-based, cause, state, plus
        file and log), in log order then time order; kind "fp" or "fn" keeps one type."""
        out = []
        for lg in self.logs:
            for m in lg["misses"]:
                if kind is None or m["type"] == kind:
                    out.append(dict(m, file=lg["file"], log=lg["log"]))
        return out

    def to_pandas(self):
        """One row per log (and no total row): the log's totals."""
        import pandas as pd

        rows = []
        for lg in self.logs:
            t = lg["total"]
            rows.append({"file": lg["file"], "log": lg["log"], "samples": lg["samples"],
                         **{k: t[k] for k in ("tp", "fp", "fn", "precision", "recall", "f1",
                                              "joint_accuracy", "fp_per_hour", "duration_s")}})
        return pd.DataFrame(rows)

    def __repr__(self):
        return f"<dteach.ScoreResult {self.brief.strip()}>"

    def _repr_html_(self):
        """A Jupyter table: the totals, one row per log, FN by reason and FP by kind."""
        keys = ("tp", "fp", "fn", "precision", "recall", "f1", "joint_accuracy", "fp_per_hour")
        head = "".join(f"<th>{k}</th>" for k in ("log",) + keys)

        def row(name, t, bold=False):
            cells = "".join(f"<td>{_fmt(t[k])}</td>" for k in keys)
            name = html.escape(name)
            return f"<tr><td>{'<b>' + name + '</b>' if bold else name}</td>{cells}</tr>"

        rows = [row(f"{lg['log']} ({lg['file']})", lg["total"]) for lg in self.logs]
        rows.append(row(f"total ({len(self.logs)} logs)", self.total, bold=True))

        def counts(title, d):
            if not d:
                return ""
            items = ", ".join(f"{html.escape(k)} {v}" for k, v in sorted(d.items()))
            return f"<p><b>{title}</b>: {items}</p>"

        return ("<div class='dteach-score'>"
                f"<p>{html.escape(self.brief.strip())}</p>"
                f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
                + counts("FN by reason", self.total["fn_by_reason"])
                + counts("FP by kind", self.total["fp_by_kind"]) + "</div>")
