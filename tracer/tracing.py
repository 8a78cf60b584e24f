"""Drive the compiled kernel: whole images, any set of pixels and samples, one pixel's tree.

The kernel (:mod:`tracer.kernel`) is imported on first use, so ``import tracer``
stays light. Its first compile on a machine takes seconds (then it is cached on
disk); that is announced on stderr instead of passing in silence.
"""

from __future__ import annotations

import functools
import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from tracer import compile_apart, layout as L
from tracer.pack import Packed, pack, precision_of
from tracer.scene import Scene

#: Rows of ray tree kept per pixel before recording stops (and says so).
MAX_RECORDED_RAYS = 20_000


@dataclass
class RayCounts:
    """Rays traced, by kind (slide 17)."""

    primary: int = 0
    reflected: int = 0
    transmitted: int = 0
    shadow: int = 0

    @property
    def total(self) -> int:
        return self.primary + self.reflected + self.transmitted + self.shadow

    def add(self, counts: np.ndarray) -> None:
        p, r, t, s = (int(x) for x in counts)
        self.primary += p
        self.reflected += r
        self.transmitted += t
        self.shadow += s

    def as_dict(self) -> dict:
        return {"primary": self.primary, "reflected": self.reflected,
                "transmitted": self.transmitted, "shadow": self.shadow, "total": self.total}


@dataclass
class RenderResult:
    image: np.ndarray                 # (height, width, 3) float64, linear, unclamped
    rays: RayCounts = field(default_factory=RayCounts)
    seconds: float = 0.0              # tracing only, compile excluded

    @property
    def rays_per_second(self) -> float:
        return self.rays.total / self.seconds if self.seconds > 0 else 0.0

    def stats(self) -> dict:
        return {"rays": self.rays.as_dict(), "seconds": round(self.seconds, 6),
                "rays_per_second": round(self.rays_per_second, 1)}


_kernels: dict = {}
_compiled: set[str] = set()


def kernel(precision: str = "float64"):
    """The compiled kernel module (imports numba on first use): the model's float64
    one, or its float32 build (:mod:`tracer.float32`, images only)."""
    if precision not in _kernels:
        if precision == "float64":
            from tracer.kernel import trace  # noqa: PLC0415 -- numba only when tracing
        else:
            from tracer.float32.kernel import trace  # noqa: PLC0415
        _kernels[precision] = trace
    return _kernels[precision]


def _announce_compile(what: str, run, stream=None):
    """Run ``run()`` (a first call that compiles); say so if it takes long."""
    if what in _compiled:
        return run()
    stream = stream if stream is not None else sys.stderr
    start = time.perf_counter()
    timer = threading.Timer(0.5, lambda: print(
        f"raytree: compiling the {what} kernel (first run on this machine; cached afterwards)...",
        file=stream, flush=True))
    timer.start()
    try:
        result = run()
    finally:
        timer.cancel()
    elapsed = time.perf_counter() - start
    if elapsed > 0.5:
        print(f"raytree: compiled the {what} kernel in {elapsed:.1f} s", file=stream, flush=True)
    _compiled.add(what)
    return result


def _threads() -> int:
    """The threads an image is traced on: numba's setting (``NUMBA_NUM_THREADS``, or
    ``numba.set_num_threads`` in the calling thread), all the cores by default."""
    import numba  # noqa: PLC0415
    return numba.get_num_threads()


#: Runs of pixels (kernel.batch.BATCH each) a worker thread must have for a call to
#: start one, 512 pixels: waking a thread takes 50-100 µs here, 64 pixels of the Whitted
#: image 10-50 µs (with 256 pixels a thread, 512 sky-heavy pixels took 0.15 ms on 2
#: threads, 0.07 on 1).
RUNS_PER_WORKER = 4


def workers_for(pixels: int) -> int:
    """The threads :func:`render_pixels` traces ``pixels`` pixels on: all of them, but at
    least RUNS_PER_WORKER runs each (a small call stays in the calling thread)."""
    from tracer.kernel.batch import BATCH  # noqa: PLC0415 -- numba only when tracing
    return max(1, min(_threads(), -(-pixels // BATCH) // RUNS_PER_WORKER))


_helpers: dict[int, ThreadPoolExecutor] = {}
_helpers_lock = threading.Lock()
# A forked child has none of its parent's threads: it starts pools of its own.
os.register_at_fork(after_in_child=_helpers.clear)


def _side_by_side(job, workers: int) -> None:
    """``job(w)`` for w = 0..workers−1 at once: w = 0 in this thread, the others in a pool
    of threads kept for the next call. The kernel does not hold the GIL (nogil), so
    Python threads run it in parallel; numba's own parallel loop would do the same, but
    it made the image kernel's first compile ~7 s longer (docs/speed.md)."""
    if workers == 1:
        job(0)
        return
    with _helpers_lock:
        pool = _helpers.get(workers)
        if pool is None:
            pool = _helpers[workers] = ThreadPoolExecutor(workers - 1, thread_name_prefix="raytree-kernel")
    others = [pool.submit(job, w) for w in range(1, workers)]
    try:
        job(0)
    finally:
        for other in others:
            other.result()


def render_pixels(packed: Packed, pixels: np.ndarray, s0: int, s1: int,
                  rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sums of samples s0..s1−1 for each (i, j) row of ``pixels``; and rays by kind.

    The building block of whole images and of progressive passes (any pixel set,
    any sample range), in the precision ``packed`` was made for. Releases the GIL while it runs.
    Pixel k's sums are row k of the result, or row ``rows[k]`` (a permutation of
    0..n−1: pixels traced in one order, written in another).
    """
    precision = precision_of(packed)
    k = kernel(precision)
    pixels = np.ascontiguousarray(pixels, dtype=np.int64).reshape(-1, 2)
    rows = np.arange(len(pixels)) if rows is None else np.ascontiguousarray(rows, dtype=np.int64)
    if rows.shape != (len(pixels),):
        raise ValueError(f"rows must give one row for each of the {len(pixels)} pixels, got shape {rows.shape}")
    out = np.empty((len(pixels), 3))          # the kernel writes every row
    workers = workers_for(len(pixels))        # each takes the next run of pixels left
    work = k.work_for(packed, workers)
    # rays by kind (4), then the unused recording counters: 16 a row, so two threads never share a cache line
    counts = np.zeros((workers, 16), np.int64)
    next_run = np.zeros(1, np.int64)
    what = "image" if precision == "float64" else f"{precision} image"
    if what not in _compiled:               # loaded from numba's cache, or compiled apart (tracer.compile_apart)
        _announce_compile(what, lambda: compile_apart.first_call(k.render_runs, lambda: k.render_runs(
            packed, pixels[:0], 0, 0, out[:0], rows[:0], *work[0], counts, np.zeros(1, np.int64), 0), precision))
    _side_by_side(lambda w: k.render_runs(packed, pixels, s0, s1, out, rows, *work[w], counts, next_run, w), workers)
    return out, counts[:, :4].sum(axis=0)


def all_pixels(width: int, height: int) -> np.ndarray:
    """Every (i, j) of the image, row by row."""
    pixels = np.empty((height, width, 2), np.int64)
    pixels[..., 0], pixels[..., 1] = np.arange(width), np.arange(height)[:, None]
    return pixels.reshape(-1, 2)


#: The tiles :func:`tiled_pixels` orders pixels by: 8 × 8, half of one of the kernel's runs.
TILE = 8


@functools.lru_cache(maxsize=4)
def tiled_pixels(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Every (i, j) of the image tile by tile (TILE × TILE, row by row within each, the
    tiles row by row; those at the right and bottom edges cut short), and each one's
    number row by row (j·width + i: the row :func:`render_pixels` writes it to).
    Neighbouring rays meet the same nodes of a mesh's hierarchy: traced a tile at a
    time, those nodes are still in cache (the knot scene ~10% faster than row by row).

    Kept for the last few sizes and shared between calls: not to be modified (they are
    left writeable, as the kernel is compiled for writeable arrays)."""
    up = lambda n: -(-n // TILE) * TILE  # noqa: E731
    grid = np.full((up(height), up(width)), -1, np.int64)
    grid[:height, :width] = np.arange(width * height).reshape(height, width)
    order = grid.reshape(up(height) // TILE, TILE, up(width) // TILE, TILE).transpose(0, 2, 1, 3).ravel()
    order = order[order >= 0]
    return np.stack([order % width, order // width], axis=1), order


def render(scene: Scene, progress=None, offset_scale: float | None = None,
           precision: str = "float64") -> RenderResult:
    """Trace the whole image: I for every pixel, averaged over its samples (slides 11–31).

    ``progress(done, total)`` is called after each band of rows, if given.
    Returns linear float64 values, shape (height, width, 3), never clamped.
    ``precision="float32"`` traces with the float32 build of the kernel, to see what
    single precision does (less exact, and no faster here: docs/speed.md); the default
    is the model's float64.
    """
    width, height = scene.image.width, scene.image.height
    spp = scene.render.samples_per_pixel
    packed = pack(scene, offset_scale, precision)
    render_pixels(packed, np.zeros((0, 2), np.int64), 0, 0)  # compile (or load) before the clock starts
    counts = RayCounts()
    band = height if progress is None else max(1, height // 20)
    start = time.perf_counter()
    bands = []
    for j0 in range(0, height, band):
        j1 = min(height, j0 + band)
        pixels, rows = tiled_pixels(width, j1 - j0)
        out, c = render_pixels(packed, pixels + (0, j0) if j0 else pixels, 0, spp, rows)
        bands.append(out.reshape(j1 - j0, width, 3))
        counts.add(c)
        if progress is not None:
            progress(j1, height)
    sums = bands[0] if len(bands) == 1 else np.concatenate(bands)
    if spp > 1:
        sums /= spp                             # the mean; x / 1 is x, so one sample needs no pass
    seconds = time.perf_counter() - start
    return RenderResult(image=sums, rays=counts, seconds=seconds)


def render_image(scene: Scene) -> np.ndarray:
    """Just the image of :func:`render`."""
    return render(scene).image


def record_pixel(packed: Packed, i: int, j: int, spp: int, max_rays: int = MAX_RECORDED_RAYS):
    """Trace pixel (i, j) with recording on: (colour sum, node rows, shadow rows, truncated, counts)."""
    k = kernel()
    nodes = np.zeros((max_rays, L.NODE_FIELDS))
    shadows = np.zeros((max_rays, L.SHADOW_FIELDS))
    rc = np.zeros(3, np.int64)
    counts = np.zeros(4, np.int64)
    stack = k.stack_for(int(packed.ip[L.IP_MAX_DEPTH]))
    rgb = _announce_compile("ray-tree", lambda: k.trace_pixel(
        packed, i, j, 0, spp, stack, nodes, shadows, rc, True, counts))
    return (np.array(rgb), nodes[:rc[L.RC_NODES]].copy(), shadows[:rc[L.RC_SHADOWS]].copy(),
            bool(rc[L.RC_TRUNCATED]), counts)
