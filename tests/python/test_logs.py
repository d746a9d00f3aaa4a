"""Logs: the readers' arrays and metadata, pandas, write_log against `dteach convert`, errors."""
import filecmp
import subprocess
import sys

import numpy as np
import pytest

import dteach
from conftest import CI, DEMO


def test_read_demo_arrays_and_metadata():
    lg = dteach.read_log(DEMO)
    # datasets/demo/demo.csv: 60 s at 100 Hz (header comments), 7 joints, tau_ext and state.
    assert len(lg) == 6001 and lg.dof == 7
    assert lg.t.shape == (6001,) and lg.q.shape == (6001, 7) and lg.tau_ext.shape == (6001, 7)
    assert lg.tau_J is None and lg.tau_ext_true is None
    assert lg.t[0] == 0.0 and lg.t[-1] == pytest.approx(60.0)
    assert lg.meta["nominal_rate_hz"] == 100.0 and lg.meta["robot"] == "synthetic-signal"
    assert lg.meta["synth_seed"] == "16"  # an extra key, verbatim
    assert not lg.t.flags.writeable
    # The first data row of the file, as text.
    with open(DEMO) as f:
        row = next(l for l in f if l[0].isdigit()).strip().split(",")
    # Columns: t, q1..q7, dq1..dq7, tau_ext1..tau_ext7, state.
    assert lg.q[0, 0] == float(row[1]) and lg.tau_ext[0, 6] == float(row[21])
    assert dteach.STATE_NAMES[lg.state[0]] == row[22]


def test_labels_from_the_sidecar():
    lg = dteach.read_log(DEMO)
    with open("datasets/demo/demo.labels.csv") as f:
        lines = [l.strip().split(",") for l in f if l.strip() and not l.startswith("#")][1:]
    assert len(lg.labels) == len(lines) == 15
    assert lg.labels.dtype == dteach.LABEL_DTYPE
    first = lines[0]
    assert lg.labels[0]["kind"] == first[0]
    assert lg.labels[0]["t_start"] == float(first[1]) and lg.labels[0]["t_end"] == float(first[2])


def test_to_pandas():
    lg = dteach.read_log(DEMO)
    df = lg.to_pandas()
    assert list(df.columns[:3]) == ["t", "q1", "q2"] and "tau_ext7" in df.columns
    assert str(df["state"].dtype) == "category"
    assert (df["state"].astype(str).to_numpy() == np.asarray(dteach.STATE_NAMES)[lg.state]).all()
    assert df.attrs["meta"]["name"] == "demo" and len(df.attrs["labels"]) == 15
    assert np.array_equal(df["dq3"].to_numpy(), lg.dq[:, 2])


def test_write_log_is_bit_identical_to_convert(cli, tmp_path):
    # CSV -> HDF5: the module's write_log of the CSV log and `dteach convert` give the same bytes.
    lg = dteach.read_log(DEMO)
    dteach.write_log(lg, tmp_path / "py.h5")
    cli("convert", DEMO, "-o", tmp_path / "cli.h5")
    assert filecmp.cmp(tmp_path / "py.h5", tmp_path / "cli.h5", shallow=False)
    # HDF5 -> CSV, with the labels sidecar.
    back = dteach.read_log(tmp_path / "cli.h5")
    dteach.write_log(back, tmp_path / "py.csv")
    cli("convert", tmp_path / "cli.h5", "-o", tmp_path / "back.csv")
    assert filecmp.cmp(tmp_path / "py.csv", tmp_path / "back.csv", shallow=False)
    assert filecmp.cmp(tmp_path / "py.labels.csv", tmp_path / "back.labels.csv", shallow=False)
    # And the CSV written back is the shipped one, byte for byte (shortest round-trip doubles).
    assert filecmp.cmp(tmp_path / "py.csv", DEMO, shallow=False)


def test_several_logs_of_a_dataset():
    refs = dteach.list_logs(CI)
    assert len(refs) == 22 and refs[0] == (CI, "sim_000000")  # the shipped CI dataset
    one = dteach.read_log(CI, log=refs[3][1])
    assert one.name == refs[3][1] and one.file == CI
    assert len(dteach.read_logs(CI)) == 22
    with pytest.raises(dteach.InputError, match="holds 22 logs"):
        dteach.read_log(CI)


def test_log_from_arrays_round_trip(tmp_path):
    n, dof = 50, 2
    t = np.arange(n) * 0.01
    q = np.zeros((n, dof))
    tau = np.sin(t)[:, None] * np.ones(dof)
    lg = dteach.Log(t, q, q, tau_ext=tau, state=["locked"] * 25 + ["force_free"] * 25,
                    labels=[dteach.Label("push", 0.1, 0.2, 1)], meta={"name": "mine", "robot": "toy", "note": 3})
    assert lg.state[-1] == dteach.STATE_NAMES.index("force_free")
    dteach.write_log(lg, tmp_path / "mine.h5")
    back = dteach.read_log(tmp_path / "mine.h5")
    assert np.array_equal(back.tau_ext, tau) and back.meta["note"] == "3"
    assert back.labels[0]["kind"] == "push" and back.labels[0]["joint"] == 1


def test_errors_are_dteach_exceptions(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,dq1,tau_ext1\n0,0,0,0\n0.01,0,zero,0\n")
    with pytest.raises(dteach.InputError) as e:
        dteach.read_log(bad)
    # The reader's one-line message: the file, the row and the column.
    assert str(bad) in str(e.value) and "row 3" in str(e.value) and "dq1" in str(e.value)
    assert isinstance(e.value, dteach.Error) and isinstance(e.value, ValueError)
    with pytest.raises(dteach.ConfigError, match=r"tau_ext = array of shape \(3, 2\)"):
        dteach.Log(np.arange(4.0), np.zeros((4, 2)), np.zeros((4, 2)), tau_ext=np.zeros((3, 2)))
    with pytest.raises(dteach.InputError, match="strictly increasing|increasing"):
        dteach.Log(np.array([0.0, 0.0]), np.zeros((2, 1)), np.zeros((2, 1)), tau_ext=np.zeros((2, 1)))
    with pytest.raises(dteach.ConfigError, match="CSV file holds one log"):
        dteach.write_log([dteach.read_log(DEMO)] * 2, tmp_path / "two.csv")


def test_column_maps_and_sanity(tmp_path):
    assert set(dteach.column_presets()) == {"libfranka", "franka_ros", "joint_states"}
    assert "state.q" in dteach.column_preset_text("libfranka")
    # A log whose time column is in ms read as s: the sanity check the commands run says so.
    ms = tmp_path / "ms.csv"
    rows = "".join(f"{i * 10},0,0,0\n" for i in range(20))
    ms.write_text("t,q1,dq1,tau_ext1\n" + rows)
    findings = dteach.check_sanity(ms)
    assert any(sev == "error" and "look like ms" in msg for sev, msg in findings)
    # A libfranka-style file through its preset: time in ms becomes s.
    cols = ["time"] + [f"state.q[{j}]" for j in range(7)] + [f"state.dq[{j}]" for j in range(7)] + \
           [f"state.tau_J[{j}]" for j in range(7)] + [f"state.tau_ext_hat_filtered[{j}]" for j in range(7)]
    lf = tmp_path / "franka.csv"
    lf.write_text(",".join(cols) + "\n" + "".join(f"{i},{','.join(['0'] * 28)}\n" for i in range(5)))
    try:
        mapped = dteach.read_log(lf, columns="libfranka")
    except dteach.InputError as e:  # the preset may want more columns: say which
        pytest.fail(f"libfranka preset refused a minimal file: {e}")
    assert mapped.t[1] == pytest.approx(0.001) and mapped.dof == 7


def test_read_log_of_no_path_is_an_input_error():
    """read_log([]) took the first of no paths and killed the interpreter (a segfault): run in a
    child process, so that the old crash fails this test instead of ending the run."""
    code = ("import numpy as np, dteach\n"
            "for empty in ([], (), np.array([], dtype=str)):\n"
            "    try:\n"
            "        dteach.read_log(empty)\n"
            "    except dteach.InputError as e:\n"
            "        print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, (r.returncode, r.stderr)
    lines = r.stdout.splitlines()
    assert len(lines) == 3 and all(l.startswith("read_log path: an empty sequence; expected a log file")
                                   for l in lines), r.stdout


def test_read_log_of_several_files_says_which_holds_what(tmp_path):
    """read_log([one, three]) said "file 'one.h5': holds 4 logs" though three of them are in the
    other file."""
    logs = dteach.read_logs(CI)[:4]
    one, three = tmp_path / "one.h5", tmp_path / "three.h5"
    dteach.write_log(logs[0], one)
    dteach.write_log(logs[1:], three)
    names = [lg.name for lg in logs]
    with pytest.raises(dteach.InputError) as e:
        dteach.read_log([one, three])
    assert str(e.value) == (
        f"read_log: the paths hold 4 logs in total (file '{one}': 1 log ({names[0]}); "
        f"file '{three}': 3 logs ({', '.join(names[1:])})); name one with log=NAME, or use read_logs()")
    with pytest.raises(dteach.InputError, match=rf"^file '{three}': holds 3 logs \({names[1]}, "):
        dteach.read_log(three)
    assert dteach.read_log([one, three], log=names[2]).file == str(three)
    with pytest.raises(dteach.InputError, match=rf"^file '{one}', file '{three}': no log named 'x'$"):
        dteach.read_log([one, three], log="x")


def test_state_codes_are_read_exactly():
    """numpy's cast to int32 made 2**32 + 1, 1.7 and uint64 2**63 + 1 all state 1 (locked)."""
    n = 6
    t = np.arange(n) * 0.01
    z = np.zeros((n, 1))
    make = lambda state: dteach.Log(t, z, z, tau_ext=z, state=state)
    for state, pattern in [
        (np.full(n, 2**32 + 1), r"^Log state\[0\] = 4294967297: out of range; expected a BehaviorState code 0\.\.8"),
        (np.full(n, 2**63 + 1, dtype=np.uint64), r"^Log state\[0\] = 9223372036854775809: out of range"),
        (np.full(n, 1.7), r"^Log state\[0\] = 1\.7: not a whole number; expected a BehaviorState code"),
        (np.array([1, 1, 2, 9, 1, 1]), r"^Log state\[3\] = 9: out of range"),
        (np.array([1, 1, -1, 1, 1, 1], dtype=np.int8), r"^Log state\[2\] = -1: out of range"),
        (np.array([1.0, np.nan, 1, 1, 1, 1]), r"^Log state\[1\] = nan: not a whole number"),
    ]:
        with pytest.raises(dteach.ConfigError, match=pattern):
            make(state)
    for state in (np.full(n, True), np.zeros(n, complex), np.zeros(n, "datetime64[s]")):
        with pytest.raises(TypeError, match=r"^Log state: expected BehaviorState codes \(integers\) or names"):
            make(state)
    # Whole numbers of any integer or float type are the codes they are.
    for state in (np.full(n, 2, dtype=np.uint8), np.full(n, 2, dtype=np.int64), np.full(n, 2.0), [2] * n):
        lg = make(state)
        assert lg.state.dtype == np.int32 and (lg.state == 2).all()


def test_meta_is_validated_as_a_file_is(tmp_path):
    """meta={"nominal_rate_hz": -5} (or NaN) made a Log that was recognized and scored and then
    refused by write_log, as a plain dteach.Error."""
    n = 10
    t = np.arange(n) * 0.01
    z = np.zeros((n, 1))
    for bad in (-5, float("nan"), float("inf")):
        with pytest.raises(dteach.ConfigError, match=r"^Log meta nominal_rate_hz = (-5|nan|inf): expected a "
                                                     r"finite rate >= 0 Hz \(0 = unknown\)$"):
            dteach.Log(t, z, z, tau_ext=z, meta={"nominal_rate_hz": bad})
    with pytest.raises(TypeError, match=r"^Log meta nominal_rate_hz = True: expected a number, not a bool"):
        dteach.Log(t, z, z, tau_ext=z, meta={"nominal_rate_hz": True})
    with pytest.raises(dteach.ConfigError, match=r"^Log meta: a key is empty"):
        dteach.Log(t, z, z, tau_ext=z, meta={"": "x"})
    lg = dteach.Log(t, z, z, tau_ext=z, meta={"nominal_rate_hz": 100, "name": "r"})
    dteach.write_log(lg, tmp_path / "ok.h5")
    assert dteach.read_log(tmp_path / "ok.h5").meta["nominal_rate_hz"] == 100.0
    # The HDF5 writer's refusals are about the logs given: an InputError, as the CSV writer's.
    with pytest.raises(dteach.InputError, match=r"HDF5 writer: a log of this name was already written"):
        dteach.write_log([lg, lg], tmp_path / "twice.h5")
    with pytest.raises(dteach.InputError, match=r"HDF5 writer: log name is not a valid HDF5 group name"):
        dteach.write_log(dteach.Log(t, z, z, tau_ext=z, meta={"name": "a/b"}), tmp_path / "slash.h5")


def test_arguments_of_the_wrong_type_are_named(tmp_path):
    """pybind11's "Unable to cast Python instance to C++ type" named neither the argument nor
    what was expected."""
    lg = dteach.read_log(DEMO)
    cases = [
        (lambda: dteach.read_log(DEMO.encode()), r"^read_log path = b'datasets/demo/demo\.csv': expected a "
                                                 r"path \(str or os\.PathLike\) or a sequence of them, not bytes"),
        (lambda: dteach.read_logs([CI, 3]), r"^read_logs paths\[1\] = 3: expected a path \(str or os\.PathLike\)$"),
        (lambda: dteach.list_logs(3), r"^list_logs paths = 3: expected a path"),
        (lambda: dteach.score([lg, "x.h5"]), r"^score logs\[0\] = <dteach\.Log 'demo'.*: expected a path; a list "
                                             r"of logs is all paths or all dteach\.Log objects, not a mix$"),
        (lambda: dteach.write_log(DEMO, tmp_path / "x.h5"), r"^write_log log = 'datasets/demo/demo\.csv': "
                                                            r"expected a dteach\.Log or a list of them"),
        (lambda: dteach.write_log([lg, "x"], tmp_path / "x.h5"), r"^write_log log\[1\] = 'x': expected a dteach\.Log"),
        (lambda: dteach.write_log(lg, 3), r"^write_log path = 3: expected a path \(str or os\.PathLike\)$"),
        (lambda: dteach.tune(CI, prior=3), r"^tune prior = 3: expected a dteach\.Params, a dteach\.ParamSets, a "
                                           r"calibration file or None"),
    ]
    for call, pattern in cases:
        with pytest.raises(TypeError, match=pattern):
            call()


def test_a_file_that_cannot_be_opened_is_an_io_error(tmp_path):
    """docs/python.md: a file the system refuses is a dteach.IoError (an OSError); a missing one
    was an InputError. Bad content, a directory, stay InputError."""
    missing = tmp_path / "missing"
    for call, name in [(lambda: dteach.read_log("/nonexistent/x.csv"), "/nonexistent/x.csv"),
                       (lambda: dteach.read_log(missing / "x.h5"), missing / "x.h5"),
                       (lambda: dteach.read_logs([DEMO, missing / "y.csv"]), missing / "y.csv"),
                       (lambda: dteach.check_sanity(missing / "z.csv"), missing / "z.csv"),
                       (lambda: dteach.Params.load("/nonexistent.yaml"), "/nonexistent.yaml"),
                       (lambda: dteach.ParamSets.load(missing / "c.yaml"), missing / "c.yaml"),
                       (lambda: dteach.Model.load(missing / "m.yaml"), missing / "m.yaml")]:
        with pytest.raises(dteach.IoError, match=rf"^file '{name}': (does not exist|cannot open)") as e:
            call()
        assert isinstance(e.value, OSError) and isinstance(e.value, dteach.Error)
        assert not isinstance(e.value, dteach.InputError)
    with pytest.raises(dteach.InputError, match="is a directory") as e:
        dteach.Params.load(tmp_path)
    assert not isinstance(e.value, dteach.IoError)
    bad = tmp_path / "bad.yaml"
    bad.write_text("recognizer: {a: x}\n")
    with pytest.raises(dteach.InputError) as e:
        dteach.Params.load(bad)
    assert not isinstance(e.value, dteach.IoError)
