"""The viewer's worker loads the ray-tree kernel after the first image, not before it (but
beside the image kernel's compile where a child process does that)."""

import threading
from types import SimpleNamespace

import pytest

from tracer import compile_apart
from tracer.progressive import Progress
from viewer import requests
from viewer.state import ViewerState


def test_the_ray_tree_kernel_loads_once_the_first_image_is_up(monkeypatch):
    loaded = threading.Event()
    monkeypatch.setattr(requests, "trace_pixel", lambda *args: loaded.set())
    image_up = threading.Event()
    asks = requests.RayRequests(warm_up_after=image_up.is_set)
    try:
        assert not loaded.wait(0.3)              # numba compiles one function at a time: the image first
        assert not asks.wait_idle(0.01)
        image_up.set()
        assert asks.wait_idle(10) and loaded.is_set()
        assert asks.take() == []                 # the warm-up is no answer anyone asked for
    finally:
        asks.close()


def test_closing_while_the_warm_up_waits_ends_it_without_loading(monkeypatch):
    loaded = threading.Event()
    monkeypatch.setattr(requests, "trace_pixel", lambda *args: loaded.set())
    asks = requests.RayRequests(warm_up_after=lambda: False)
    closer = threading.Thread(target=asks.close)
    closer.start()
    closer.join(10)                              # not WARM_UP_WAIT (120 s)
    assert not closer.is_alive()
    assert not loaded.is_set()


def test_a_tree_asked_for_ends_the_wait(monkeypatch):
    """A click before the first image needs the ray-tree kernel at once."""
    calls = []
    monkeypatch.setattr(requests, "trace_pixel", lambda *args: calls.append("warm-up"))
    monkeypatch.setattr(requests, "trace_tree", lambda scene, pixel, extent: calls.append("tree") or "a tree")
    asks = requests.RayRequests(warm_up_after=lambda: False)
    try:
        asks.ask_tree(None, (0, 0), 1.0)
        assert asks.wait_idle(10)
        assert calls == ["warm-up", "tree"]
        assert [r.value for r in asks.take()] == ["a tree"]
    finally:
        asks.close()


@pytest.mark.parametrize("generation, state, images, ready", [
    (0, "idle", 0, False),          # the first image's job not started yet: it will be
    (1, "starting", 0, False),      # packing and compiling the image kernel
    (1, "running", 0, False),
    (1, "running", 1, True),        # the coarse pass is up
    (2, "cancelled", 0, True),      # no image on its way
    (1, "failed", 0, True),
])
def test_the_viewer_lets_the_warm_up_start_once_the_image_kernel_is_done(generation, state, images, ready):
    progressive = SimpleNamespace(image_generation=images, progress=Progress(generation=generation, state=state))
    assert ViewerState._ray_tree_kernel_may_load(SimpleNamespace(progressive=progressive)) is ready


def test_the_warm_up_starts_while_a_child_process_compiles_the_image_kernel(monkeypatch):
    """The image kernel compiling in a child (tracer.compile_apart) leaves this process's
    numba free: the ray-tree kernel may load beside it, before the first image is up."""
    progressive = SimpleNamespace(image_generation=0, progress=Progress(generation=1, state="starting"))
    state = SimpleNamespace(progressive=progressive)
    assert ViewerState._ray_tree_kernel_may_load(state) is False
    monkeypatch.setattr(compile_apart, "_in_child", SimpleNamespace(is_set=lambda: True))
    assert ViewerState._ray_tree_kernel_may_load(state) is True
