"""Progressive rendering for the image pane: a coarse image at once, then every pixel, then more samples.

The passes give each pixel each of its samples exactly once, in sample order
(slide 31: sample m of pixel (i, j), m = 0 … s−1 over a k × k grid), so the
finished image equals ``tracer.render(scene).image`` bit for bit:

1. ``coarse``       sample 0 of pixels (8a, 8b), shown as 8 × 8 blocks;
2. ``full``         sample 0 of every other pixel, shown at full resolution;
3. ``sample m+1/s`` sample m of every pixel (m = 1 … s−1), shown as the running
                    mean Σ/count per pixel.

One worker thread makes every kernel call (numba's parallel kernels want one
launcher). A compiled call cannot be interrupted, so the work goes in batches of
about 30 ms and a cancel or a new ``start`` takes effect between two of them.
GL-free and imgui-free: the UI thread reads ``version`` each frame and uploads
``image`` to its texture only when the version changed.

    renderer = ProgressiveRenderer()
    renderer.start(scene)          # returns at once
    ... each frame: if renderer.version != shown: upload(renderer.image)
    renderer.close()               # no thread left behind

Do not call ``tracer.render`` from another thread while a job runs: parallel
kernels should be launched from one thread only.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from tracer import tracing
from tracer.pack import pack
from tracer.scene import Scene
from tracer.tracing import RayCounts

#: Side of the coarse pass's blocks: it traces pixel (8a, 8b) for the block at (8a, 8b).
COARSE_BLOCK = 8
#: Seconds one kernel call should take: long enough to keep the cores busy, short
#: enough that a cancel is felt within a frame or two.
TARGET_SECONDS = 0.03


@dataclass(frozen=True)
class Pass:
    """One sweep: sample ``sample`` of each (i, j) row of ``pixels``, shown in ``block`` × ``block`` squares."""

    name: str
    pixels: np.ndarray   # (N, 2) int64, columns (i, j)
    sample: int
    block: int = 1


def plan_passes(width: int, height: int, spp: int, block: int = COARSE_BLOCK) -> list[Pass]:
    """The passes of a job: coarse, full, then one per further sample (see the module docstring)."""
    every = tracing.all_pixels(width, height)
    on_grid = (every[:, 0] % block == 0) & (every[:, 1] % block == 0)
    passes = [Pass("coarse", every[on_grid], 0, block), Pass("full", every[~on_grid], 0)]
    passes += [Pass(f"sample {m + 1}/{spp}", every, m) for m in range(1, spp)]
    return passes


class BatchSizer:
    """Pixels per kernel call so that a call takes about ``target`` seconds.

    pixels = target · (rays/s) / (rays/pixel), both measured on the calls so
    far; that is target · (pixels/s), smoothed, and allowed to grow at most 4×
    per call so one cheap (all-sky) batch cannot make the next one far too long.
    """

    def __init__(self, target: float = TARGET_SECONDS, first: int = 2048, smallest: int = 64):
        self.target, self.size, self.smallest = target, first, smallest
        self.pixels_per_second: float | None = None

    def update(self, pixels: int, seconds: float) -> int:
        if pixels >= self.smallest and seconds > 0:
            rate = pixels / seconds
            old = self.pixels_per_second
            self.pixels_per_second = rate if old is None else 0.5 * old + 0.5 * rate
            self.size = int(min(4 * self.size, max(self.smallest, self.target * self.pixels_per_second)))
        return self.size


@dataclass(frozen=True)
class Progress:
    """Where a job stands; ``state`` is idle, starting (pack and compile), running, done, cancelled or failed."""

    generation: int = 0
    state: str = "idle"
    pass_name: str = ""
    pass_index: int = 0          # 0-based, into ``passes``
    passes: int = 0
    fraction: float = 0.0        # pixel-samples traced / all of them, 0..1, never decreasing
    rays_per_second: float = 0.0
    seconds_elapsed: float = 0.0
    seconds_left: float | None = None   # None until a rate is known
    done: bool = False
    error: BaseException | None = None
    rays: RayCounts = field(default_factory=RayCounts)


@dataclass
class _Job:
    generation: int
    scene: Scene
    started: float
    state: str = "starting"
    pass_name: str = ""
    pass_index: int = 0
    passes: int = 0
    work_done: int = 0           # pixel-samples traced
    work_total: int = 0
    trace_seconds: float = 0.0   # inside kernel calls only
    ended: float | None = None
    error: BaseException | None = None
    rays: RayCounts = field(default_factory=RayCounts)

    @property
    def finished(self) -> bool:
        return self.state in ("done", "cancelled", "failed")


class ProgressiveRenderer:
    """Renders scenes progressively on one background thread; every accessor is safe from the UI thread."""

    def __init__(self, target_seconds: float = TARGET_SECONDS):
        self._cond = threading.Condition()
        self._generation = 0          # the job wanted now; a job whose number differs is stale
        self._job: _Job | None = None
        self._pending: _Job | None = None
        self._closing = False
        self._thread: threading.Thread | None = None
        self._image = np.zeros((0, 0, 3))
        self._image.setflags(write=False)
        self._image_generation = 0
        self._version = 0
        self._sizer = BatchSizer(target_seconds)

    # -- the UI thread's side -------------------------------------------------------

    def start(self, scene: Scene) -> int:
        """Drop the job in flight (if any) and render ``scene``; returns its generation at once."""
        with self._cond:
            if self._closing:
                raise RuntimeError("ProgressiveRenderer.start after close()")
            self._cancel_locked()
            self._generation += 1
            self._job = self._pending = _Job(self._generation, scene, time.perf_counter())
            self._cond.notify_all()
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name="raytree-progressive", daemon=True)
                self._thread.start()
            return self._generation

    def cancel(self) -> None:
        """Stop the job in flight; the kernel call running now (≤ ~40 ms) finishes unseen."""
        with self._cond:
            self._cancel_locked()
            self._generation += 1
            self._cond.notify_all()

    def close(self) -> None:
        """Cancel, stop the worker and wait for it; safe to call twice."""
        with self._cond:
            self._cancel_locked()
            self._closing = True
            self._generation += 1
            self._cond.notify_all()
            thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the current job is done, cancelled or failed; False if ``timeout`` ran out first."""
        with self._cond:
            return self._cond.wait_for(lambda: self._job is None or self._job.finished, timeout)

    @property
    def image(self) -> np.ndarray:
        """The displayed image, (H, W, 3) float64, read-only; never changed once handed out.

        Until a new job's first pass shows, this is still the previous job's image
        (no black flash while a slider moves); ``image_generation`` says whose.
        """
        with self._cond:
            return self._image

    @property
    def image_generation(self) -> int:
        with self._cond:
            return self._image_generation

    @property
    def version(self) -> int:
        """Goes up by one each time ``image`` changes."""
        with self._cond:
            return self._version

    @property
    def rays(self) -> RayCounts:
        """Rays traced by kind for the current job so far."""
        with self._cond:
            return RayCounts(**vars(self._job.rays)) if self._job else RayCounts()

    @property
    def progress(self) -> Progress:
        with self._cond:
            job = self._job
            if job is None:
                return Progress()
            now = job.ended if job.ended is not None else time.perf_counter()
            fraction = job.work_done / job.work_total if job.work_total else 0.0
            rate = job.work_done / job.trace_seconds if job.trace_seconds > 0 else 0.0
            left = 0.0 if job.state == "done" else (
                (job.work_total - job.work_done) / rate if rate > 0 else None)
            return Progress(
                generation=job.generation, state=job.state, pass_name=job.pass_name,
                pass_index=job.pass_index, passes=job.passes,
                fraction=1.0 if job.state == "done" else fraction,
                rays_per_second=job.rays.total / job.trace_seconds if job.trace_seconds > 0 else 0.0,
                seconds_elapsed=now - job.started, seconds_left=left, done=job.state == "done",
                error=job.error, rays=RayCounts(**vars(job.rays)))

    def __enter__(self) -> ProgressiveRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the worker's side ----------------------------------------------------------

    def _cancel_locked(self) -> None:
        job = self._job
        if job is not None and not job.finished:
            job.state, job.ended = "cancelled", time.perf_counter()
        self._pending = None

    def _stale(self, job: _Job) -> bool:
        return job.generation != self._generation

    def _work(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._closing or self._pending is not None)
                if self._closing:
                    return
                job, self._pending = self._pending, None
            try:
                self._render(job)
            except Exception as exc:  # noqa: BLE001 -- any failure is the job's, shown in its progress
                with self._cond:
                    if not job.finished:
                        job.state, job.error, job.ended = "failed", exc, time.perf_counter()
                    self._cond.notify_all()

    def _render(self, job: _Job) -> None:
        """Trace ``job`` pass by pass; return early once it is stale."""
        width, height = job.scene.image.width, job.scene.image.height
        spp = job.scene.render.samples_per_pixel
        packed = pack(job.scene)
        passes = plan_passes(width, height, spp)
        tracing.render_pixels(packed, np.zeros((0, 2), np.int64), 0, 0)  # compile (or load) the kernel
        sums = np.zeros((height, width, 3))
        display = np.zeros((height, width, 3))
        with self._cond:
            if self._stale(job):
                return
            job.passes, job.work_total, job.state = len(passes), width * height * spp, "running"
        for index, p in enumerate(passes):
            with self._cond:
                if self._stale(job):
                    return
                job.pass_index, job.pass_name = index, p.name
            blocks = np.zeros((-(-height // p.block), -(-width // p.block), 3)) if p.block > 1 else None
            for lo, hi in _batches(len(p.pixels), self._sizer):
                if self._stale(job):
                    return
                pixels = p.pixels[lo:hi]
                t0 = time.perf_counter()
                out, counts = tracing.render_pixels(packed, pixels, p.sample, p.sample + 1)
                seconds = time.perf_counter() - t0
                self._sizer.update(len(pixels), seconds)
                i, j = pixels[:, 0], pixels[:, 1]
                sums[j, i] += out                               # Σ in sample order, as render() does
                if blocks is None:
                    display[j, i] = sums[j, i] / (p.sample + 1)  # running mean
                else:
                    blocks[j // p.block, i // p.block] = out
                with self._cond:
                    if self._stale(job):
                        return
                    job.work_done += len(pixels)
                    job.trace_seconds += seconds
                    job.rays.add(counts)
                    if blocks is None:
                        self._publish_locked(job, display)
            if blocks is not None:  # the coarse image shows whole, never half-filled
                display[:] = np.repeat(np.repeat(blocks, p.block, 0), p.block, 1)[:height, :width]
                with self._cond:
                    if self._stale(job):
                        return
                    self._publish_locked(job, display)
        final = sums / spp
        with self._cond:
            if self._stale(job):
                return
            self._publish_locked(job, final)
            job.state, job.ended = "done", time.perf_counter()
            self._cond.notify_all()

    def _publish_locked(self, job: _Job, display: np.ndarray) -> None:
        image = display.copy()
        image.setflags(write=False)
        self._image, self._image_generation = image, job.generation
        self._version += 1


def _batches(n: int, sizer: BatchSizer):
    """(start, stop) of consecutive batches over n items, each as large as ``sizer`` says at that moment."""
    start = 0
    while start < n:
        stop = min(n, start + sizer.size)
        yield start, stop
        start = stop
