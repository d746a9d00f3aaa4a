"""dteach from Python: joint logs as numpy arrays, the double-tap recognizer, scoring, contact-torque
estimation, the simulator, tuning and identification, all running dteach's C++ libraries
(docs/python.md). Errors are dteach.InputError / ConfigError / IoError (all dteach.Error, a
ValueError) with the message the command line prints."""
import json
import numbers
import os
import warnings

import numpy as np

from . import _dteach
from ._dteach import (ConfigError, Error, InputError, IoError, Model, Params, ParamSets,
                      check_sanity, column_preset_text, column_presets, estimate, list_logs,
                      read_log, read_logs, write_log)
from ._logs import LABEL_DTYPE, LABEL_KINDS, STATE_NAMES, Label, Log
from ._results import EVENT_DTYPE, REASONS, Event, ScoreResult, event_of, events_array

__version__ = _dteach.__version__

__all__ = [
    "ConfigError", "Error", "InputError", "IoError", "Model", "Params", "ParamSets", "Log", "Label",
    "Event", "Recognizer", "ScoreResult", "read_log", "read_logs", "list_logs", "write_log",
    "check_sanity", "column_presets", "column_preset_text", "recognize", "score", "estimate",
    "simulate", "tune", "identify", "STATE_NAMES", "LABEL_KINDS", "REASONS", "EVENT_DTYPE",
    "LABEL_DTYPE",
]


def recognize(t, dq=None, tau_ext=None, params=None, min_dt_hint=1e-4, allow_nan=False):
    """Every double-tap candidate's outcome as a structured array (EVENT_DTYPE; joint 1-based).

    recognize(log, params) runs over a dteach.Log as `dteach recognize` does (window sized from
    the log's nominal rate); params may be a dteach.ParamSets (a calibration's per-state sets):
    each candidate is then decided by the set of the state it began in, from the log's state
    channel (a log without one: the locked set alone, with a UserWarning). recognize(t, dq,
    tau_ext, params) runs over arrays: t (n,) [s], dq (n, dof) [rad/s], tau_ext (n, dof) [Nm];
    C-contiguous float64 arrays are read in place (no copy), others of real numbers are converted
    once (datetime64, timedelta64, complex and bool arrays are a TypeError: give seconds).
    min_dt_hint [s] sizes the s-window (docs/recognizer.md). Arrays are held to the readers'
    rules: times finite and strictly increasing, and no NaN/Inf in dq or tau_ext unless
    allow_nan=True (such samples are then skipped, as `--allow-nan` does); a dteach.InputError
    names the first offending element otherwise. The GIL is released while the recognizer runs."""
    if isinstance(t, Log):
        if allow_nan:
            raise TypeError("recognize(log, params): allow_nan is the reader's "
                            "(read_log(path, allow_nan=True)); a Log holds what it accepted")
        if min_dt_hint != 1e-4:
            raise TypeError("recognize(log, params): the window is sized from the log's nominal "
                            "rate; min_dt_hint is for arrays")
        if dq is not None and params is None and isinstance(dq, (Params, ParamSets)):
            params = dq
        elif dq is not None or tau_ext is not None:
            raise TypeError("recognize(log, params): a Log carries its own dq and tau_ext")
        cols = _dteach._recognize_log(t, params)
        if isinstance(params, ParamSets) and params.per_state and not cols["_per_state"]:
            warnings.warn(f"per-state sets: log '{t.name}' has no state channel; it is recognized "
                          "with the locked set alone", UserWarning, stacklevel=2)
        return events_array(cols)
    if dq is None or tau_ext is None:
        raise TypeError("recognize(t, dq, tau_ext, params) or recognize(log, params)")
    if isinstance(params, ParamSets):
        if params.per_state:
            raise TypeError("recognize(t, dq, tau_ext, sets): per-state sets need the log's state "
                            "channel: recognize(log, sets) with a dteach.Log")
        params = params.locked
    return events_array(_dteach._recognize_arrays(t, dq, tau_ext, params, min_dt_hint, allow_nan))


class Recognizer:
    """The streaming recognizer for live use: step() one sample at a time, feed() a block.
    Identical input gives identical events whatever the block sizes. One object may be shared by
    threads: each call (step, feed, reset, the counts) is whole, one at a time."""

    def __init__(self, params=None, dof=7, min_dt_hint=1e-4):
        # Checked here: a float or an int past C's range would get pybind11's "incompatible
        # function arguments", which names neither the argument nor the value.
        if isinstance(dof, bool) or not isinstance(dof, numbers.Integral):
            raise TypeError(f"Recognizer dof = {dof!r}: expected a whole number of joints")
        if not 1 <= dof <= 16:
            raise ConfigError(f"Recognizer dof = {dof}: expected 1 to 16 joints")
        if isinstance(min_dt_hint, bool) or not isinstance(min_dt_hint, numbers.Real):
            raise TypeError(f"Recognizer min_dt_hint = {min_dt_hint!r}: expected a number [s]")
        self._r = _dteach._Recognizer(params if params is not None else Params(), int(dof),
                                      float(min_dt_hint))

    def step(self, t, dq, tau_ext):
        """One sample: t [s], dq [rad/s] and tau_ext [Nm] with dof values each. Returns the Event
        decided at this sample, or None."""
        e = self._r.step(t, dq, tau_ext)
        return None if e is None else event_of(e)

    def feed(self, t, dq, tau_ext):
        """A block of samples (arrays as for recognize()); the events decided in it."""
        return events_array(self._r.feed(t, dq, tau_ext))

    def reset(self):
        """Back to the initial state (empty window)."""
        self._r.reset()

    params = property(lambda self: self._r.params)
    dof = property(lambda self: self._r.dof)
    samples = property(lambda self: self._r.samples, doc="samples stepped so far")
    skipped = property(lambda self: self._r.skipped, doc="non-finite or non-increasing samples ignored")


def score(logs, params=None, tol=0.15, columns=None, allow_nan=False, keep_going=False, *,
          progress=None, threads="auto"):
    """Runs the recognizer over labelled logs and scores it, with the numbers of `dteach score`:
    `logs` is a path, a list of paths (files or directories) or Logs in memory; params a
    dteach.Params or a dteach.ParamSets (per state, as `dteach score --params` with a
    calibration's locked: / force_free: sections); tol [s] how late after a label's end a
    detection still matches it. Returns a ScoreResult (its `data` is the CLI's JSON). The GIL is
    released while scoring. progress: None or callable(done, total), called after each log
    (units: logs; files for paths with keep_going), see tune. threads (--threads: a count or
    "auto", all hardware threads): logs read and recognized at once; the result does not depend
    on it. keep_going: a file or log that cannot be read or scored is listed in the result's
    `skipped` and the rest scored."""
    return ScoreResult(_dteach._score(logs, params, tol, columns, allow_nan, keep_going, progress,
                                      _threads("score", threads)))


def simulate(scenario, seed=None, model=None):
    """Runs a scenario (docs/simulator.md) in the flexible-joint simulator into a labelled Log, as
    `dteach synth scenario` does: `scenario` is a file name, YAML text, or a dict of the same
    keys (a one-line string without "key: value" that ends in .yaml / .yml or has a path
    separator is a file name, a dteach.IoError when there is no such file); seed replaces the scenario's; model a dteach.Model or a calibration file (default: the
    embedded Panda). A scenario given as text or dict resolves the files it names against the
    working directory."""
    if isinstance(scenario, dict):
        text, is_file = json.dumps(scenario), False  # JSON is YAML
    elif isinstance(scenario, os.PathLike) or (isinstance(scenario, str) and "\n" not in scenario
                                               and (os.path.isfile(scenario)
                                                    or _names_a_file(scenario))):
        path = os.fsdecode(os.fspath(scenario))
        # As the log readers say it: the scenario reader's "cannot open" does not say why.
        if not os.path.exists(path):
            raise IoError(f"file '{path}': does not exist")
        text, is_file = path, True
    elif isinstance(scenario, str):
        text, is_file = scenario, False
    else:
        raise TypeError("simulate: scenario is a file name, YAML text or a dict")
    log, _ = _dteach._simulate(text, is_file, seed, model, os.getcwd())
    return log


def _names_a_file(text):
    """Whether a scenario string is meant as a file name, whether or not the file exists: one line
    without YAML's "key: value" that ends in .yaml / .yml or has a path separator."""
    if "\n" in text or ": " in text:
        return False
    return text.lower().endswith((".yaml", ".yml")) or "/" in text or os.sep in text


_TUNE = _dteach._tune_defaults()  # the library's defaults, which are the CLI's


def _tune_flag(name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"tune {name} = {value!r}: expected True or False")
    return bool(value)


def _tune_range(name, value):
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        lo, hi = (float(x) for x in value)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError
    except (TypeError, ValueError):
        raise ConfigError(f"tune {name} = {value!r}: expected (LO, HI), two finite numbers") from None
    return lo, hi


def _threads(job, value):
    if isinstance(value, str) and value == "auto":
        return 0  # all hardware threads, what the CLI's auto counts
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)) \
            and 1 <= value <= 9999:
        return int(value)
    raise ConfigError(f"{job} threads = {value!r}: expected a thread count >= 1 or 'auto'")


def tune(logs, prior=None, fix=None, val_fraction=0.3, seed=0, fa_weight=3.0, starts=4,
         columns=None, *, margin=_TUNE["margin"], per_state=False, c2_mode=None, tau_r=None,
         transmission=None, tune_window=_TUNE["tune_window"], dip_range=_TUNE["dip_range"],
         s_range=_TUNE["s_range"], threads="auto", zero_offset="none", compare_search=False,
         search=None, search_levels=None, search_samples=None, progress=None):
    """Tunes the recognizer's thresholds on labelled logs (paths or Logs), as `dteach tune`:
    returns a dict with "params" (the tuned dteach.Params; with per_state a dteach.ParamSets),
    "calibration" (the calibration file's YAML text, with its tuning: provenance), "report" (the
    `--json` report as a dict; with per_state {"locked": ..., "force_free": ...}), "brief" and
    "full" (the text reports). prior: Params, ParamSets (per_state) or a calibration file; fix:
    "t1,t2" or a list. The keywords are the CLI's options, with its defaults:
    margin (--margin on|off: the safe-margin stage), per_state (--per-state: the locked and the
    force-free sets tuned each on its state's samples; a file prior's locked: / force_free:
    sections are their priors), c2_mode (--c2-mode "constant" or "decay"; None: the prior's),
    tau_r (--tau-r [s], decay only; None: 2 B / D of the slowest joint of transmission, a
    calibration file, None: the embedded Panda's), tune_window (--tune-window on|off: dip and s
    too), dip_range and s_range ((lo, hi) bounds of dip and s [s], with tune_window only),
    threads (--threads: a count or "auto"; the result does not depend on it), zero_offset
    (--zero-offset "none", "start" or "standstill": tau_ext's standstill offset removed before
    tuning, as the recognizer with that option sees it), compare_search (--compare-search: also
    a search on the same split, its result in report["search"] and in "full"; not with
    per_state) with search (--search "grid" or "random"), search_levels (--search-levels: grid
    values per free group) and search_samples (--search-samples: random draws).
    The GIL is released while tuning. progress: None or callable(done, total), called on this
    thread at the start, after each surrogate solve and at the end (the units of the CLI's
    --progress bar; total shrinks when a duplicate start is dropped; a tick may repeat). An
    exception it raises stops the job and propagates; so does Ctrl-C (KeyboardInterrupt), with or
    without progress, at the next tick (the work before the first and after the last tick runs to
    its end: docs/python.md)."""
    if fix is not None and not isinstance(fix, str):
        fix = ",".join(fix)
    margin = _tune_flag("margin", margin)
    per_state = _tune_flag("per_state", per_state)
    tune_window = _tune_flag("tune_window", tune_window)
    dip_range = _tune_range("dip_range", dip_range)
    s_range = _tune_range("s_range", s_range)
    if c2_mode is not None and c2_mode not in ("constant", "decay"):
        raise ConfigError(f"tune c2_mode = {c2_mode!r}: expected constant or decay")
    if tau_r is not None:
        if not isinstance(tau_r, (int, float, np.number)) or isinstance(tau_r, (bool, np.bool_)):
            raise ConfigError(f"tune tau_r = {tau_r!r}: must be a finite number > 0")
        tau_r = float(tau_r)
    if transmission is not None:
        transmission = os.fspath(transmission)
    n_threads = _threads("tune", threads)
    if zero_offset not in ("none", "start", "standstill"):
        raise ConfigError(f"tune zero_offset = {zero_offset!r}: expected none, start or standstill")
    compare_search = _tune_flag("compare_search", compare_search)
    # They shape the baseline search only: without it they would do nothing (as --search etc.).
    for name, value in (("search", search), ("search_levels", search_levels),
                        ("search_samples", search_samples)):
        if value is not None and not compare_search:
            raise ConfigError(f"tune: {name} sets the baseline search of compare_search; give "
                              f"compare_search=True too, or leave it out")
    search = "grid" if search is None else search
    search_levels = _TUNE["search_levels"] if search_levels is None else search_levels
    search_samples = _TUNE["search_samples"] if search_samples is None else search_samples
    if search not in ("grid", "random"):
        raise ConfigError(f"tune search = {search!r}: expected grid or random")
    for name, value in (("search_levels", search_levels), ("search_samples", search_samples)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"tune {name} = {value!r}: expected a whole number")
        if not -2**31 <= int(value) < 2**31:  # the library's int; its own checks then apply
            raise ConfigError(f"tune {name} = {value!r}: expected a whole number below 2^31")
    command = f"dteach.tune(seed={seed}, val_fraction={val_fraction!r}, fa_weight={fa_weight!r}, starts={starts}"
    # As on the CLI's command line, the newer options only when they differ from the default, so
    # that older calls record the same provenance; the search, which leaves the calibration as
    # it is, never (nor does the CLI record --compare-search).
    for name, value, default in (("zero_offset", zero_offset, "none"),
                                 ("margin", margin, _TUNE["margin"]), ("per_state", per_state, False),
                                 ("c2_mode", c2_mode, None), ("tau_r", tau_r, None),
                                 ("transmission", transmission, None),
                                 ("tune_window", tune_window, _TUNE["tune_window"]),
                                 ("dip_range", dip_range, _TUNE["dip_range"]),
                                 ("s_range", s_range, _TUNE["s_range"])):
        if value != default:
            command += f", {name}={value!r}"
    command += ")"
    return _dteach._tune(logs, prior, fix or "", val_fraction, seed, fa_weight, starts, columns,
                         command, margin, per_state, c2_mode or "", tau_r, transmission,
                         tune_window, dip_range, s_range, n_threads, zero_offset, compare_search,
                         search, int(search_levels), int(search_samples), progress)


def identify(logs, init, what=("inertial", "friction"), holdout=None, cutoff_hz=15.0,
             friction_model="sigmoid", friction_side="auto", parameterization="physical",
             loss="none", loss_scale=0.1, urdf=None, base_link="panda_link0",
             tip_link="panda_link8", columns=None, *, progress=None):
    """Identifies the robot's dynamic parameters from excitation logs (paths or Logs, link logs
    with their motor logs), as `dteach identify`: returns a dict with "calibration" (the
    identified calibration file's YAML text), "report" (the `--json` report as a dict) and
    "text" (the terminal report). init: the initial calibration file. holdout: None, or held-out
    logs (paths or Logs; an empty list is refused before the fit). The GIL is released.
    progress: None or callable(done, total), called after each Ceres solve (units: solves), see
    tune."""
    if isinstance(what, str):
        what = what.split(",")
    return _dteach._identify(logs, os.fspath(init), list(what), holdout, cutoff_hz, friction_model,
                             friction_side, parameterization, loss, loss_scale, urdf, base_link,
                             tip_link, columns, progress)
