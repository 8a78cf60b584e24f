"""What the tracer costs before it traces, and whether its threads really run in parallel.

* Compile: a fresh interpreter with an empty numba cache (NUMBA_CACHE_DIR) imports the
  tracer and renders a tiny image, which compiles the kernel; a second one with that
  cache loads it. Both are timed apart from any tracing.
* Parallel check: on a shared machine a kernel thread may wait for a core. The same
  image is traced with one thread and with all; the smallest call on all threads shows the launch cost.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks.machine import Timing

_PROBE = """
import json, time
t0 = time.perf_counter()
import tracer
t1 = time.perf_counter()
scene = tracer.load_scene().with_settings(width=4, height=3)
t2 = time.perf_counter()
tracer.render(scene)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "load_s": t2 - t1, "first_render_s": t3 - t2}))
"""


def _probe(cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    run = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, timeout=600)
    if run.returncode != 0:
        raise RuntimeError(run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "probe failed")
    return json.loads(run.stdout.strip().splitlines()[-1])


def compile_times(cold: bool) -> dict:
    """{"cold": probe or None, "cached": probe}: a probe is import, scene load and first
    render (compile or cache load), each in seconds, in a fresh interpreter."""
    with tempfile.TemporaryDirectory(prefix="raytree-bench-cache-") as cache:
        out = {"cold": _probe(cache) if cold else None}
        out["cached"] = _probe(cache if cold else os.environ.get("NUMBA_CACHE_DIR", "") or _kernel_cache())
    return out


def _kernel_cache() -> str:
    import numba  # noqa: PLC0415

    import tracer.kernel  # noqa: F401, PLC0415 -- sets numba's cache folder
    return numba.config.CACHE_DIR


def parallel_check(scene, repeats: int) -> dict:
    """The image traced with 1 thread and with all (medians of ``repeats``), and, with
    each, the smallest call that uses them all (tracing.RUNS_PER_WORKER runs of BATCH pixels
    a thread): a call that waits milliseconds waits for a busy core."""
    import numba  # noqa: PLC0415

    from benchmarks.sweep import SceneTracer, Setting  # noqa: PLC0415
    from tracer import tracing  # noqa: PLC0415

    tr = SceneTracer(scene, scene.image.width, scene.image.height)
    setting = Setting(spp=1, max_depth=scene.render.max_depth)
    packed = tr.packed_for(setting)
    threads = numba.get_num_threads()
    smallest = tr.pixels[:tracing.RUNS_PER_WORKER * tracing.kernel().BATCH * threads]   # the smallest call on all
    out = {"threads": threads, "launch_pixels": len(smallest)}
    try:
        for n in sorted({1, threads}):
            numba.set_num_threads(n)
            image, launch = Timing(), Timing()
            for _ in range(repeats):
                image.runs.append(tr.render(setting)[2])
            for _ in range(20):
                start = time.perf_counter()
                tracing.render_pixels(packed, smallest, 0, 1)
                launch.runs.append(time.perf_counter() - start)
            out[n] = {"image": image, "launch": launch}
    finally:
        numba.set_num_threads(threads)
    out["speedup"] = out[1]["image"].median / out[threads]["image"].median
    out["launch_ms"] = float(np.median(out[threads]["launch"].runs)) * 1e3
    return out
