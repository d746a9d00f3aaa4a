"""Per-state parameter sets (dteach.ParamSets) and the decay-aware second threshold (c2_mode,
a_min, tau_r): against the CLI on the same files and against closed forms computed here."""
import math
import pickle

import numpy as np
import pytest

import dteach
from test_recognizer import assert_events_match_cli

CALIBRATION = """\
recognizer:
  c1: [2, 2]
  a: 0.99
  force_free:
    a: 0.5
"""


def tap_log(path, with_state=True, second=3.5):
    """A 2-joint 100 Hz CSV log of 6 s at rest, locked but force-free in [2, 5) s, with the same
    pattern on joint 1 at 1 s (locked) and 3 s (force-free): 5 Nm, then `second` Nm 0.2 s later
    (each tap half, full, half over three samples). With c1 2 Nm, a = 0.99 (c2 = 4.95) rejects a
    3.5 Nm second tap, a = 0.5 (c2 = 2.5) recognizes it."""
    rows = ["# robot: test", "# dof: 2", "# nominal_rate_hz: 100",
            "t,q1,q2,dq1,dq2,tau_ext1,tau_ext2" + (",state" if with_state else "")]
    peaks = {100: 5.0, 120: second, 300: 5.0, 320: second}
    for i in range(601):
        f = 0.0
        for k, p in peaks.items():
            f = p if i == k else (p / 2 if abs(i - k) == 1 else f)
        row = f"{i / 100:.2f},0,0,0,0,{f!r},0"
        if with_state:
            row += ",force_free" if 200 <= i < 500 else ",locked"
        rows.append(row)
    path.write_text("\n".join(rows) + "\n")
    return path


def test_params_decay_fields():
    p = dteach.Params(c2_mode="decay", a_min=0.4, tau_r=0.05)
    assert (p.c2_mode, p.a_min, p.tau_r) == ("decay", 0.4, 0.05)
    assert dteach.Params().c2_mode == "constant"  # the paper's rule is the default
    assert (dteach.Params().a_min, dteach.Params().tau_r) == (0.3, 0.078)
    assert "c2_mode='decay', a_min=0.4, tau_r=0.05" in repr(p)
    assert "c2_mode" not in repr(dteach.Params())
    q = dteach.Params.from_yaml(p.to_yaml())
    assert q == p and pickle.loads(pickle.dumps(p)) == p
    p.c2_mode = "constant"
    assert p.c2_mode == "constant" and p != q
    with pytest.raises(dteach.ConfigError, match="c2_mode"):
        p.c2_mode = "linear"
    with pytest.raises(dteach.ConfigError, match="a_min"):
        dteach.Params(c2_mode="decay", a_min=0.995)  # above a = 0.99


def one_joint_taps(p1, p2, i2):
    """1 kHz, one joint at rest: a first tap of peak p1 at sample 1000, a second of peak p2 at
    sample i2 (each half, full, half over three samples)."""
    n = 2000
    t = np.arange(n) * 1e-3
    tau = np.zeros((n, 1))
    for i, p in ((1000, p1), (i2, p2)):
        tau[i - 1:i + 2, 0] = (p / 2, p, p / 2)
    return t, np.zeros((n, 1)), tau


@pytest.mark.parametrize("p2, i2, a_min, tau_r", [
    (6.0, 1150, 0.3, 0.2),    # a exp(-0.75) = 0.468 > a_min: the exponential branch
    (3.5, 1250, 0.3, 0.078),  # a exp(-3.2) = 0.040 < a_min: the floor
])
def test_decay_threshold_closed_form(p2, i2, a_min, tau_r, cli_json, tmp_path):
    t, dq, tau = one_joint_taps(10.0, p2, i2)
    decay = dteach.Params(c1=[2], c2_mode="decay", a_min=a_min, tau_r=tau_r)
    (e,) = dteach.recognize(t, dq, tau, decay)
    t_v = t[i2] - t[1000]
    # c2 at the second peak, from the closed form p1 max(a_min, a exp(-t_v / tau_r)).
    expected = 10.0 * max(a_min, 0.99 * math.exp(-t_v / tau_r))
    assert e["recognized"] and e["t_v"] == t_v and e["p2"] == p2
    assert e["c2"] == pytest.approx(expected, rel=1e-13)
    assert expected < p2 < 9.9  # the paper's constant a p1 = 9.9 rejects the same second tap
    (c,) = dteach.recognize(t, dq, tau, dteach.Params(c1=[2]))
    assert not c["recognized"] and c["reason"] == "second_peak_too_small" and c["c2"] == 0.99 * 10.0
    # The CLI on the same samples as a CSV log: the same events, and the decay keys in its params.
    rows = ["# dof: 1", "# nominal_rate_hz: 1000", "t,q1,dq1,tau_ext1"]
    rows += [f"{float(t[i])!r},0,0,{float(tau[i, 0])!r}" for i in range(len(t))]
    csv = tmp_path / "decay.csv"
    csv.write_text("\n".join(rows) + "\n")
    doc = cli_json("recognize", csv, "--set", "c1=2", "--set", "c2_mode=decay",
                   "--set", f"a_min={a_min!r}", "--set", f"tau_r={tau_r!r}")
    assert doc["params"]["c2_mode"] == "decay" and doc["params"]["tau_r"] == tau_r
    assert_events_match_cli(dteach.recognize(dteach.read_log(csv), decay),
                            doc["logs"][0]["events"])


def test_param_sets_from_a_calibration(tmp_path):
    cal = tmp_path / "cal.yaml"
    cal.write_text(CALIBRATION)
    sets = dteach.ParamSets.load(cal)
    base = dteach.Params.load(cal)  # the base map, what every other reader sees
    assert sets.per_state and sets.locked == base  # no locked: section
    assert sets.force_free.a == 0.5 and sets.force_free.c1 == (2, 2)  # c1 from the base map
    assert sets == dteach.ParamSets(base, force_free=dteach.Params(c1=[2, 2], a=0.5))
    assert dteach.ParamSets.from_yaml(sets.to_yaml()) == sets
    assert pickle.loads(pickle.dumps(sets)) == sets
    assert repr(sets).startswith("dteach.ParamSets(locked=dteach.Params(c1=[2, 2], a=0.99")
    one = dteach.ParamSets(base)
    assert not one.per_state and one.locked == one.force_free == base
    # A locked: section overrides the base map for the locked set only.
    locked = dteach.ParamSets.from_yaml("recognizer:\n  a: 0.9\n  locked: {e_f: 0.3}\n")
    assert locked.locked.e_f == 0.3 and locked.force_free.e_f == 0.5 and locked.locked.a == 0.9
    # The fields are the sets themselves, not copies.
    one.force_free.a = 0.7
    assert one.per_state and one.force_free.a == 0.7
    with pytest.raises(dteach.InputError, match=r"recognizer\.force_free\.b: unknown key"):
        dteach.ParamSets.from_yaml("recognizer:\n  force_free:\n    b: 1\n", "c.yaml")
    with pytest.raises(dteach.ConfigError, match="as many joints"):
        dteach.ParamSets(locked=dteach.Params(c1=[1, 2]),
                         force_free=dteach.Params(c1=[1])).validate()


def test_recognize_per_state_matches_the_cli(cli_json, tmp_path):
    cal = tmp_path / "cal.yaml"
    cal.write_text(CALIBRATION)
    csv = tap_log(tmp_path / "log.csv")
    lg = dteach.read_log(csv)
    sets = dteach.ParamSets.load(cal)
    ev = dteach.recognize(lg, sets)
    # Independently: the locked set's candidates that began outside [2, 5) s, the force-free
    # set's that began inside.
    locked = dteach.recognize(lg, sets.locked)
    free = dteach.recognize(lg, sets.force_free)
    in_free = lambda e: 2.0 <= e["t_start"] < 5.0
    expected = [e for e in locked if not in_free(e)] + [e for e in free if in_free(e)]
    assert len(ev) == len(expected) == 2
    for got, want in zip(ev, expected):
        assert got.tobytes() == want.tobytes()
    assert [bool(x) for x in ev["recognized"]] == [False, True]  # a 0.99 rejects, a 0.5 takes it
    doc = cli_json("recognize", csv, "--params", cal)
    assert doc["params_force_free"]["a"] == 0.5 and doc["logs"][0]["per_state"] is True
    assert_events_match_cli(ev, doc["logs"][0]["events"])
    # Equal sets are the plain recognizer.
    assert dteach.recognize(lg, dteach.ParamSets(sets.locked)).tobytes() == locked.tobytes()
    # The arrays carry no state: per-state sets are refused there, a single set is not.
    with pytest.raises(TypeError, match="state channel"):
        dteach.recognize(lg.t, lg.dq, lg.tau_ext, sets)
    assert dteach.recognize(lg.t, lg.dq, lg.tau_ext, dteach.ParamSets(sets.locked)).tobytes() \
        == locked.tobytes()


def test_a_log_without_state_uses_the_locked_set(tmp_path):
    sets = dteach.ParamSets.from_yaml(CALIBRATION)
    lg = dteach.read_log(tap_log(tmp_path / "plain.csv", with_state=False))
    with pytest.warns(UserWarning, match="log 'plain' has no state channel"):
        ev = dteach.recognize(lg, sets)
    assert ev.tobytes() == dteach.recognize(lg, sets.locked).tobytes()
    assert not ev["recognized"].any()  # both patterns meet a = 0.99


def test_score_per_state_matches_the_cli(cli_json, tmp_path):
    cal = tmp_path / "cal.yaml"
    cal.write_text(CALIBRATION)
    csv = tap_log(tmp_path / "log.csv")
    (tmp_path / "log.labels.csv").write_text(
        "kind,t_start,t_end,joint\ndouble_tap,0.99,1.22,1\ndouble_tap,2.99,3.22,1\n")
    sets = dteach.ParamSets.load(cal)
    r = dteach.score(str(csv), sets)
    assert r.data == cli_json("score", csv, "--params", cal)
    # The locked pattern is an FN (a 0.99), the force-free one a TP (a 0.5).
    assert (r.tp, r.fp, r.fn) == (1, 0, 1)
    assert r.by_state["force_free"]["tp"] == 1 and r.by_state["locked"]["fn"] == 1
    assert r.data["params_force_free"]["a"] == 0.5 and r.data["params"]["a"] == 0.99
    # From the Log in memory: the same figures; with the base map alone: two FNs.
    assert dteach.score(dteach.read_log(csv), sets).total == r.total
    assert dteach.score(str(csv), sets.locked).fn == 2
