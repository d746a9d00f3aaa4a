"""docs/python.md's worked example and the README's Python section run as they are written; the
package installs with `cmake --install --component python` and imports from there."""
import os
import pathlib
import re
import subprocess
import sys
import types

import numpy as np
import pytest

from conftest import SOURCE


def blocks(doc, lang, after=None):
    text = (SOURCE / doc).read_text()
    if after:
        text = text[text.index(after):]
        text = text[:text.find("\n## ", 1)] if "\n## " in text[1:] else text
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


class Recorder:
    """Stands in for matplotlib when it is not installed: records the calls of the example."""

    def __init__(self):
        self.plots, self.saved, self.backend = [], [], None

    def module(self):
        rec = self
        mpl = types.ModuleType("matplotlib")
        mpl.use = lambda b: setattr(rec, "backend", b)
        pyplot = types.ModuleType("matplotlib.pyplot")

        class Ax:
            def plot(self, x, y, **kw):
                rec.plots.append((np.asarray(x), np.asarray(y), kw))

            def __getattr__(self, name):  # axhline, axvspan, legend, ...
                if name.startswith("_"):
                    raise AttributeError(name)
                return lambda *a, **k: None

        class Fig:
            def savefig(self, path, **kw):
                pathlib.Path(path).write_bytes(b"recorded")
                rec.saved.append(path)

        def subplots(n, m, squeeze=True, **kw):
            axes = np.empty((n, m), dtype=object)
            for i in range(n):
                for k in range(m):
                    axes[i, k] = Ax()
            return Fig(), axes

        pyplot.subplots = subplots
        mpl.pyplot = pyplot
        return mpl, pyplot


def test_worked_example_runs(tmp_path, monkeypatch):
    (code,) = [b for b in blocks("docs/python.md", "python") if "savefig" in b]
    rec = Recorder()
    try:
        import matplotlib  # noqa: F401
        real = True
    except ImportError:
        real = False
        mpl, pyplot = rec.module()
        monkeypatch.setitem(sys.modules, "matplotlib", mpl)
        monkeypatch.setitem(sys.modules, "matplotlib.pyplot", pyplot)
    # The example's paths are the source tree's; its output goes to a scratch directory.
    for d in ("datasets", "calibration"):
        (tmp_path / d).symlink_to(SOURCE / d)
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "docs/python.md", "exec"), scope)
    assert (tmp_path / "missed.png").exists()
    assert [m["type"] for m in scope["fns"]] == ["fn"]  # the demo misses one double tap
    if not real:
        # One curve: the FN label's receptor joint's tau_ext over the label +- 0.5 s.
        (x, y, kw), = rec.plots
        fn, log = scope["fns"][0], scope["log"]
        j = fn["joint"]
        assert j == 3 and kw["label"] == "tau_ext3 [Nm]"
        sel = (log.t >= fn["t_s"] - 0.5) & (log.t <= fn["t_end_s"] + 0.5)
        assert np.array_equal(x, log.t[sel]) and np.array_equal(y, log.tau_ext[sel, 2])
        assert rec.backend == "Agg"


def test_readme_python_section(tmp_path):
    build = pathlib.Path(os.environ.get("DTEACH_BUILD_DIR", SOURCE / "build"))
    sh = blocks("README.md", "sh", after="## Python")
    py = blocks("README.md", "python", after="## Python")
    assert sh and py
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    for line in (l for b in sh for l in b.splitlines() if "PYTHONPATH=build/python" in l):
        line = line.replace("PYTHONPATH=build/python", f"PYTHONPATH={build}/python")
        r = subprocess.run(["bash", "-c", line], cwd=SOURCE, env=env, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert "F1 0.800" in r.stdout
    for code in py:
        exec(compile(code, "README.md", "exec"), {})


def test_install_component_python(tmp_path):
    build = os.environ.get("DTEACH_BUILD_DIR")
    cmake = os.environ.get("DTEACH_CMAKE", "cmake")
    if not build:
        pytest.fail("DTEACH_BUILD_DIR is not set (run through ctest)")
    r = subprocess.run([cmake, "--install", build, "--component", "python", "--prefix", tmp_path],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (init,) = tmp_path.glob("lib/python3*/*-packages/dteach/__init__.py")
    site = init.parent.parent
    assert sorted(p.name for p in init.parent.iterdir() if p.suffix == ".py") == \
        ["__init__.py", "_logs.py", "_results.py"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    r = subprocess.run([sys.executable, "-c", "import dteach; print(dteach.__file__); "
                        "print(dteach.score('datasets/demo/demo.csv').f1)"],
                       cwd=SOURCE, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    file, f1 = r.stdout.split()
    assert pathlib.Path(file).is_relative_to(tmp_path) and f1 == "0.8"
