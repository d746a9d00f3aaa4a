"""Logs: the readers' arrays and metadata, pandas, write_log against `dteach convert`, errors."""
import filecmp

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
