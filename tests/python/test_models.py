"""Simulation, estimation, tuning and identification: the CLI's bytes and reports."""
import filecmp
import json

import numpy as np
import pytest

import dteach

SCENARIO = "datasets/scenarios/paper-section3c.yaml"


def test_simulate_equals_synth_scenario(cli, tmp_path):
    lg = dteach.simulate(SCENARIO, seed=1)
    assert lg.tau_ext is not None and len(lg.labels) > 0
    dteach.write_log(lg, tmp_path / "py.h5")
    cli("synth", "scenario", SCENARIO, "--seed", 1, "-o", tmp_path / "cli.h5")
    assert filecmp.cmp(tmp_path / "py.h5", tmp_path / "cli.h5", shallow=False)


def test_simulate_from_text_and_dict():
    yaml = ("name: tiny\nduration_s: 2\ntimeline:\n"
            "  - {at: 0.0, mode: position}\n"
            "  - at: 0.5\n"
            "    double_tap: {link: panda_link5, point: [0, 0, 0.1], direction: [1, 0, 1], "
            "duration_s: 0.04, peak_n: 40, interval_s: 0.2, second_ratio: 1.0}\n")
    from_text = dteach.simulate(yaml, seed=3)
    scenario = {"name": "tiny", "duration_s": 2, "timeline": [
        {"at": 0.0, "mode": "position"},
        {"at": 0.5, "double_tap": {"link": "panda_link5", "point": [0, 0, 0.1], "direction": [1, 0, 1],
                                   "duration_s": 0.04, "peak_n": 40, "interval_s": 0.2,
                                   "second_ratio": 1.0}}]}
    from_dict = dteach.simulate(scenario, seed=3)
    assert np.array_equal(from_text.tau_ext, from_dict.tau_ext)
    assert from_text.name == "tiny" and from_text.t[-1] == pytest.approx(2.0, abs=0.02)
    with pytest.raises(dteach.Error, match=r"timeline\[0\]: needs `at`"):
        dteach.simulate({"name": "bad", "timeline": [{"no_such_entry": {}}]})


def test_estimate_equals_the_cli(cli, tmp_path):
    sim = tmp_path / "sim.h5"
    cli("synth", "scenario", SCENARIO, "--seed", 2, "-o", sim)
    lg = dteach.read_log(sim)
    for method in ("momentum", "static"):
        est = dteach.estimate(lg, method=method)
        assert est.meta["tau_ext_estimator"].startswith(method)
        dteach.write_log(est, tmp_path / f"py-{method}.h5")
        cli("estimate", sim, "--method", method, "-o", tmp_path / f"cli-{method}.h5")
        assert filecmp.cmp(tmp_path / f"py-{method}.h5", tmp_path / f"cli-{method}.h5", shallow=False)
    with pytest.raises(dteach.ConfigError, match="static or momentum"):
        dteach.estimate(lg, method="kalman")
    m = dteach.Model.load("calibration/panda-perturbed.yaml")
    assert m.dof == 7 and "panda-perturbed.yaml on the built-in calibration/panda.urdf" in m.source
    assert not np.array_equal(dteach.estimate(lg, model=m).tau_ext, dteach.estimate(lg).tau_ext)


def test_payload_model_equals_the_cli(cli, tmp_path):
    # The same model::load_model behind Model.load(payload=...) and --payload: the estimate's
    # bytes (tau_ext and the recorded model source) must be the CLI's.
    sim = tmp_path / "sim.h5"
    cli("synth", "scenario", SCENARIO, "--seed", 2, "-o", sim)
    lg = dteach.read_log(sim)
    m = dteach.Model.load("calibration/panda.yaml", payload="franka-hand")
    assert "; payload franka-hand: 0.73 kg" in m.source
    dteach.write_log(dteach.estimate(lg, model=m), tmp_path / "py.h5")
    cli("estimate", sim, "--calibration", "calibration/panda.yaml", "--payload", "franka-hand",
        "-o", tmp_path / "cli.h5")
    assert filecmp.cmp(tmp_path / "py.h5", tmp_path / "cli.h5", shallow=False)
    # A hand weighs on the joints: a still arm's estimate moves by its gravity torque.
    plain = dteach.estimate(lg, model=dteach.Model.load("calibration/panda.yaml"))
    assert np.max(np.abs(dteach.estimate(lg, model=m).tau_ext - plain.tau_ext)) > 0.5
    with pytest.raises(dteach.ConfigError, match=r"payload '1,2': 2 numbers, expected 4"):
        dteach.Model.load("calibration/panda.yaml", payload="1,2")


def test_tune_equals_the_cli(cli, tmp_path):
    data = tmp_path / "X.h5"
    cli("synth", "signals", "--seed", 3, "--logs", 4, "--duration", 60, "-o", data)
    out = dteach.tune(data, prior="calibration/paper-dcra.yaml", seed=1, starts=1)
    cli("tune", data, "--prior", "calibration/paper-dcra.yaml", "-o", tmp_path / "T.yaml",
        "--seed", 1, "--starts", 1, "--json", tmp_path / "R.json")
    assert out["report"] == json.loads((tmp_path / "R.json").read_text())
    assert out["params"] == dteach.Params.load(tmp_path / "T.yaml")
    assert out["calibration"].startswith("recognizer:") or "recognizer:" in out["calibration"]
    # Logs in memory go the same way (tuning::make_data); one log cannot be split.
    with pytest.raises(dteach.InputError, match="two logs|fewer than two|2 logs|at least"):
        dteach.tune(dteach.read_logs(data)[:1], seed=1, starts=1)


def test_identify_equals_the_cli(cli, tmp_path):
    ex = tmp_path / "ex.h5"
    cli("synth", "excitation", "--seed", 1, "--duration", 8, "--taps", 0, "-o", ex)
    init = "calibration/panda-perturbed.yaml"
    out = dteach.identify(ex, init)
    cli("identify", ex, "--init", init, "-o", tmp_path / "id.yaml", "--json", tmp_path / "id.json")
    assert out["report"] == json.loads((tmp_path / "id.json").read_text())
    assert out["calibration"] == (tmp_path / "id.yaml").read_text()
    assert out["report"]["status"] == "converged"
    with pytest.raises(dteach.ConfigError, match="inertial, friction, elasticity"):
        dteach.identify(ex, init, what="mass")


def test_simulate_a_missing_scenario_file(tmp_path):
    """simulate("nope.yaml") read the name as YAML text: "scenario text, line 1, column 1: top
    level: must be a map"."""
    for name in ("nope.yaml", "scenarios/Nope.YML", str(tmp_path / "nope"), tmp_path / "nope.yaml"):
        with pytest.raises(dteach.IoError, match=rf"^file '{name}': does not exist$"):
            dteach.simulate(name)
    # One-line YAML text is still text, path separator or not.
    assert dteach.simulate("{name: tiny/one, duration_s: 0.5}").name == "tiny/one"
    assert dteach.simulate("{name: x.yaml, duration_s: 0.5}").name == "x.yaml"


def test_identify_refuses_an_empty_holdout_before_the_fit(cli, tmp_path):
    """holdout=[] ran the whole fit, then said "no link log among the inputs (only motor logs)"."""
    ex = tmp_path / "ex.h5"
    cli("synth", "excitation", "--seed", 1, "--duration", 8, "--taps", 0, "-o", ex)
    ticks = []
    for empty in ([], ()):
        with pytest.raises(dteach.InputError, match=r"^identify holdout: an empty list; give the held-out "
                                                    r"logs .*, or None for no holdout$"):
            dteach.identify(ex, "calibration/panda-perturbed.yaml", holdout=empty,
                            progress=lambda done, total: ticks.append(done))
    assert ticks == []  # not one Ceres solve
    with pytest.raises(dteach.IoError, match=r"does not exist"):
        dteach.identify(ex, "calibration/panda-perturbed.yaml", holdout=[tmp_path / "none.h5"],
                        progress=lambda done, total: ticks.append(done))
    assert ticks == []
