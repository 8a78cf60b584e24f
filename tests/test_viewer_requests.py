"""The viewer's worker loads the ray-tree kernel after the first image, not before it."""

import threading

from viewer import requests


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
