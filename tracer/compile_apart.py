"""The image kernel's first compile, done in a child process, so that this one runs the code numba caches.

numba compiles a run of pixels (:func:`tracer.kernel.batch.trace_run`) as a function of its own,
then links a copy of it into its caller (:func:`tracer.kernel.trace.render_runs`), where LLVM
optimises it a second time and inlines calls the first pass left (a ball's shadow test, the
reflected direction): that copy is about 10% faster (docs/speed.md, "The code a process runs"). It is the
copy numba writes to its cache, and the one a process that loads the kernel from the cache runs.
But in the process that compiled, the caller's calls go to the first version, whose name was
defined first, so a user's first session, and a benchmark run from a fresh install, ran the
slower code.

So where the image kernel is not in the cache yet, :func:`first_call` has a child process compile
it (and write the cache), then loads it here. If the child fails, it compiles here, as before:
slower, never different in its numbers. ``RAYTREE_COMPILE_HERE=1`` compiles in the process
itself (the child sets it).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

#: Set (to anything but "" or "0") to compile the kernels in the calling process.
COMPILE_HERE = "RAYTREE_COMPILE_HERE"
# One first call at a time: a second thread's waits, then finds the kernel the first one loaded.
_first_calls = threading.Lock()
_in_child = threading.Event()


def compiling_apart() -> bool:
    """Is a child process compiling the image kernel for this one now? (This process's numba,
    which compiles one function at a time, is free meanwhile: the viewer compiles its ray-tree
    kernel then.)"""
    return _in_child.is_set()


class _NotCached(Exception):
    """numba was about to compile the image kernel: it is not in the cache."""


def first_call(dispatcher, call, precision: str, stream=None):
    """``call()``, the process's first call of ``dispatcher`` (the image kernel). If numba finds
    the kernel in its cache, that is all; if it would compile it, a child process compiles it
    first (it writes the cache) and ``call()`` then loads it."""
    if os.environ.get(COMPILE_HERE, "") not in ("", "0"):
        return call()
    with _first_calls:
        return _first_call(dispatcher, call, precision, stream)


def _first_call(dispatcher, call, precision: str, stream):
    from numba.core import event  # noqa: PLC0415 -- numba only when tracing

    class _Refuse(event.Listener):
        def on_start(self, e):
            if e.data is not None and e.data.get("dispatcher") is dispatcher:
                raise _NotCached

        def on_end(self, e):
            pass

    try:
        with event.install_listener("numba:compile", _Refuse()):
            return call()
    except _NotCached:
        pass
    _in_child.set()
    try:
        failure = compile_in_child(precision)
    finally:
        _in_child.clear()
    if failure:
        print(f"raytree: compiling in a separate process failed ({failure}); compiling here instead",
              file=stream if stream is not None else sys.stderr, flush=True)
    return call()


_CHILD = "from tracer.compile_apart import compile_here; compile_here"


def compile_in_child(precision: str) -> str:
    """Compile the image kernel of ``precision`` in a child process, into numba's cache (the
    one this process uses); "" when it did, else why not."""
    import numba  # noqa: PLC0415

    package_root = str(Path(__file__).resolve().parent.parent)
    env = dict(os.environ, NUMBA_CACHE_DIR=numba.config.CACHE_DIR, **{COMPILE_HERE: "1"})
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH", "")) if p)
    try:
        done = subprocess.run([sys.executable, "-c", f"{_CHILD}({precision!r})"], env=env, stdin=subprocess.DEVNULL,
                              capture_output=True, text=True, check=False)
    except OSError as error:
        return str(error)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
        return last[:200]
    return ""


def compile_here(precision: str) -> None:
    """The child's work: one empty call of the image kernel, which compiles it and caches it (a
    scene's arrays have the same types whatever it holds: one ball will do)."""
    import numpy as np  # noqa: PLC0415

    from tracer.loader import parse_scene  # noqa: PLC0415
    from tracer.pack import pack  # noqa: PLC0415
    from tracer.tracing import render_pixels  # noqa: PLC0415

    scene = parse_scene({"object": [{"shape": "sphere"}]}, "<the kernel's first compile>")
    render_pixels(pack(scene, None, precision), np.zeros((0, 2), np.int64), 0, 0)
