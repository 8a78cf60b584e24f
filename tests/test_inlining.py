"""numba's inliner with fewer IR copies (tracer.inlining): the same code, or numba left as it was."""

import math

import pytest
from numba import njit
from numba.core import inline_closurecall

import tracer.kernel  # noqa: F401 -- installs the inliner change, as the kernel does
from tracer import inlining


@njit(inline="always")
def _clamp(x, lo, hi):
    if x < lo:
        return lo
    return hi if x > hi else x


@njit(inline="always")
def _norm_clamped(v, lo, hi):
    s = 0.0
    for k in range(3):                    # a loop, a branch and a tuple, inlined twice over
        s += _clamp(v[k], lo, hi) ** 2
    return math.sqrt(s), _clamp(s, lo, hi)


@njit(inline="always")
def _pick(v, which):
    if which == 0:
        return _norm_clamped(v, -1.0, 1.0)
    total = 0.0
    for k in range(which):
        total += _norm_clamped(v, -float(k), float(k))[0]
    return total, -total


@njit
def _outer(v, which):
    a = _pick(v, which)
    b = _norm_clamped((v[2], v[0], v[1]), 0.0, 2.0)
    return a[0] + b[0], a[1] - b[1]


def test_the_kernels_numba_gets_the_change():
    """The numba this suite runs with is one the change was written for: if a release
    moves its inliner, this says so (the kernel still works, only compiles slower)."""
    assert inlining.installed is True, inlining.installed
    assert inline_closurecall.InlineWorker.inline_function.__module__ == "tracer.inlining"


@pytest.mark.parametrize("which", [0, 1, 3])
@pytest.mark.parametrize("v", [(0.5, -2.0, 3.0), (0.0, 0.0, 0.0), (-7.0, 1e-3, 0.25)])
def test_nested_inlined_functions_compute_what_python_does(v, which):
    assert _outer(v, which) == _outer.py_func(v, which)


def test_a_numba_whose_inliner_differs_is_left_as_it_is(monkeypatch):
    monkeypatch.setattr(inlining, "installed", "not yet")
    monkeypatch.setattr(inlining, "_REPLACEMENTS", inlining._REPLACEMENTS + (("no such line\n", "x"),))
    before = inline_closurecall.InlineWorker.inline_ir
    reason = inlining.install()
    assert isinstance(reason, str) and "differs" in reason
    assert inline_closurecall.InlineWorker.inline_ir is before
