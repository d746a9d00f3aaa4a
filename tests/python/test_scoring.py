"""Scoring: the numbers of `dteach score --json`, from files and from Logs in memory; HTML."""
import pytest

import dteach
from conftest import CI, DEMO


def test_score_demo_equals_the_cli(cli_json):
    doc = cli_json("score", DEMO)
    r = dteach.score(DEMO)
    assert r.data == doc
    # The figures as attributes; demo: TP 2, FP 0, FN 1 (README's demo run).
    assert (r.tp, r.fp, r.fn) == (2, 0, 1)
    assert r.precision == 1.0 and r.recall == 2 / 3 and r.f1 == 0.8
    assert [m["type"] for m in r.misses()] == ["fn"]
    # The same from the Log in memory (scoring::score_log on the JointLog).
    assert dteach.score(dteach.read_log(DEMO)).data == doc


def test_score_dataset_equals_the_cli_with_params(cli_json, tmp_path):
    params = dteach.Params(a=0.8, e_f=0.7)
    doc = cli_json("score", CI, "--set", "a=0.8", "--set", "e_f=0.7", "--tol", "0.2")
    r = dteach.score(CI, params, tol=0.2)
    assert r.data == doc
    assert len(r.logs) == 22 and r.data["params"]["a"] == 0.8
    # Logs read first, then scored in memory: the same document.
    assert dteach.score(dteach.read_logs(CI), params, tol=0.2).data == doc


def test_repr_html_and_pandas():
    r = dteach.score(DEMO)
    h = r._repr_html_()
    assert h.startswith("<div") and "<table>" in h and "second_peak_too_small 1" in h
    assert "<td>0.8</td>" in h  # F1 of the demo
    df = r.to_pandas()
    assert list(df["log"]) == ["demo"] and df["f1"][0] == 0.8
    assert "F1 0.800" in repr(r)


def test_threads_do_not_change_the_score(cli_json):
    # The CLI with one thread is the reference; paths and Logs in memory, any thread count.
    doc = cli_json("score", CI, "--threads", "1")
    logs = dteach.read_logs(CI)
    for threads in (1, 2, 3, "auto"):
        assert dteach.score(CI, threads=threads).data == doc, threads
        assert dteach.score(logs, threads=threads).data == doc, threads


def test_score_threads_are_refused_in_one_line():
    for bad in (0, -1, "all", True, 1.5):
        with pytest.raises(dteach.ConfigError,
                           match=r"^score threads = .*: expected a thread count >= 1 or 'auto'$"):
            dteach.score(DEMO, threads=bad)


def test_keep_going_over_logs_in_memory_skips_a_log_that_cannot_be_scored():
    logs = dteach.read_logs(CI)
    good = logs[0]
    # A log with tau_J only: the recognizer needs tau_ext.
    no_tau = dteach.Log(good.t, good.q, good.dq, tau_J=good.tau_ext, meta={"name": "no_tau"})
    mixed = [logs[0], no_tau, logs[1]]
    for threads in (1, 2):
        # Without keep_going the log ends the run, its error naming it.
        with pytest.raises(dteach.InputError, match=r"log 'no_tau': has no tau_ext"):
            dteach.score(mixed, threads=threads)
        r = dteach.score(mixed, keep_going=True, threads=threads)
        assert len(r.logs) == 2 and len(r.skipped) == 1 and "log 'no_tau'" in r.skipped[0]
        assert r.data["total"] == dteach.score([logs[0], logs[1]]).data["total"]
    with pytest.raises(dteach.InputError, match=r"no log could be scored: 1 skipped"):
        dteach.score([no_tau], keep_going=True)


def test_nothing_to_score_is_an_error():
    # Empty totals would read as precision, recall and F1 1 (and keep_going crashed).
    for keep_going in (False, True):
        with pytest.raises(dteach.InputError, match=r"^score: no file or directory given$"):
            dteach.score([], keep_going=keep_going)
