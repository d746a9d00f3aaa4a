"""The recognizer: the CLI's events, numpy in place (no copy), streaming, Params, the GIL."""
import copy
import math
import pickle
import threading
import time

import numpy as np
import pytest

import dteach
from conftest import CI, DEMO

FIELDS = ("t_start", "t_p1", "p1", "ratio", "c2", "t_p2", "p2", "t_v", "t_decided", "int_v", "int_f")


def same(x, y):
    """Bit-equal doubles, NaN (JSON null) included: the JSON holds shortest round-trip numbers."""
    return (y is None and math.isnan(x)) or x == y


def events_equal(a, b):
    """Structured event arrays equal field by field, NaN equal to NaN."""
    return a.dtype == b.dtype and len(a) == len(b) and all(
        np.array_equal(a[f], b[f], equal_nan=a.dtype[f].kind == "f") for f in a.dtype.names)


def assert_events_match_cli(events, cli_events):
    assert len(events) == len(cli_events)
    for e, c in zip(events, cli_events):
        assert bool(e["recognized"]) == (c["outcome"] == "recognized")
        assert e["reason"] == c["reason"] and e["joint"] == c["joint"]
        for f in FIELDS:
            assert same(float(e[f]), c[f]), (f, e[f], c[f])


def test_same_events_as_the_cli_on_the_demo(cli_json):
    doc = cli_json("recognize", DEMO)
    ev = dteach.recognize(dteach.read_log(DEMO))
    assert ev.dtype == dteach.EVENT_DTYPE
    assert len(ev) == 10  # the demo log's candidates (README's demo prints them)
    assert_events_match_cli(ev, doc["logs"][0]["events"])


def test_same_events_as_the_cli_on_simulated_logs(cli_json):
    names = [name for _, name in dteach.list_logs(CI)[:6]]
    for name in names:
        doc = cli_json("recognize", CI, "--log", name)
        lg = dteach.read_log(CI, log=name)
        assert_events_match_cli(dteach.recognize(lg), doc["logs"][0]["events"])
        # The array form on the log's arrays: the same events (the window hint of a 1 kHz log
        # is recognize()'s default 1e-4 s, as for the log).
        assert lg.meta["nominal_rate_hz"] <= 5000
        arr = dteach.recognize(lg.t, lg.dq, lg.tau_ext, dteach.Params())
        assert events_equal(arr, dteach.recognize(lg))


def test_no_copy_of_c_contiguous_float64():
    lg = dteach.read_log(DEMO)
    t, dq, tau = (np.array(x) for x in (lg.t, lg.dq, lg.tau_ext))  # owned, C-contiguous float64
    dteach.recognize(t, dq, tau)
    addr = lambda a: a.__array_interface__["data"][0]
    assert tuple(dteach._dteach._last_input_addresses()) == (addr(t), addr(dq), addr(tau))
    # The log's own read-only views are read in place too.
    dteach.recognize(lg.t, lg.dq, lg.tau_ext)
    assert tuple(dteach._dteach._last_input_addresses()) == (addr(lg.t), addr(lg.dq), addr(lg.tau_ext))
    # Other layouts are converted (once) and give the same events.
    dq_f = np.asfortranarray(dq)
    tau_32 = tau.astype(np.float32).astype(np.float64)
    ev_f = dteach.recognize(t, dq_f, tau)
    got = dteach._dteach._last_input_addresses()
    assert got[0] == addr(t) and got[1] != addr(dq_f) and got[2] == addr(tau)
    assert events_equal(ev_f, dteach.recognize(t, dq, tau))
    dteach.recognize(t, dq, tau_32.astype(np.float32))
    assert dteach._dteach._last_input_addresses()[2] != addr(tau_32)


def test_arrays_are_held_to_the_readers_rules():
    """recognize() over arrays refuses what reading a log refuses (it skipped such samples without
    a word, and a NaN row's double tap was still "recognized"): a time not after the one before,
    a non-finite time, NaN/Inf in dq or tau_ext; with allow_nan=True, the NaN/Inf samples are
    skipped as `--allow-nan` does, and the events are those of the log without them."""
    lg = dteach.read_log(DEMO)
    t, dq, tau = (np.array(x) for x in (lg.t, lg.dq, lg.tau_ext))
    clean = dteach.recognize(t, dq, tau)
    assert len(clean) > 0
    back = t.copy()
    back[110] = back[108]
    with pytest.raises(dteach.InputError, match=r"^recognize: t\[110\] = .* s is not after t\[109\] = .* "
                                                r"s; timestamps must be strictly increasing$"):
        dteach.recognize(back, dq, tau)
    nan_t = t.copy()
    nan_t[5] = np.nan
    with pytest.raises(dteach.InputError, match=r"^recognize: t\[5\] = nan: timestamps must be finite$"):
        dteach.recognize(nan_t, dq, tau, allow_nan=True)  # times are never optional
    bad = tau.copy()
    bad[101, 3] = np.nan
    with pytest.raises(dteach.InputError, match=r"^recognize: tau_ext\[101, 3\] = nan \(NaN/Inf refused; "
                                                r"pass allow_nan=True"):
        dteach.recognize(t, dq, bad)
    inf_dq = dq.copy()
    inf_dq[7, 0] = np.inf
    with pytest.raises(dteach.InputError, match=r"^recognize: dq\[7, 0\] = inf "):
        dteach.recognize(t, inf_dq, tau)
    # allow_nan: the sample is skipped, the same events as the arrays without that row.
    keep = np.arange(len(t)) != 101
    assert events_equal(dteach.recognize(t, dq, bad, allow_nan=True),
                        dteach.recognize(t[keep], dq[keep], tau[keep]))
    assert events_equal(dteach.recognize(t, dq, tau, allow_nan=True), clean)
    # A Log was checked when it was read: allow_nan there is the reader's option.
    with pytest.raises(TypeError, match=r"allow_nan is the reader's"):
        dteach.recognize(lg, allow_nan=True)


def test_bad_arguments_are_named():
    """Wrong types are a TypeError naming the argument and the value (pybind11's own said "Unable
    to cast Python instance to C++ type" or listed the private function's signature)."""
    t, z = np.arange(3.0), np.zeros((3, 7))
    cases = [
        (lambda: dteach.Params(a=None), TypeError, r"^Params a = None: expected a number"),
        (lambda: dteach.Params(c1=[[1] * 7]), TypeError,
         r"^Params c1 = \[\[1, 1, 1, 1, 1, 1, 1\]\]: expected a sequence of numbers"),
        (lambda: dteach.Recognizer("a=1", 7), TypeError,
         r"^params: expected a dteach\.Params \(or None: the defaults\), got str 'a=1'$"),
        (lambda: dteach.recognize(t, z, z, params=5), TypeError, r"^params: expected a dteach\.Params.* got int 5$"),
        (lambda: dteach.score(DEMO, params="x"), TypeError,
         r"^params: expected a dteach\.Params or a dteach\.ParamSets .* got str 'x'$"),
        (lambda: dteach.Recognizer(dteach.Params(), 2**62), dteach.ConfigError,
         r"^Recognizer dof = 4611686018427387904: expected 1 to 16 joints$"),
        (lambda: dteach.Recognizer(dteach.Params(), 7.5), TypeError,
         r"^Recognizer dof = 7\.5: expected a whole number of joints$"),
        # One sample is a 1-D array: a (7, 1) column has seven values but is not one sample.
        (lambda: dteach.Recognizer(dteach.Params(), 7).step(0.0, np.zeros((7, 1)), np.zeros(7)),
         dteach.InputError,
         r"^Recognizer\.step: dq and tau_ext need shape \(7,\) each \(one sample\), got \(7, 1\) and \(7,\)$"),
        (lambda: dteach.Recognizer(dteach.Params(), 7).step(0.0, np.zeros(7), np.zeros((1, 7))),
         dteach.InputError, r"got \(7,\) and \(1, 7\)$"),
    ]
    for call, kind, pattern in cases:
        with pytest.raises(kind, match=pattern):
            call()


def test_streaming_equals_batch():
    lg = dteach.read_log(DEMO)
    batch = dteach.recognize(lg.t, lg.dq, lg.tau_ext)
    r = dteach.Recognizer(dteach.Params(), dof=7)
    stepped = [e for i in range(len(lg)) if (e := r.step(lg.t[i], lg.dq[i], lg.tau_ext[i])) is not None]
    assert r.samples == len(lg)
    assert len(stepped) == len(batch)
    for e, b in zip(stepped, batch):
        assert isinstance(e, dteach.Event)
        assert e.reason == b["reason"] and e.joint == b["joint"] and same(e.t_p2, None if math.isnan(b["t_p2"]) else b["t_p2"])
        assert e.t_decided == b["t_decided"] and e.p1 == b["p1"]
    # Blocks of any size give the same events.
    r.reset()
    parts = [r.feed(lg.t[i:i + 777], lg.dq[i:i + 777], lg.tau_ext[i:i + 777]) for i in range(0, len(lg), 777)]
    assert events_equal(np.concatenate(parts), batch)
    # feed() runs the block path and step() the per-sample one; they continue each other's state.
    r.reset()
    h = len(lg) // 2
    fed = r.feed(lg.t[:h], lg.dq[:h], lg.tau_ext[:h])
    rest = [e for i in range(h, len(lg)) if (e := r.step(lg.t[i], lg.dq[i], lg.tau_ext[i])) is not None]
    assert r.samples == len(lg) and len(fed) + len(rest) == len(batch) and len(fed) > 0 and rest
    assert [e.t_decided for e in rest] == list(batch["t_decided"][len(fed):])
    assert [e.int_v for e in rest] == list(batch["int_v"][len(fed):])


def test_params():
    p = dteach.Params()
    assert p.c1 == (8, 8, 4, 4, 2, 2, 1) and p.a == 0.99  # Table 2 of the paper
    assert dteach.Params.load("calibration/paper-dcra.yaml") == p
    q = dteach.Params(a=0.8, c1=[1, 2, 3, 4, 5, 6, 7])
    assert q.a == 0.8 and q.c1 == (1, 2, 3, 4, 5, 6, 7)
    assert q.set("t1=0.05", e_f=0.25) is q and q.t1 == 0.05 and q.e_f == 0.25
    assert dteach.Params.from_yaml(q.to_yaml()) == q
    assert pickle.loads(pickle.dumps(q)) == q
    # Bit-exact through set(): 0.1 + 0.2 is not 0.3.
    assert dteach.Params(t1=0.1 + 0.2, t2=0.35).t1 == 0.1 + 0.2
    with pytest.raises(dteach.ConfigError, match="unknown recognizer parameter 'bogus'"):
        dteach.Params(bogus=1)
    with pytest.raises(dteach.ConfigError, match="t1"):
        dteach.Params(t1=0.5, t2=0.3)  # validated when made, as --set is before use
    with pytest.raises(dteach.IoError, match="nope.yaml"):
        dteach.Params.load("nope.yaml")
    lg = dteach.read_log(DEMO)
    with pytest.raises(dteach.ConfigError, match="7 joints"):
        dteach.recognize(lg, dteach.Params(c1=[1, 2]))
    with pytest.raises(dteach.InputError, match=r"dq must have shape \(6001, dof\)"):
        dteach.recognize(lg.t, lg.dq[:10], lg.tau_ext)


def test_the_gil_is_released_during_recognize():
    # One joint, 4e6 samples: ~0.1-0.5 s of recognizer in the worker thread, during which this
    # thread must keep running Python code. Without the GIL release it could not run at all.
    n = 4_000_000
    t = np.arange(n) * 1e-3
    dq = np.zeros((n, 1))
    tau = np.zeros((n, 1))
    tau[::1000, 0] = 20.0  # a first peak every second
    params = dteach.Params(c1=[8])
    done = threading.Event()
    spans = {}

    def work():
        spans["start"] = time.perf_counter()
        dteach.recognize(t, dq, tau, params)
        spans["end"] = time.perf_counter()
        done.set()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0)  # lets the worker take the GIL back between the ticks
    worker.join()
    span = spans["end"] - spans["start"]
    assert span > 0.05, f"the call took {span:.3f} s: too short to tell"
    # This thread ran all along: no gap between its ticks near the length of the call (held
    # GIL: one gap of the whole C++ run; released: gaps of a switch interval, 5 ms).
    inside = [spans["start"]] + [x for x in ticks if spans["start"] < x < spans["end"]] + [spans["end"]]
    gap = max(b - a for a, b in zip(inside, inside[1:]))
    assert gap < 0.5 * span, f"largest pause of this thread {gap:.3f} s during a {span:.3f} s call"


def test_c1_is_not_changed_in_place_by_mistake():
    """p.c1 was a list copied from the C++ vector: p.c1[0] = 99 and p.c1.append(3) changed a
    copy and nothing else, without a word. It is a tuple now; assignment replaces it."""
    p = dteach.Params()
    assert isinstance(p.c1, tuple) and p.c1 == (8, 8, 4, 4, 2, 2, 1)
    with pytest.raises(TypeError):
        p.c1[0] = 99
    with pytest.raises(AttributeError):
        p.c1.append(3)
    p.c1 = [1, 2, 3, 4, 5, 6, 7]
    assert p.c1 == (1, 2, 3, 4, 5, 6, 7)
    p.c1 = np.array([2.0, 3.0])
    assert p.c1 == (2, 3) and list(p.c1) == [2, 3]
    with pytest.raises(TypeError, match=r"^Params c1 = b'12': expected a sequence of numbers, not bytes"):
        p.c1 = b"12"
    assert p.c1 == (2, 3)


def test_arrays_of_times_and_complex_numbers_are_refused():
    """numpy's cast took a datetime64 as its count of nanoseconds (or ms) in seconds and dropped
    a complex's imaginary part with a ComplexWarning; every array argument refuses them now."""
    n = 20
    t = np.arange(n) * 1e-3
    z = np.zeros((n, 1))
    stamps = (np.datetime64("2024-01-01") + (t * 1e9).astype("timedelta64[ns]"),
              np.arange(n).astype("datetime64[ms]"), np.arange(n).astype("timedelta64[ms]"))
    p = dteach.Params(c1=[1])
    for bad_t in stamps:
        for call in (lambda: dteach.recognize(bad_t, z, z, p),
                     lambda: dteach.Recognizer(p, 1).feed(bad_t, z, z),
                     lambda: dteach.Log(bad_t, z, z, tau_ext=z)):
            with pytest.raises(TypeError, match=r"\bt: expected an array of numbers, got (datetime|timedelta)64"):
                call()
        with pytest.raises(TypeError, match=r"^Recognizer\.step t = .*: expected a number, got"):
            dteach.Recognizer(p, 1).step(bad_t[1], z[0], z[0])
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:  # the reviewer's case: a DataFrame's time column parsed as dates
        with pytest.raises(TypeError, match=r"^recognize t: expected an array of numbers, got datetime64\[ns\]"):
            dteach.recognize(pd.Series(pd.to_datetime(t, unit="s")), z, z, p)
    c = z.astype(complex)
    with pytest.raises(TypeError, match=r"^recognize dq: expected an array of numbers, got complex128"):
        dteach.recognize(t, c, z, p)
    with pytest.raises(TypeError, match=r"^Recognizer\.feed tau_ext: expected an array of numbers, got complex"):
        dteach.Recognizer(p, 1).feed(t, z, c)
    with pytest.raises(TypeError, match=r"^Recognizer\.step dq: expected an array of numbers, got complex"):
        dteach.Recognizer(p, 1).step(0.0, c[0], z[0])
    with pytest.raises(TypeError, match=r"^Log tau_ext: expected an array of numbers, got complex"):
        dteach.Log(t, z, z, tau_ext=c)
    lg = dteach.read_log(DEMO)
    with pytest.raises(TypeError, match=r"^estimate gain: expected an array of numbers, got complex"):
        dteach.estimate(lg, gain=np.full(7, 1 + 1j))
    # Real numbers of any width, and lists, are still converted (once).
    assert len(dteach.recognize(t.astype(np.float32), z.astype(np.int64), z.tolist(), p)) == 0


def test_one_recognizer_shared_by_threads():
    """feed() ran without the GIL and without a lock: threads feeding one Recognizer interleaved
    inside its window (samples from several feeds merged, counts lost). Each call is whole now:
    the first feed takes every row, the others' rows all come too late and are skipped, and no
    reader ever sees a feed half done."""
    n, threads, rounds = 50_000, 4, 8
    t = np.arange(n) * 1e-3
    dq = np.zeros((n, 7))
    tau = np.zeros((n, 7))
    tau[::500, 2] = 20.0  # a first peak every 0.5 s: events to decide
    r = dteach.Recognizer(dteach.Params(), dof=7)
    start = threading.Barrier(threads + 1)
    events, errors, seen = [], [], []
    done = threading.Event()

    def feed():
        try:
            start.wait()
            for _ in range(rounds):
                events.append(r.feed(t, dq, tau))
        except BaseException as e:  # noqa: BLE001 - reported by the main thread
            errors.append(e)

    def poll():
        start.wait()
        while not done.is_set():
            seen.append(r.samples + r.skipped)

    workers = [threading.Thread(target=feed) for _ in range(threads)]
    poller = threading.Thread(target=poll)
    for w in workers + [poller]:
        w.start()
    for w in workers:
        w.join()
    done.set()
    poller.join()
    assert not errors
    assert r.samples + r.skipped == threads * rounds * n
    assert (r.samples, r.skipped) == (n, (threads * rounds - 1) * n)
    assert events_equal(np.concatenate(events), dteach.recognize(t, dq, tau))
    assert all(k % n == 0 for k in seen), sorted({k % n for k in seen})[:5]
    # step() and reset() take the same lock: mixed with feeds, still whole calls.
    r.reset()
    assert (r.samples, r.skipped) == (0, 0)
    stepper = threading.Thread(target=lambda: [r.step(t[i], dq[i], tau[i]) for i in range(2000)])
    feeder = threading.Thread(target=lambda: r.feed(t + 10.0, dq, tau))
    stepper.start()
    feeder.start()
    stepper.join()
    feeder.join()
    assert r.samples + r.skipped == 2000 + n


def test_params_refuse_bytes_and_bools():
    """b'12' became c1 = [49, 50] (its bytes), b'0.9' a message about '48,46,57', True the number
    1; a 0-d numpy array raised "iteration over a 0-d array" without naming the key."""
    cases = [
        (dict(c1=b"12"), r"^Params c1 = b'12': expected a sequence of numbers, not bytes"),
        (dict(a=b"0.9"), r"^Params a = b'0\.9': expected a number, not bytes"),
        (dict(a=bytearray(b"0.9")), r"^Params a = bytearray\(b'0\.9'\): expected a number, not bytes"),
        (dict(a=True), r"^Params a = True: expected a number, not a bool"),
        (dict(dip=np.True_), r"^Params dip = (np\.)?True_?: expected a number, not a bool"),
        (dict(c1=[True] * 7), r"^Params c1 = \[True, .*: expected a sequence of numbers \(item 0 = True: "
                              r"expected a number, not a bool\)"),
        (dict(a=np.array([0.9])), r"^Params a = array\(\[0\.9\]\): expected a number, got an array of shape \(1,\)$"),
        (dict(a=[0.9]), r"^Params a = \[0\.9\]: expected a number$"),
        (dict(a=1 + 0j), r"^Params a = \(1\+0j\): expected a number"),
        (dict(c2_mode=1), r"^Params c2_mode = 1: expected 'constant' or 'decay'$"),
    ]
    for kw, pattern in cases:
        with pytest.raises(TypeError, match=pattern):
            dteach.Params(**kw)
    p = dteach.Params()
    with pytest.raises(TypeError, match=r"^Params a = True: expected a number, not a bool"):
        p.a = True
    with pytest.raises(TypeError, match=r"^Params t1 = b'0': expected a number, not bytes"):
        p.set(t1=b"0")
    assert p == dteach.Params()
    # numpy scalars and 0-d arrays are numbers, bit for bit.
    q = dteach.Params(a=np.array(0.9), t2=np.float32(0.5), s=np.int64(1) / 10, dip=np.array(1),
                      c1=np.array([8, 4], dtype=np.int32))
    assert (q.a, q.t2, q.s, q.dip, q.c1) == (0.9, float(np.float32(0.5)), 0.1, 1.0, (8, 4))
    assert dteach.Params(c1=np.array(3.0)).c1 == (3,)


def test_params_are_validated_when_made_as_set_checks_them():
    """Params(a=-1, dip=5, s=-2) and .set("a=-1") were accepted and refused only at use, though
    documented as checked as --set checks them (each value when set, the whole set before use)."""
    with pytest.raises(dteach.ConfigError, match=r"^recognizer parameter a = -1: must be a finite number > 0$"):
        dteach.Params(a=-1, dip=5, s=-2)
    with pytest.raises(dteach.ConfigError, match=r"^recognizer parameter dip = 5: "):
        dteach.Params(dip=5)
    p = dteach.Params(a=0.8)
    for bad in (lambda: p.set("a=-1"), lambda: p.set(s=-2), lambda: p.set("t2=0.05")):
        with pytest.raises(dteach.ConfigError, match=r"^recognizer parameter "):
            bad()
        assert p == dteach.Params(a=0.8)  # a refused set() changes nothing
    # A combination is checked whole: t1 and t2 moved together past each other.
    assert p.set(t1=0.5, t2=0.6) is p and (p.t1, p.t2) == (0.5, 0.6)
    assert dteach.Params() == dteach.Params.load("calibration/paper-dcra.yaml")
    # Attributes are set one at a time, checked alone (finite, a number), the whole at use; a copy
    # of a set in between is the same set, not a "<pickle>, line 3, column 6" error.
    q = dteach.Params()
    q.t1 = 0.5  # above t2 = 0.3 until t2 is set too
    with pytest.raises(dteach.ConfigError, match=r"recognizer parameter a: 'nan' is not a finite number"):
        q.a = float("nan")
    for copied in (copy.deepcopy(q), pickle.loads(pickle.dumps(q)), copy.copy(q)):
        assert copied == q and copied.t1 == 0.5
    with pytest.raises(dteach.ConfigError, match=r"^recognizer parameter t1 = 0\.5: must be < t2 = 0\.3$"):
        q.validate()
    q.t2 = 0.6
    q.validate()
    sets = dteach.ParamSets(dteach.Params())
    sets.force_free.a = -1.0
    assert copy.deepcopy(sets) == sets and pickle.loads(pickle.dumps(sets)).force_free.a == -1.0
    # Pickles of the YAML state, as made before, still load.
    old = dteach.Params.__new__(dteach.Params)
    old.__setstate__(dteach.Params(a=0.7).to_yaml())
    assert old == dteach.Params(a=0.7)


def test_feed_errors_name_feed():
    t, z = np.arange(5.0), np.zeros((5, 1))
    r = dteach.Recognizer(dteach.Params(c1=[1]), 1)
    with pytest.raises(dteach.InputError, match=r"^Recognizer\.feed: dq must have shape \(5, dof\)"):
        r.feed(t, z[:2], z)
    with pytest.raises(dteach.InputError, match=r"^Recognizer\.feed: t must be 1-D"):
        r.feed(z, z, z)
    with pytest.raises(dteach.InputError, match=r"^recognize: dq must have shape"):
        dteach.recognize(t, z[:2], z, dteach.Params(c1=[1]))
