"""dteach.tune's keywords against `dteach tune`'s options: on the same small generated logs each one
gives the calibration the CLI writes byte for byte (but for the `command:` provenance lines, which
record the Python call), and does what its option does; bad values are one-line ConfigErrors."""
import json
import re

import pytest
import yaml

import dteach

PRIOR = "calibration/paper-dcra.yaml"
# What every run here shares: one start, t1 and t2 held, so that a run takes about a second.
PY = dict(prior=PRIOR, seed=1, starts=1, fix="t1,t2")
CLI = ("--prior", PRIOR, "--seed", 1, "--starts", 1, "--fix", "t1,t2")


@pytest.fixture(scope="module")
def data(cli, tmp_path_factory):
    """Three generated 40 s logs (locked and force-free stretches, every kind of label)."""
    path = tmp_path_factory.mktemp("tune") / "X.h5"
    cli("synth", "signals", "--seed", 3, "--logs", 3, "--duration", 40, "-o", path)
    return str(path)


def without_command(text):
    return re.sub(r"(?m)^  command: .*$", "  command: ...", text)


def run_cli(cli, tmp_path, data, *options):
    """`dteach tune` with the shared options and `options`: (calibration text, JSON report)."""
    cli("tune", data, *CLI, *options, "-o", tmp_path / "T.yaml", "--json", tmp_path / "R.json", "--force")
    return (tmp_path / "T.yaml").read_text(), json.loads((tmp_path / "R.json").read_text())


def same_as_cli(out, cli_out):
    calibration, report = cli_out
    assert without_command(out["calibration"]) == without_command(calibration)
    assert out["report"] == report


@pytest.fixture(scope="module")
def default(data):
    return dteach.tune(data, **PY)


def test_defaults_equal_the_cli(cli, tmp_path, data, default):
    same_as_cli(default, run_cli(cli, tmp_path, data))
    assert "\n  command: \"dteach.tune(seed=1, val_fraction=0.3, fa_weight=3.0, starts=1)\"\n" in \
        default["calibration"]
    # The CLI's defaults: dip and s searched, the safe margin applied.
    assert "tune_window: true, dip_range: [0.3, 1], dip_step: 0.05, s_range: [0.05, 0.2]" in \
        default["calibration"]
    assert "\n  window:\n" in default["calibration"] and "Safe margin:" in default["calibration"]


def test_tune_window_off(cli, tmp_path, data, default):
    out = dteach.tune(data, **PY, tune_window=False)
    same_as_cli(out, run_cli(cli, tmp_path, data, "--tune-window", "off"))
    prior = dteach.Params.load(PRIOR)
    assert (out["params"].dip, out["params"].s) == (prior.dip, prior.s)
    assert "tune_window: true" not in out["calibration"] and "\n  window:\n" not in out["calibration"]
    assert "dip and s" not in out["full"]
    assert "starts=1, tune_window=False)\"" in out["calibration"]


def test_dip_and_s_ranges(cli, tmp_path, data):
    out = dteach.tune(data, **PY, dip_range=(0.4, 0.8), s_range=[0.06, 0.15])
    same_as_cli(out, run_cli(cli, tmp_path, data, "--dip-range", "0.4,0.8", "--s-range", "0.06,0.15"))
    # The grid: dip 0.8, 0.75, ..., 0.4 (9 values) by s 0.06, 0.07, ..., 0.15 (10 values at the
    # logs' 100 Hz); the prior's dip 1 is outside it, so no point is the incumbent's.
    assert "s in [0.06, 0.15] s, dip in [0.4, 0.8], 90 exact evaluations)" in out["full"]
    assert "\n  window:\n    exact_evaluations: 90\n" in out["calibration"]
    assert "dip_range: [0.4, 0.8], dip_step: 0.05, s_range: [0.06, 0.15]" in out["calibration"]
    assert "dip_range=(0.4, 0.8), s_range=(0.06, 0.15))\"" in out["calibration"]


def test_margin_off(cli, tmp_path, data, default):
    out = dteach.tune(data, **PY, margin=False)
    same_as_cli(out, run_cli(cli, tmp_path, data, "--margin", "off"))
    assert "Safe margin:" not in out["calibration"] and "margin=False" in out["calibration"]
    assert "safe margin" not in out["full"] and "safe margin" in default["full"]


def test_threads_do_not_change_the_result(data, default):
    out = dteach.tune(data, **PY, threads=1)
    assert out["calibration"] == default["calibration"] and out["report"] == default["report"]


def test_per_state(cli, tmp_path, data):
    out = dteach.tune(data, **PY, per_state=True)
    calibration, report = run_cli(cli, tmp_path, data, "--per-state")
    same_as_cli(out, (calibration, report))
    sets = out["params"]
    assert isinstance(sets, dteach.ParamSets) and sets.per_state
    assert sets == dteach.ParamSets.load(tmp_path / "T.yaml")
    assert sets == dteach.ParamSets.from_yaml(out["calibration"])
    assert set(out["report"]) == {"locked", "force_free"}
    assert "\n  force_free:  #" in out["calibration"] and "\ntuning_force_free:\n" in out["calibration"]
    assert "== locked set" in out["full"] and "== force_free set ==" in out["full"]
    # A Params prior is both states' prior; per-state sets need per_state=True.
    with pytest.raises(dteach.ConfigError, match=r"^tune prior: per-state sets .* need per_state=True$"):
        dteach.tune(data, prior=sets, seed=1, starts=1)


def slowest_ringing(calibration):
    """2 B / D of the calibration's slowest joint, from its file (docs/recognizer.md)."""
    joints = yaml.safe_load(open(calibration))["model"]["joints"]
    return max(2 * j["motor_inertia"] / j["damping"] for j in joints)


def test_decay_tau_r_from_the_transmission(cli, tmp_path, data):
    out = dteach.tune(data, **PY, c2_mode="decay")
    same_as_cli(out, run_cli(cli, tmp_path, data, "--c2-mode", "decay"))
    p = out["params"]
    # The embedded Panda is calibration/panda.yaml: joints 1-4 ring slowest, 2 * 0.3 / 7.7 s.
    assert p.c2_mode == "decay" and p.tau_r == 2 * 0.3 / 7.7 == slowest_ringing("calibration/panda.yaml")
    assert 0 < p.a_min <= p.a

    other = "calibration/panda-perturbed.yaml"
    out = dteach.tune(data, **PY, c2_mode="decay", transmission=other)
    same_as_cli(out, run_cli(cli, tmp_path, data, "--c2-mode", "decay", "--transmission", other))
    assert out["params"].tau_r == pytest.approx(slowest_ringing(other), rel=1e-15)
    assert out["params"].tau_r != p.tau_r

    out = dteach.tune(data, **PY, c2_mode="decay", tau_r=0.05)
    assert out["params"].tau_r == 0.05 and "c2_mode='decay', tau_r=0.05)" in out["calibration"]


def test_zero_offset(cli, tmp_path, data, default):
    out = dteach.tune(data, **PY, zero_offset="standstill")
    same_as_cli(out, run_cli(cli, tmp_path, data, "--zero-offset", "standstill"))
    assert "starts=1, zero_offset='standstill')\"" in out["calibration"]
    # Tuned on the corrected tau_ext, not on the logs as they are.
    assert out["report"] != default["report"]
    # The full report names the removal in the CLI's words, where the CLI prints it.
    printed = cli("tune", data, *CLI, "--zero-offset", "standstill", "-o", tmp_path / "T.yaml",
                  "--force").stdout
    line = next(l for l in printed.splitlines() if l.startswith("offset removal: "))
    assert line == "offset removal: standstill (still 0.5 s; tracking tau 2 s, <= 0.2 Nm/s)"
    assert line + "\n" in out["full"] and "offset removal" not in default["full"]


@pytest.mark.parametrize("kw, options", [
    (dict(search_levels=3), ("--search-levels", 3)),
    (dict(search="random", search_samples=25), ("--search", "random", "--search-samples", 25)),
])
def test_compare_search(cli, tmp_path, data, default, kw, options):
    out = dteach.tune(data, **PY, compare_search=True, **kw)
    same_as_cli(out, run_cli(cli, tmp_path, data, "--compare-search", *options))
    search = out["report"]["search"]
    assert "search" not in default["report"]
    assert search["kind"] == kw.get("search", "grid")
    # Every draw, or every grid point: 3 values of each of the 4 free groups (the c1 scale, a,
    # e_v, e_f; t1 and t2 held).
    assert search["evaluations"] == (25 if kw.get("search") == "random" else 3 ** 4)
    assert f"search ({search['kind']}): {search['evaluations']} exact evaluations" in out["full"]
    # The search leaves the tuning and its provenance as they are.
    assert out["calibration"] == default["calibration"]


def test_constant_mode_over_a_decay_prior(data):
    decay = dteach.Params.load(PRIOR).set(c2_mode="decay", a_min=0.3, tau_r=0.07)
    out = dteach.tune(data, prior=decay, seed=1, starts=1, fix="t1,t2", c2_mode="constant")
    assert out["params"].c2_mode == "constant"


def test_a_transmission_that_does_not_ring(cli, tmp_path, data):
    text = open("calibration/panda.yaml").read().replace("damping: 7.7", "damping: 200", 1)
    (tmp_path / "stiff.yaml").write_text(text)
    with pytest.raises(dteach.ConfigError, match=r"^tune c2_mode decay: joint 'panda_joint1' of "
                       r"'.*stiff\.yaml': transmission D = 200: gives zeta = .* \(give tau_r\)$"):
        dteach.tune(data, **PY, c2_mode="decay", transmission=tmp_path / "stiff.yaml")
    r = cli("tune", data, *CLI, "-o", tmp_path / "T.yaml", "--c2-mode", "decay",
            "--transmission", tmp_path / "stiff.yaml", check=False)
    assert r.returncode != 0 and "transmission D = 200: gives zeta = " in r.stderr


@pytest.mark.parametrize("kw, message", [
    (dict(margin="off"), r"tune margin = 'off': expected True or False"),
    (dict(per_state=1), r"tune per_state = 1: expected True or False"),
    (dict(tune_window="on"), r"tune tune_window = 'on': expected True or False"),
    (dict(dip_range=(0.4,)), r"tune dip_range = \(0\.4,\): expected \(LO, HI\), two finite numbers"),
    (dict(s_range="0.05,0.2"), r"tune s_range = '0\.05,0\.2': expected \(LO, HI\), two finite numbers"),
    (dict(s_range=(0.05, float("nan"))), r"tune s_range = \(0\.05, nan\): expected \(LO, HI\)"),
    (dict(tune_window=False, dip_range=(0.4, 1)),
     r"tune dip_range / s_range: only with tune_window=True \(dip and s are held with False\)"),
    (dict(c2_mode="decaying"), r"tune c2_mode = 'decaying': expected constant or decay"),
    (dict(tau_r=0.05), r"tune tau_r / transmission: only with c2_mode='decay' \(or a decay prior\)"),
    (dict(transmission="calibration/panda.yaml"), r"tune tau_r / transmission: only with c2_mode='decay'"),
    (dict(c2_mode="decay", tau_r=0.05, transmission="missing.yaml"),
     r"tune tau_r and transmission: give one \(transmission only computes tau_r, which tau_r gives\)"),
    (dict(c2_mode="decay", tau_r=-1), r"tune tau_r = -1: must be a finite number > 0"),
    (dict(c2_mode="decay", tau_r="0.1"), r"tune tau_r = '0\.1': must be a finite number > 0"),
    (dict(threads=0), r"tune threads = 0: expected a thread count >= 1 or 'auto'"),
    (dict(threads="all"), r"tune threads = 'all': expected a thread count >= 1 or 'auto'"),
    (dict(zero_offset="begin"), r"tune zero_offset = 'begin': expected none, start or standstill$"),
    (dict(zero_offset=None), r"tune zero_offset = None: expected none, start or standstill$"),
    (dict(compare_search="yes"), r"tune compare_search = 'yes': expected True or False$"),
    (dict(compare_search=True, search="exhaustive"), r"tune search = 'exhaustive': expected grid or random$"),
    (dict(compare_search=True, search_levels=1), r"search option levels = 1: must be >= 2$"),
    (dict(compare_search=True, search_samples=2.5), r"tune search_samples = 2\.5: expected a whole number$"),
    (dict(compare_search=True, search_samples=2**40), r"tune search_samples = 1099511627776: expected a whole number below 2\^31$"),
    (dict(compare_search=True, per_state=True), r"tune: compare_search cannot be combined with per_state$"),
    # Without compare_search they did nothing (as --search-levels without --compare-search).
    (dict(search_levels=3), r"^tune: search_levels sets the baseline search of compare_search; give compare_search=True too"),
    (dict(search="random"), r"^tune: search sets the baseline search of compare_search"),
])
def test_bad_values(data, kw, message):
    with pytest.raises(dteach.ConfigError, match="^" + message):
        dteach.tune(data, **PY, **kw)


@pytest.mark.parametrize("kw, option", [
    (dict(dip_range=(0.5, 1.2)), ("--dip-range", "0.5,1.2")),
    (dict(s_range=(0.2, 0.1)), ("--s-range", "0.2,0.1")),
])
def test_library_limits_read_as_the_cli(cli, tmp_path, data, kw, option):
    with pytest.raises(dteach.ConfigError) as e:
        dteach.tune(data, **PY, **kw)
    r = cli("tune", data, *CLI, "-o", tmp_path / "T.yaml", *option, check=False)
    assert str(e.value).startswith("tune option ") and f"error: {e.value}\n" in r.stderr
