"""Shared helpers: scenes written inline as the dicts a TOML file parses to."""

import contextlib
import copy
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings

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


#: A mesh (a tetrahedron), a sphere scaled non-uniformly and rotated, a checkered plane,
#: a glass box (kt > 0, ior 1.5: refraction, TIR, shadows through glass) and two lights.
MIXED = {
    "camera": {"vrp": [0.0, 0.8, 0.0], "vpn": [0.1, -0.25, 1.0], "up": [0.0, 1.0, 0.0],
               "window": [-2.0, 2.0, -1.5, 1.5], "eye": [0.0, 0.0, -5.0]},
    "image": {"width": 64, "height": 48},
    "render": {"max_depth": 6, "background": [0.2, 0.3, 0.5], "ambient": [0.8, 0.8, 0.8]},
    "light": [{"position": [-4.0, 6.0, -3.0], "intensity": [0.8, 0.8, 0.7]},
              {"position": [3.0, 2.5, -1.0], "intensity": [0.3, 0.35, 0.4]}],
    "material": {
        "floor": {"color": [0.8, 0.8, 0.8], "checker": {"color2": [0.1, 0.2, 0.6], "size": 0.5},
                  "kd": 0.5, "kr": 0.2},
        "glass": {"color": [0.9, 1.0, 0.9], "ka": 0.0, "kd": 0.05, "ks": 0.05, "shininess": 100,
                  "kr": 0.1, "kt": 0.8, "ior": 1.5},
        "mirror": {"color": [0.9, 0.6, 0.3], "kd": 0.2, "ks": 0.2, "kr": 0.5, "shininess": 20},
        "matte": {"color": [0.3, 0.9, 0.4], "ka": 0.2, "kd": 0.8, "ks": 0.0},
    },
    "object": [
        {"shape": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0], "material": "floor"},
        {"shape": "box", "min": [-0.6, 0.0, 2.0], "max": [0.4, 1.2, 2.8], "material": "glass"},
        {"shape": "sphere", "center": [0.0, 0.0, 0.0], "radius": 1.0, "material": "mirror",
         "transform": {"scale": [0.9, 0.5, 0.6], "rotate": {"axis": [1.0, 1.0, 0.0], "degrees": 35.0},
                       "translate": [1.5, 0.7, 4.0]}},
        {"shape": "mesh", "material": "matte",
         "vertices": [[-2.2, 0.0, 3.5], [-1.0, 0.0, 3.2], [-1.6, 0.0, 4.4], [-1.6, 1.4, 3.7]],
         "faces": [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]},
        {"shape": "triangle", "vertices": [[-0.5, 0.3, 6.0], [1.0, 0.3, 6.5], [0.2, 2.0, 6.2]],
         "material": "mirror"},
    ],
}


@contextlib.contextmanager
def within(seconds: float):
    """Fail instead of hanging: SIGALRM interrupts a blocking call (a FIFO's open, a read)."""
    def alarm(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_raytree(argv, seconds: float = 60) -> tuple[int, str, str]:
    """``raytree ARGV`` in this process, as the command line runs it: (exit status, stdout,
    stderr). A numpy RuntimeWarning fails, and so does a call still running after ``seconds``."""
    import viewer.cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings(), within(seconds):
        warnings.simplefilter("error", RuntimeWarning)
        status = viewer.cli.main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def strict_json(text: str):
    """json.loads that refuses NaN and Infinity, which are not JSON. A tree thousands of
    levels deep needs a deeper recursion limit to be read by json, as by any reader."""
    def no_constant(name):
        raise ValueError(f"{name} is not JSON")
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 3 * text.count('"children"') + 1000))
    try:
        return json.loads(text, parse_constant=no_constant)
    finally:
        sys.setrecursionlimit(limit)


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
