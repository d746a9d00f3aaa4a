"""Python faces of dteach.Log: labels as a structured array, the state as a categorical, pandas."""
from typing import NamedTuple

import numpy as np

from . import _dteach

STATE_NAMES = _dteach.STATE_NAMES
LABEL_KINDS = _dteach.LABEL_KINDS
CHANNELS = ("q", "dq", "tau_J", "tau_ext", "tau_ext_true")

LABEL_DTYPE = np.dtype([("kind", "U17"), ("t_start", "f8"), ("t_end", "f8"), ("joint", "i4")])


class Label(NamedTuple):
    """A labelled interval: kind name, t_start / t_end [s], 1-based receptor joint (0: none)."""

    kind: str
    t_start: float
    t_end: float
    joint: int = 0


def _labels(self):
    """The labels as a structured array (kind, t_start [s], t_end [s], joint 1-based, 0 = none)."""
    return np.array([tuple(x) for x in self.label_tuples], dtype=LABEL_DTYPE)


def _state(self):
    """Behaviour state codes (int32, index into STATE_NAMES), or None without a state channel."""
    return self.state_codes


def _state_names(self):
    """Name of each state code: log.state_names[log.state] gives the names."""
    return STATE_NAMES


def _to_pandas(self):
    """The samples as a pandas DataFrame: column t, then q1..qN, dq1..dqN and the torques as in
    the CSV format (1-based joints), state as a Categorical; attrs["meta"] the metadata and
    attrs["labels"] the labels as a DataFrame."""
    import pandas as pd

    cols = {"t": self.t}
    for c in CHANNELS:
        a = getattr(self, c)
        if a is None:
            continue
        for j in range(a.shape[1]):
            cols[f"{c}{j + 1}"] = a[:, j]
    if self.state_codes is not None:
        cols["state"] = pd.Categorical.from_codes(self.state_codes, categories=list(STATE_NAMES))
    df = pd.DataFrame(cols)
    df.attrs["meta"] = self.meta
    df.attrs["labels"] = pd.DataFrame(self.labels)
    return df


def _repr(self):
    chans = ", ".join(c for c in CHANNELS if getattr(self, c) is not None)
    state = ", state" if self.state_codes is not None else ""
    where = f" from '{self.file}'" if self.file else ""
    return (f"<dteach.Log '{self.name}'{where}: {len(self)} samples, {self.dof} joints "
            f"({chans}{state}), {len(self.label_tuples)} labels>")


def _init(self, t, q, dq, tau_J=None, tau_ext=None, tau_ext_true=None, state=None, labels=None,
          meta=None, allow_nan=False):
    """A log from arrays: t (n,) [s]; q, dq and the torques (n, dof) [rad, rad/s, Nm]; state as
    codes (integers, or floats that are whole, 0..len(STATE_NAMES)-1) or names (n,); labels as
    Label tuples, (kind, t_start, t_end, joint) tuples or a structured array like Log.labels;
    meta: name, robot, nominal_rate_hz (finite, >= 0; 0 = unknown), source and any other key
    (kept as text). Validated like a file (dteach.ConfigError / InputError)."""
    if state is not None:
        state = np.asarray(state)
        if state.dtype.kind in "UO":
            index = {n: i for i, n in enumerate(STATE_NAMES)}
            try:
                state = np.array([index[str(s)] for s in state], dtype=np.int32)
            except KeyError as e:
                raise _dteach.ConfigError(f"Log state = '{e.args[0]}': not a state name "
                                          f"({', '.join(STATE_NAMES)})") from None
    if labels is not None:
        labels = [tuple(x) for x in labels]
    _dteach_init(self, t, q, dq, tau_J, tau_ext, tau_ext_true, state, labels, dict(meta or {}),
                 allow_nan)


_dteach_init = _dteach.Log.__init__
_dteach.Log.__init__ = _init
_dteach.Log.labels = property(_labels)
_dteach.Log.state = property(_state)
_dteach.Log.state_names = property(_state_names)
_dteach.Log.to_pandas = _to_pandas
_dteach.Log.__repr__ = _repr
Log = _dteach.Log
