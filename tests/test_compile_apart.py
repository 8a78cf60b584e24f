"""The image kernel's first compile in a child process (tracer.compile_apart): the process that
asked for it runs the copy numba cached, the same image as a kernel compiled in place."""

import json
import os
import subprocess
import sys

import numba
import numpy as np
import pytest

from tracer import compile_apart

_RENDER = """
import json, sys, numpy as np, tracer
from tracer.kernel import batch, trace
image = tracer.render(tracer.load_scene().with_settings(width=16, height=12)).image
np.save(sys.argv[1], image)
print(json.dumps({"trace_run compiled here": len(batch.trace_run.overloads),
                  "render_runs loaded": sum(trace.render_runs.stats.cache_hits.values())}))
"""


@pytest.mark.slow
def test_a_fresh_process_runs_the_kernel_numba_cached(tmp_path):
    """From an empty cache, the process loads the kernel a child compiled: it never compiles a
    run of pixels on its own (that version is the slower one). Compiled in place
    (RAYTREE_COMPILE_HERE), the same render shows it does, and gives the same image."""
    runs = {}
    for name, here in (("apart", ""), ("here", "1")):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / name), compile_apart.COMPILE_HERE: here}
        runs[name] = subprocess.Popen([sys.executable, "-c", _RENDER, str(tmp_path / f"{name}.npy")], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    found = {}
    for name, run in runs.items():
        out, err = run.communicate(timeout=600)
        assert run.returncode == 0, err
        found[name] = json.loads(out.strip().splitlines()[-1])
        assert "failed" not in err, err
    assert found["apart"] == {"trace_run compiled here": 0, "render_runs loaded": 1}
    assert found["here"] == {"trace_run compiled here": 1, "render_runs loaded": 0}
    assert np.array_equal(np.load(tmp_path / "apart.npy"), np.load(tmp_path / "here.npy"))


def _fresh_function():
    """A compiled function nobody has called yet, and no cache of it."""
    return numba.njit(lambda x: 2 * x)


def test_a_function_not_compiled_yet_is_compiled_in_a_child(monkeypatch):
    asked = []
    f = _fresh_function()

    def child(precision):
        asked.append((precision, compile_apart.compiling_apart()))
        f(1)             # stands in for the child writing the cache: the call below finds it
        return ""
    monkeypatch.setattr(compile_apart, "compile_in_child", child)
    monkeypatch.delenv(compile_apart.COMPILE_HERE, raising=False)
    assert compile_apart.first_call(f, lambda: f(21), "float64") == 42
    assert asked == [("float64", True)] and not compile_apart.compiling_apart()
    assert compile_apart.first_call(f, lambda: f(4), "float64") == 8     # already there: no child
    assert len(asked) == 1


def test_where_the_child_fails_it_compiles_here_and_says_so(monkeypatch, capsys):
    monkeypatch.setattr(compile_apart, "compile_in_child", lambda precision: "no cache folder")
    monkeypatch.delenv(compile_apart.COMPILE_HERE, raising=False)
    f = _fresh_function()
    assert compile_apart.first_call(f, lambda: f(5), "float64") == 10
    assert "separate process failed (no cache folder); compiling here" in capsys.readouterr().err


def test_compile_here_skips_the_child(monkeypatch):
    monkeypatch.setattr(compile_apart, "compile_in_child", lambda precision: pytest.fail("asked a child"))
    monkeypatch.setenv(compile_apart.COMPILE_HERE, "1")
    f = _fresh_function()
    assert compile_apart.first_call(f, lambda: f(3), "float64") == 6


def test_a_child_that_cannot_start_is_a_reason_not_a_crash(monkeypatch):
    monkeypatch.setattr(sys, "executable", "/nonexistent/python")
    assert "nonexistent" in compile_apart.compile_in_child("float64")
