"""Shared fixtures of the dteach Python tests: the CLI binary the module is compared against
(DTEACH_CLI, set by tests/python/CMakeLists.txt) and the source tree (the working directory)."""
import json
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(__file__).resolve().parents[2]
DEMO = "datasets/demo/demo.csv"
CI = "datasets/ci/sim.h5"


@pytest.fixture(scope="session")
def cli():
    """Runs the dteach binary; returns its stdout (stderr goes to the failure message)."""
    exe = os.environ.get("DTEACH_CLI")
    if not exe:
        pytest.fail("DTEACH_CLI is not set (run through ctest)")

    def run(*args, check=True):
        r = subprocess.run([exe, *map(str, args)], cwd=SOURCE, capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"dteach {' '.join(map(str, args))} failed ({r.returncode}): {r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """The JSON document a command writes with `--json -`."""
    return lambda *args: json.loads(cli(*args, "--json", "-").stdout)


@pytest.fixture(autouse=True)
def _in_source_tree(monkeypatch):
    # Paths as the README gives them (datasets/..., calibration/...), as the CLI is run.
    monkeypatch.chdir(SOURCE)
