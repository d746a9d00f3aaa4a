"""progress= on the long jobs (tune, identify, score): the callback's ticks, that it changes no
result, that its exception and Ctrl-C stop the job."""
import _thread
import threading
import time

import pytest

import dteach
from conftest import CI


def recorder():
    ticks = []
    caller = threading.get_ident()

    def record(done, total):
        assert threading.get_ident() == caller  # on the calling thread, as progress.hpp says
        ticks.append((done, total))

    return ticks, record


def check_ticks(ticks):
    """The Progress contract (libs/core/include/dteach/core/progress.hpp): starts at 0, done never
    decreases and never passes total, and the last tick is the whole job."""
    assert ticks[0][0] == 0 and ticks[0][1] > 0
    assert all(0 <= d <= t for d, t in ticks)
    assert all(a[0] <= b[0] for a, b in zip(ticks, ticks[1:]))
    assert ticks[-1][0] == ticks[-1][1]


def test_tune_ticks_are_its_solves():
    ticks, cb = recorder()
    out = dteach.tune(CI, progress=cb)
    check_ticks(ticks)
    stages = out["report"]["stages"]
    # Planned: every start at every temperature (start 0 is never dropped, so it has them all);
    # done: one tick per surrogate solve, and the report has one stage per solve.
    temperatures = {s["temperature"] for s in stages if s["start"] == 0}
    assert ticks[0] == (0, 4 * len(temperatures))
    assert ticks[-1] == (len(stages), len(stages))
    assert out["report"] == dteach.tune(CI)["report"]


def test_score_ticks_are_its_logs():
    n = len(dteach.read_logs(CI))
    for logs in (CI, dteach.read_logs(CI)):  # files (scoring::score) and Logs in memory
        ticks, cb = recorder()
        result = dteach.score(logs, progress=cb)
        assert ticks == [(k, n) for k in range(n + 1)]
        assert result.data == dteach.score(logs).data


def interrupted(call, whole):
    """Runs call() with Ctrl-C (as Python's SIGINT handler sees it) arriving at 5 % of `whole`,
    the call's uninterrupted time [s]: it must raise KeyboardInterrupt well before its end.
    Without the check at each tick, KeyboardInterrupt would come only once the call returned."""
    timer = threading.Timer(0.05 * whole, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    assert time.monotonic() - start < 0.6 * whole


def test_identify_ticks_end_at_its_solves(cli, tmp_path):
    ex = tmp_path / "ex.h5"
    cli("synth", "excitation", "--seed", 1, "--duration", 8, "--taps", 0, "-o", ex)
    init = "calibration/panda-perturbed.yaml"
    ticks, cb = recorder()
    start = time.monotonic()
    out = dteach.identify(ex, init, progress=cb)
    whole = time.monotonic() - start
    check_ticks(ticks)
    assert out["report"] == dteach.identify(ex, init)["report"]
    with pytest.raises(TypeError, match=r"identify progress: expected a callable"):
        dteach.identify(ex, init, progress=1)

    def stop_at_one(done, total):
        if done == 1:
            raise RuntimeError("identify stopped")

    with pytest.raises(RuntimeError, match="identify stopped"):
        dteach.identify(ex, init, progress=stop_at_one)
    interrupted(lambda: dteach.identify(ex, init), whole)


def test_an_exception_in_progress_stops_the_job():
    seen = []

    def stop_at_two(done, total):
        seen.append(done)
        if done == 2:
            raise RuntimeError("stop at two")

    with pytest.raises(RuntimeError, match="stop at two"):
        dteach.tune(CI, progress=stop_at_two)
    assert seen == [0, 1, 2]  # no solve after the one that raised
    seen.clear()
    # score unwinds from its loop over the logs (Python scores them on the calling thread).
    with pytest.raises(RuntimeError, match="stop at two"):
        dteach.score(CI, progress=stop_at_two)
    assert seen == [0, 1, 2]


def test_progress_must_be_callable():
    for call in (lambda: dteach.tune(CI, progress=3), lambda: dteach.score(CI, progress="x")):
        with pytest.raises(TypeError, match=r"progress: expected a callable\(done, total\) or None"):
            call()


def test_ctrl_c_stops_tune_and_score_without_a_callback():
    logs = dteach.read_logs(CI) * 20  # 440 logs: a second or so of scoring
    for call in (lambda: dteach.tune(CI), lambda: dteach.score(logs)):
        start = time.monotonic()
        call()
        interrupted(call, time.monotonic() - start)


def test_per_state_tune_counts_both_sets_as_one_job():
    # Four starts, so that each set drops duplicates (its total shrinks while it runs).
    ticks, cb = recorder()
    out = dteach.tune(CI, seed=1, starts=4, per_state=True, progress=cb)
    check_ticks(ticks)  # the force_free set's solves continue the locked set's count
    locked = len(out["report"]["locked"]["stages"])
    free = len(out["report"]["force_free"]["stages"])
    assert len(out["report"]["locked"]["dropped_starts"]) > 0
    assert len(out["report"]["force_free"]["dropped_starts"]) > 0
    assert ticks[-1] == (locked + free, locked + free)
    # When the locked set is done, the force_free set is still ahead in the total.
    at_switch = [t for d, t in ticks if d == locked]
    assert at_switch and min(at_switch) > locked
