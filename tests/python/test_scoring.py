"""Scoring: the numbers of `dteach score --json`, from files and from Logs in memory; HTML."""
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
