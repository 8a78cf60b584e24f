"""Shared helpers: scenes written inline as the dicts a TOML file parses to."""

import contextlib
import copy
import os
import shutil
import subprocess

import numpy as np
import pytest

import tracer


def pytest_addoption(parser):
    parser.addoption("--update-snapshots", action="store_true", default=False,
                     help="write the goldens of tests/snapshots anew (on purpose, never by default; the "
                          "pixel goldens only on Mesa llvmpipe): docs/snapshots.md")


@pytest.fixture(scope="session")
def update_snapshots(request) -> bool:
    return request.config.getoption("--update-snapshots")


def make_scene(data: dict, name: str = "test.toml") -> tracer.Scene:
    return tracer.parse_scene(copy.deepcopy(data), name)


def pixel_color(scene: tracer.Scene, i: int, j: int) -> np.ndarray:
    return np.array(tracer.trace_pixel(scene, i, j).color)


@pytest.fixture(scope="session")
def whitted():
    return tracer.load_scene()


#: A camera at the origin looking along +z with an odd pixel count, so pixel
#: (1, 1) of a 3x3 image goes exactly through the window centre.
AXIS_CAMERA = {
    "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "up": [0, 1, 0],
               "window": [-1, 1, -1, 1], "eye": [0, 0, -2]},
    "image": {"width": 3, "height": 3},
}


@pytest.fixture
def xvfb_display():
    """Start Xvfb on a display it picks itself (-displayfd: race-free); always stop it."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb not installed (apt-get install -y xvfb xdotool)")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "1280x720x24",
                             "-nolisten", "tcp"], pass_fds=(write_fd,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    try:
        with os.fdopen(read_fd) as pipe:  # Xvfb writes the number once it accepts clients
            number = pipe.readline().strip()
        if not number:
            pytest.skip(f"Xvfb did not start (exit code {proc.poll()})")
        yield f":{number}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@contextlib.contextmanager
def gl_target(size=(640, 360), scale=1.0):
    """The one place tests make a GL context: an EGL framebuffer on Mesa llvmpipe (pixel
    checks are pinned to it; anything else skips), error-free before and after."""
    try:
        from viewer.gl.context import Offscreen
        target = Offscreen(size, scale=scale)
    except Exception as exc:  # noqa: BLE001 -- no EGL, no libEGL: nothing to test here
        pytest.skip(f"no EGL context: {exc}")
    try:
        renderer = target.ctx.info["GL_RENDERER"]
        if "llvmpipe" not in renderer:
            pytest.skip(f"pixel checks are pinned to Mesa llvmpipe, got {renderer!r}")
        assert target.ctx.error == "GL_NO_ERROR"
        yield target
        assert target.ctx.error == "GL_NO_ERROR"
    finally:
        target.close()


class HeldTrace:
    """A stand-in for ``tracer.trace_pixel`` in the viewer's jobs (monkeypatch
    ``viewer.jobs.trace_pixel``): it records each call's pixel and thread, and holds the
    pixels in ``hold`` until ``release(pixel)``, so a test can see what happens meanwhile."""

    def __init__(self, hold=()):
        import threading

        self.calls: list[tuple[int, int]] = []
        self.threads: set[str] = set()
        self.entered = {tuple(p): threading.Event() for p in hold}
        self._released = {tuple(p): threading.Event() for p in hold}

    def __call__(self, scene, i, j, **kwargs):
        import threading

        self.calls.append((i, j))
        self.threads.add(threading.current_thread().name)
        if (i, j) in self.entered:
            self.entered[(i, j)].set()
            assert self._released[(i, j)].wait(30), f"pixel ({i}, {j}) was never released"
        return tracer.trace_pixel(scene, i, j, **kwargs)

    def wait_entered(self, pixel, timeout=30.0) -> None:
        assert self.entered[tuple(pixel)].wait(timeout), f"pixel {pixel} was never traced"

    def release(self, pixel) -> None:
        self._released[tuple(pixel)].set()
