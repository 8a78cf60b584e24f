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

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from tracer import tracing
from tracer.kernel.vec import jit
from tracer.output import to_8bit
from tracer.pack import pack
from tracer.scene import Scene
from tracer.tracing import RayCounts

#: Side of the coarse pass's blocks: it traces pixel (8a, 8b) for the block at (8a, 8b).
COARSE_BLOCK = 8
#: Seconds one kernel call should take: long enough to keep the cores busy, short
#: enough that a cancel is felt within a frame or two.
TARGET_SECONDS = 0.03
#: Pixels a pass's change is measured on at most (640x480: every third pixel of every third
#: row; the whole image took 13-23 ms a pass there, between two passes).
CHANGE_PIXELS = 1 << 16
#: Calls the coarse pass is split into (it costs 1/64 of a full pass; the split
#: measures what each band of rows costs, for the full pass's batches).
COARSE_BANDS = 16


@dataclass(frozen=True)
class Pass:
    """One sweep: sample ``sample`` of the pixels ``which`` names, in row-major order.

    ``which`` is "grid" (pixels (8a, 8b), shown as 8 × 8 blocks), "off grid"
    (every other pixel) or "all".
    """

    name: str
    sample: int
    which: str


def plan_passes(spp: int) -> list[Pass]:
    """The passes of a job: coarse, full, then one per further sample (see the module docstring)."""
    return ([Pass("coarse", 0, "grid"), Pass("full", 0, "off grid")]
            + [Pass(f"sample {m + 1}/{spp}", m, "all") for m in range(1, spp)])


def pass_pixels(which: str, width: int, height: int, block: int = COARSE_BLOCK) -> np.ndarray:
    """The (i, j) rows of a pass, row by row; made only when the pass begins (the coarse
    list is tiny, so the first image does not wait for the others)."""
    ij = np.empty((height, width, 2), np.int64)
    ij[..., 0], ij[..., 1] = np.arange(width), np.arange(height)[:, None]
    if which == "all":
        return ij.reshape(-1, 2)
    if which == "grid":
        return ij[::block, ::block].reshape(-1, 2)
    if which == "off grid":
        keep = np.ones((height, width), bool)
        keep[::block, ::block] = False
        # pick whole (i, j) rows as 16-byte records: ~8× faster than a row mask on (N, 2)
        records = ij.reshape(-1, 2).view(np.dtype((np.void, 16)))[:, 0]
        return records[keep.ravel()].view(np.int64).reshape(-1, 2)
    raise ValueError(f"pass pixels must be grid, off grid or all, got {which!r}")


class BatchSizer:
    """Pixels per kernel call so that a call takes about ``target`` seconds.

    A call's time is Σ over its pixels of (rays per pixel) / (rays per second),
    learned as seconds per pixel-sample for each image row from the calls so far.
    Per row, because a pass sweeps the rows top to bottom and in the Whitted scene a
    band of glass and floor costs ~7× a band of sky: the rows a batch is about to
    cover predict its time far better than the last batch did. Rows not measured
    yet cost what the last call did. What the rows ahead were measured at (by the
    coarse pass, or an earlier pass, or the previous job) is corrected by how far
    off the last prediction in this pass was: the spread-out coarse pixels cost
    more each than neighbours in a run do. A new job of the same height keeps the
    rows' costs (a moved camera changes little, and every call measures again).
    """

    def __init__(self, target: float = TARGET_SECONDS, first: int = 2048, smallest: int = 64):
        self.target, self.first, self.smallest = target, first, smallest
        self.row_cost = np.zeros(0)          # seconds per pixel-sample, per image row; NaN: not measured
        self.last_cost: float | None = None
        self.correction = 1.0                # measured / predicted, of the last call in this pass
        self._predicted = 0.0

    def start_pass(self, rows: np.ndarray, height: int, at_most: int | None = None) -> None:
        """Begin a pass whose k-th pixel lies in image row ``rows[k]`` (rows never decrease)."""
        if len(self.row_cost) != height:
            self.row_cost = np.full(height, np.nan)
        self.rows, self.at_most, self.correction = rows, at_most, 1.0
        self.row_start = np.searchsorted(rows, np.arange(height + 1))   # the pass's first pixel in each row

    def stop(self, k: int) -> int:
        """End (exclusive) of the batch that starts at the pass's k-th pixel."""
        if self.last_cost is None:
            stop = k + self.first
        else:
            cost = np.where(np.isnan(self.row_cost), self.last_cost, self.row_cost)
            before = np.concatenate(([0.0], np.cumsum(np.diff(self.row_start) * cost)))  # seconds before each row
            now = np.interp(k, self.row_start, before)
            stop = round(float(np.interp(now + self.target / self.correction, before, self.row_start)))
        stop = max(k + self.smallest, stop)
        if self.at_most is not None:
            stop = min(stop, k + self.at_most)
        stop = min(len(self.rows), stop)
        if self.last_cost is not None:
            self._predicted = float(np.interp(stop, self.row_start, before) - now)
        return stop

    def update(self, k0: int, k1: int, seconds: float) -> None:
        """Pixels k0..k1−1 took ``seconds``: that is now the cost of the rows they lie in."""
        if k1 - k0 >= self.smallest and seconds > 0:   # fewer: the launch, not the pixels, is timed
            if self._predicted > 0:
                self.correction = min(4.0, max(0.25, seconds / self._predicted))
            self.last_cost = seconds / (k1 - k0)
            self.row_cost[self.rows[k0]:self.rows[k1 - 1] + 1] = self.last_cost
        self._predicted = 0.0


@dataclass(frozen=True)
class PassChange:
    """How much one pass changed the image as shown: the RMS and the largest difference
    from the image the pass before left, in 8-bit levels of the displayed (gamma-corrected)
    image. Below one level, more samples change little a student can see. Measured on
    every k-th pixel of every k-th row, k the smallest that leaves at most CHANGE_PIXELS
    (every pixel of an image that size or smaller): it sits between two passes."""

    name: str
    rms: float
    largest: int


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
    changes: tuple[PassChange, ...] = ()   # one for each pass after the first, so far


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
    running_since: float = 0.0   # after pack and compile
    ended: float | None = None
    shown: bool = False          # its first image has been handed out
    error: BaseException | None = None
    rays: RayCounts = field(default_factory=RayCounts)
    changes: list[PassChange] = field(default_factory=list)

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
        self._live: np.ndarray | None = None  # the worker's display, when the image is handed out live
        self._image_generation = 0
        self._version = 0
        self._sizer = BatchSizer(target_seconds)
        self._pixel_lists: dict[tuple[str, int, int], np.ndarray] = {}
        #: Called (from the worker thread, with no lock held) when a job's first image (the
        #: coarse one) and its last are out: a window loop asleep until its next frame wakes
        #: to show them at once.
        self.wake = None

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
        """Cancel, stop the worker and wait for it (for the call in flight: ~30 ms, or the
        kernel's first compile if that is under way); safe to call twice."""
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
            if self._image is None:                  # published live: the copy is made once, here
                self._image = self._live.copy()
                self._image.setflags(write=False)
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
        """A snapshot of where the current job stands (a default, idle one before any start)."""
        with self._cond:
            job = self._job
            if job is None:
                return Progress()
            now = job.ended if job.ended is not None else time.perf_counter()
            fraction = job.work_done / job.work_total if job.work_total else 0.0
            # what is left at the pace so far, compile excluded and the Python between calls included
            pace = (now - job.running_since) / job.work_done if job.work_done else None
            left = 0.0 if job.state == "done" else (
                (job.work_total - job.work_done) * pace if pace is not None else None)
            return Progress(
                generation=job.generation, state=job.state, pass_name=job.pass_name,
                pass_index=job.pass_index, passes=job.passes,
                fraction=1.0 if job.state == "done" else fraction,
                rays_per_second=job.rays.total / job.trace_seconds if job.trace_seconds > 0 else 0.0,
                seconds_elapsed=now - job.started, seconds_left=left, done=job.state == "done",
                error=job.error, rays=RayCounts(**vars(job.rays)), changes=tuple(job.changes))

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
        """Trace ``job`` pass by pass; return as soon as it is stale."""
        width, height = job.scene.image.width, job.scene.image.height
        spp = job.scene.render.samples_per_pixel
        packed = pack(job.scene)
        passes = plan_passes(spp)
        tracing.render_pixels(packed, np.zeros((0, 2), np.int64), 0, 0)  # compile (or load) the kernel
        sums = np.zeros((height * width, 3))       # Σ of the samples so far, pixel j·W + i
        display = np.zeros((height * width, 3))
        with self._cond:
            if self._stale(job):
                return
            job.passes, job.work_total, job.state = len(passes), width * height * spp, "running"
            job.running_since = time.perf_counter()
        shown = None                                # the image as the last pass left it, in 8-bit levels
        for index, p in enumerate(passes):
            with self._cond:
                if self._stale(job):
                    return
                job.pass_index, job.pass_name = index, p.name
            pixels = self._pass_pixels(p.which, width, height)
            if not self._trace_pass(job, packed, p, pixels, sums, display):
                return
            if p.which == "grid":  # the coarse image shows whole, never half-filled
                coarse = sums.reshape(height, width, 3)[::COARSE_BLOCK, ::COARSE_BLOCK]
                blocks = np.repeat(np.repeat(coarse, COARSE_BLOCK, 0), COARSE_BLOCK, 1)
                display.reshape(height, width, 3)[:] = blocks[:height, :width]
                if not self._publish(job, display.reshape(height, width, 3)):
                    return
            shown = self._record_change(job, p, display.reshape(height, width, 3), shown)
        final = sums.reshape(height, width, 3) / spp   # as render(): Σ over samples 0..s−1, then / s
        self._publish(job, final, done=True, fresh=True)

    def _pass_pixels(self, which: str, width: int, height: int) -> np.ndarray:
        """pass_pixels(which, width, height), made once for every job of that size (a slider's
        jobs all are): the lists cost 5 ms of a 640x480 job. The worker never writes to them."""
        key = (which, width, height)
        if key not in self._pixel_lists:
            self._pixel_lists = {k: v for k, v in self._pixel_lists.items() if k[1:] == key[1:]}
            self._pixel_lists[key] = pass_pixels(which, width, height)
        return self._pixel_lists[key]

    def _trace_pass(self, job: _Job, packed, p: Pass, pixels: np.ndarray, sums, display) -> bool:
        """One pass in batches of about TARGET_SECONDS each; False once the job is stale."""
        width, height = job.scene.image.width, job.scene.image.height
        n = len(pixels)
        # the coarse pass goes in COARSE_BANDS calls, so the full pass starts with a cost per band of rows
        self._sizer.start_pass(pixels[:, 1], height, -(-n // COARSE_BANDS) if p.which == "grid" else None)
        lo = 0
        while lo < n:
            if self._stale(job):
                return False
            hi = self._sizer.stop(lo)
            batch = pixels[lo:hi]
            t0 = time.perf_counter()
            out, counts = tracing.render_pixels(packed, batch, p.sample, p.sample + 1)
            seconds = time.perf_counter() - t0
            self._sizer.update(lo, hi, seconds)
            lo = hi
            flat = batch[:, 1] * width + batch[:, 0]
            with self._cond:                        # display may be the image handed out: see _publish
                self._accumulate(sums, display, flat, out, p)
            with self._cond:
                if self._stale(job):
                    return False
                job.work_done += len(batch)
                job.trace_seconds += seconds
                job.rays.add(counts)
            if p.which != "grid" and not self._publish(job, display.reshape(height, width, 3)):
                return False
        return True

    @staticmethod
    def _accumulate(sums: np.ndarray, display: np.ndarray, flat: np.ndarray, out: np.ndarray, p: Pass) -> None:
        """Add one batch's samples to Σ (in sample order, so Σ matches render()'s) and show
        the running mean Σ / (m + 1) over the rows the batch spans.

        The batch is a row-major run, so every pixel between its first and last has sample
        m by now (in the full pass, the grid pixels in between had it from the coarse pass).
        """
        _add_samples(sums, display, flat, out, p.sample + 1 if p.which != "grid" else 0)

    def _record_change(self, job: _Job, p: Pass, display: np.ndarray, before: np.ndarray | None) -> np.ndarray:
        """The pass's :class:`PassChange` (none for the first); returns the image it left, in levels."""
        height, width = display.shape[:2]
        k = max(1, math.ceil(math.sqrt(height * width / CHANGE_PIXELS)))
        levels = to_8bit(display[::k, ::k], job.scene.render.gamma).astype(np.int16)
        if before is not None:
            difference = levels - before
            change = PassChange(p.name, float(np.sqrt(np.mean(difference.astype(np.float64) ** 2))),
                                int(np.abs(difference).max(initial=0)))
            with self._cond:
                job.changes.append(change)
        return levels

    def _publish(self, job: _Job, display: np.ndarray, done: bool = False, fresh: bool = False) -> bool:
        """Hand the UI ``display``; False if the job is stale. ``fresh``: the worker made it
        for this and keeps no reference, so it is handed out as it is. Otherwise it is
        handed out live: :attr:`image` copies it, under the lock the worker's writes to it
        take, the first time it is asked for after this, so the worker does not copy the
        whole image after every batch (a 640x480 one is 7 MB) for frames that, drawn a few
        times a second, want one copy in several."""
        with self._cond:
            if self._stale(job):
                return False
            if fresh:
                self._image, self._live = display, None
                display.setflags(write=False)
            else:
                self._image, self._live = None, display
            self._image_generation = job.generation
            self._version += 1
            first, job.shown = not job.shown, True
            if done:
                job.state, job.ended = "done", time.perf_counter()
                self._cond.notify_all()
        if (first or done) and self.wake is not None:
            try:
                self.wake()
            except Exception:  # noqa: BLE001 -- a wake that fails only leaves the frame to its pace
                pass
        return True


@jit
def _add_samples(sums, display, flat, out, count):
    """sums[flat] += out; then, if ``count``, display[a:b] = sums[a:b] / count over the run
    from the batch's first pixel to its last. One compiled pass: numpy's scatter-add and
    the division took 11 ms of a 640x480 pass's 120 here."""
    for k in range(flat.shape[0]):
        for c in range(3):
            sums[flat[k], c] += out[k, c]
    if count > 0 and flat.shape[0] > 0:
        for f in range(flat[0], flat[-1] + 1):
            for c in range(3):
                display[f, c] = sums[f, c] / count
