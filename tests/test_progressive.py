"""viewer.progressive: coarse, full and supersampling passes on one worker thread.

The kernel calls are watched by wrapping ``tracer.tracing.render_pixels``: every
(pixel, sample) must be traced exactly once, in sample order, so the finished
image equals ``tracer.render`` bit for bit.
"""

from __future__ import annotations

import threading
import time
from collections import Counter

import numpy as np
import pytest

import tracer
from tracer import tracing
from tracer.pack import pack
from tracer.progressive import COARSE_BLOCK, BatchSizer, ProgressiveRenderer, pass_pixels, plan_passes

WORKER = "raytree-progressive"


@pytest.fixture(scope="module")
def small():
    return tracer.load_scene().with_settings(width=64, height=48)


@pytest.fixture
def renderer():
    r = ProgressiveRenderer()
    yield r
    r.close()


class Calls:
    """Wraps render_pixels: records each call's pixels and sample range, and can run a hook first."""

    def __init__(self, monkeypatch, hook=None):
        self.real = tracing.render_pixels
        self.calls: list[tuple[np.ndarray, int, int, float]] = []   # pixels, s0, s1, start time
        self.durations: list[float] = []
        self.hook = hook
        monkeypatch.setattr(tracing, "render_pixels", self)

    def __call__(self, packed, pixels, s0, s1, rows=None):
        if self.hook is not None:
            self.hook(self, pixels, s0, s1)
        self.calls.append((np.array(pixels, copy=True), s0, s1, time.perf_counter()))
        result = self.real(packed, pixels, s0, s1, rows)
        self.durations.append(time.perf_counter() - self.calls[-1][3])
        return result

    @property
    def sizes(self):
        return np.array([len(px) for px, *_ in self.calls])

    @property
    def traced(self):
        """(i, j, m) of every sample traced, in call order."""
        return [(int(i), int(j), m) for px, s0, s1, _ in self.calls for i, j in px for m in range(s0, s1)]


def _no_worker_left():
    return not any(t.name == WORKER and t.is_alive() for t in threading.enumerate())


# -- the plan -----------------------------------------------------------------------------


@pytest.mark.parametrize("size", [(64, 48, 4), (13, 7, 1), (1, 1, 9), (17, 9, 9)])
def test_plan_covers_every_pixel_sample_once(size):
    w, h, spp = size
    passes = plan_passes(spp)
    assert [p.name for p in passes] == ["coarse", "full"] + [f"sample {m + 1}/{spp}" for m in range(1, spp)]
    coarse = pass_pixels(passes[0].which, w, h)
    assert (coarse % COARSE_BLOCK == 0).all() and passes[0].sample == 0
    assert len(coarse) == -(-w // 8) * -(-h // 8)
    seen = Counter((int(i), int(j), p.sample) for p in passes for i, j in pass_pixels(p.which, w, h))
    assert set(seen.values()) == {1}
    assert set(seen) == {(i, j, m) for i in range(w) for j in range(h) for m in range(spp)}
    for p in passes:                                      # row-major, as the display update assumes
        px = pass_pixels(p.which, w, h)
        flat = px[:, 1] * w + px[:, 0]
        assert (np.diff(flat) > 0).all()
    with pytest.raises(ValueError, match="grid, off grid or all"):
        pass_pixels("diagonal", w, h)


def test_batch_sizer_predicts_from_the_rows_ahead():
    """Four rows of 100 pixels; row 1 costs 4× the others: a batch over it is 4× shorter."""
    s = BatchSizer(target=1e-4, first=50, smallest=10)
    s.start_pass(np.repeat(np.arange(4), 100), height=4)
    assert s.stop(0) == 50                              # nothing measured yet: the first size
    s.update(0, 50, 50e-6)                              # 1 µs per pixel in row 0
    assert s.stop(50) == 150                            # 100 µs ahead at 1 µs (row 1 not measured)
    s.row_cost[:] = [1e-6, 4e-6, 1e-6, 1e-6]
    assert s.stop(100) == 125                           # row 1: 25 pixels make 100 µs
    assert s.stop(80) == 80 + 20 + 20                   # 20 µs left in row 0, 80 µs more in row 1
    assert s.stop(390) == 400                           # never past the pass
    s.start_pass(np.repeat(np.arange(4), 100), height=4, at_most=30)
    assert s.stop(0) == 30
    s.update(0, 5, 1.0)                                 # too few pixels to time: ignored
    assert s.last_cost == 1e-6
    s.start_pass(np.repeat(np.arange(8), 10), height=8)  # another height: the rows' costs start again
    assert np.isnan(s.row_cost).all()


def test_batch_sizer_corrects_old_measurements():
    """Rows measured at 1 µs by an earlier pass; this pass's first call takes twice what was
    predicted, so the next call aims at half the old estimate; a new pass starts trusting again."""
    s = BatchSizer(target=1e-4, first=50, smallest=10)
    s.start_pass(np.repeat(np.arange(4), 100), height=4)
    s.row_cost[:], s.last_cost = 1e-6, 1e-6
    assert s.stop(0) == 100
    s.update(0, 100, 2e-4)
    assert s.correction == pytest.approx(2.0) and s.row_cost[0] == pytest.approx(2e-6)
    assert s.stop(100) == 150                           # rows 1.. still at 1 µs, but ×2
    s.update(100, 150, 1.0)                             # wildly off: the correction is bounded
    assert s.correction == 4.0
    assert s.stop(150) == 160                           # never below the smallest batch
    s.start_pass(np.repeat(np.arange(4), 100), height=4)
    assert s.correction == 1.0


# -- what the worker traces ----------------------------------------------------------------


@pytest.mark.parametrize("spp, sampler", [(1, "grid"), (4, "grid"), (4, "jitter"), (9, "grid")])
def test_converged_image_equals_render(renderer, small, spp, sampler, monkeypatch):
    scene = small.with_settings(samples_per_pixel=spp, sampler=sampler, seed=7)
    reference = tracer.render(scene)
    calls = Calls(monkeypatch)
    renderer.start(scene)
    assert renderer.wait(60)
    p = renderer.progress
    assert p.done and p.state == "done" and p.error is None and p.fraction == 1.0
    assert np.array_equal(renderer.image, reference.image)
    assert renderer.rays == reference.rays == p.rays
    traced = calls.traced
    assert len(traced) == len(set(traced)) == 64 * 48 * spp            # nothing traced twice
    assert all(s1 == s0 + 1 for px, s0, s1, _ in calls.calls if len(px))
    last = {}
    for i, j, m in traced:                                               # per pixel, samples in order
        assert m == last.get((i, j), -1) + 1
        last[(i, j)] = m
    first_full = next(k for k, (i, j, m) in enumerate(traced) if i % 8 or j % 8)
    assert all(i % 8 == 0 and j % 8 == 0 and m == 0 for i, j, m in traced[:first_full])  # coarse first


def test_many_small_batches_progress_monotone(small, monkeypatch):
    """A tiny target makes the smallest batches: fraction, pass and version only go up."""
    scene = small.with_settings(samples_per_pixel=4)
    seen = []
    with ProgressiveRenderer(target_seconds=1e-6) as r:
        Calls(monkeypatch, hook=lambda c, px, s0, s1: seen.append((r.progress, r.version)))
        r.start(scene)
        assert r.wait(60)
        final = r.progress
    running = [(p, v) for p, v in seen if p.state == "running"]
    assert len(running) >= 150                                         # many batches were made
    fractions = [p.fraction for p, _ in running] + [final.fraction]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and final.done
    assert [p.pass_index for p, _ in running] == sorted(p.pass_index for p, _ in running)
    assert {p.pass_name for p, _ in running} == {"coarse", "full", "sample 2/4", "sample 3/4", "sample 4/4"}
    assert all(p.passes == 5 for p, _ in running)
    versions = [v for _, v in running]
    assert versions == sorted(versions) and versions[-1] > versions[0]
    assert final.seconds_left == 0.0 and final.rays_per_second > 0


def test_coarse_blocks_then_running_mean(renderer, small, monkeypatch):
    """Seen from inside the worker: the coarse image is 8×8 blocks of pixel (8a, 8b); during
    sample pass m the image not yet reached by that pass is the mean of samples 0..m−1."""
    scene = small.with_settings(samples_per_pixel=4)
    w, h = 64, 48
    packed = pack(scene)
    everything = tracing.all_pixels(w, h)
    sample0 = tracing.render_pixels(packed, everything, 0, 1)[0].reshape(h, w, 3)
    mean01 = tracing.render_pixels(packed, everything, 0, 2)[0].reshape(h, w, 3) / 2
    snaps = {}

    def hook(c, px, s0, s1):
        if not len(px):
            return
        if "coarse" not in snaps and (px % 8).any():
            snaps["coarse"] = renderer.image
        if "mean01" not in snaps and s0 == 2:
            snaps["mean01"] = renderer.image

    Calls(monkeypatch, hook=hook)
    renderer.start(scene)
    assert renderer.wait(60)
    blocks = sample0[::8, ::8].repeat(8, 0).repeat(8, 1)
    assert np.array_equal(snaps["coarse"], blocks)
    assert np.array_equal(snaps["mean01"], mean01)
    assert not snaps["coarse"].flags.writeable                     # a snapshot, never written again
    assert np.array_equal(snaps["coarse"], blocks)


# -- cancel, restart, close ------------------------------------------------------------------


def test_start_returns_while_a_kernel_call_is_in_flight(renderer, monkeypatch):
    """start() never waits for the kernel: it returns while a call is held inside it.
    (A start() that waited would return only after the held call gave up: ``left`` set.)"""
    inside, release, left = threading.Event(), threading.Event(), threading.Event()

    def hold(calls, pixels, s0, s1):
        if not release.is_set() and not left.is_set():
            inside.set()
            release.wait(10)
            left.set()
    Calls(monkeypatch, hook=hold)
    renderer.start(tracer.load_scene().with_settings(width=64, height=48))
    assert inside.wait(60)                               # the worker is inside a kernel call
    gen = renderer.start(tracer.load_scene().with_settings(width=32, height=24))
    assert not left.is_set(), "start() waited for the call in flight"
    assert renderer.progress.generation == gen
    release.set()
    assert renderer.wait(60) and renderer.progress.done


def test_restart_mid_job_loses_nothing(renderer, monkeypatch):
    big = tracer.load_scene().with_settings(width=320, height=240, samples_per_pixel=16)
    small = tracer.load_scene().with_settings(width=80, height=60, samples_per_pixel=4, sampler="jitter")
    inside, release = threading.Event(), threading.Event()

    def hold(calls, pixels, s0, s1):                    # the big job's third call waits for the test
        if len(calls.calls) == 3 and not release.is_set():
            inside.set()
            release.wait(10)
    calls = Calls(monkeypatch, hook=hold)
    renderer.start(big)
    assert inside.wait(60)                              # the job is into its passes, not finished
    assert renderer.progress.state == "running" and renderer.progress.fraction < 1
    n = len(calls.calls)
    gen = renderer.start(small)
    release.set()
    assert renderer.wait(60)
    # After the restart at most the call already in flight belonged to the old job:
    # its pixels reach beyond the small image's 80x60.
    old = [px for px, *_ in calls.calls[n:] if (px[:, 0] >= 80).any() or (px[:, 1] >= 60).any()]
    assert len(old) <= 1
    p = renderer.progress
    assert p.generation == gen and p.done and renderer.image_generation == gen
    assert np.array_equal(renderer.image, tracer.render(small).image)
    renderer.start(big)                                 # and the big one again, from scratch
    renderer.wait(0.1)
    renderer.start(big)
    assert renderer.wait(120)
    assert np.array_equal(renderer.image, tracer.render(big).image)


def test_cancel_stops_and_image_stays(renderer, monkeypatch):
    scene = tracer.load_scene().with_settings(width=320, height=240, samples_per_pixel=16)
    calls = Calls(monkeypatch)
    renderer.start(scene)
    renderer.wait(0.2)
    n = len(calls.calls)
    renderer.cancel()
    assert renderer.wait(30)
    assert len(calls.calls) - n <= 1                     # only the call in flight, if any
    p = renderer.progress
    assert p.state == "cancelled" and not p.done and p.fraction < 1
    version = renderer.version
    time.sleep(0.15)                                     # the call in flight ends unseen
    assert renderer.version == version and renderer.progress.fraction == p.fraction


def test_close_leaves_no_thread(small):
    r = ProgressiveRenderer()
    r.start(tracer.load_scene().with_settings(width=320, height=240, samples_per_pixel=16))
    time.sleep(0.1)
    r.close()
    assert _no_worker_left()
    r.close()                                            # idempotent
    with pytest.raises(RuntimeError, match="after close"):
        r.start(small)
    ProgressiveRenderer().close()                        # never started: nothing to stop
    assert _no_worker_left()


def test_one_worker_thread_whatever_the_restarts(small):
    with ProgressiveRenderer() as r:
        for spp in (1, 4, 9, 1, 4):
            r.start(small.with_settings(samples_per_pixel=spp))
        assert sum(t.name == WORKER for t in threading.enumerate()) == 1
        assert r.wait(60) and r.progress.done
    assert _no_worker_left()


def test_kernel_calls_come_from_one_thread(renderer, small, monkeypatch):
    threads = set()
    Calls(monkeypatch, hook=lambda c, px, s0, s1: threads.add(threading.get_ident()))
    for spp in (4, 1, 9):
        renderer.start(small.with_settings(samples_per_pixel=spp))
        time.sleep(0.005)
    assert renderer.wait(60)
    assert len(threads) == 1 and threading.get_ident() not in threads


# -- errors ------------------------------------------------------------------------------


def test_error_in_worker_is_reported_not_hung(renderer, small, monkeypatch):
    def boom(c, px, s0, s1):
        if len(c.calls) >= 3:
            raise RuntimeError("kernel exploded")

    Calls(monkeypatch, hook=boom)
    renderer.start(small.with_settings(samples_per_pixel=4))
    assert renderer.wait(10)
    p = renderer.progress
    assert p.state == "failed" and not p.done
    assert isinstance(p.error, RuntimeError) and "exploded" in str(p.error)
    monkeypatch.undo()
    renderer.start(small)                                # the worker survived the error
    assert renderer.wait(60) and renderer.progress.done and renderer.progress.error is None


def test_bad_scene_is_reported(renderer, small):
    renderer.start("not a scene")
    assert renderer.wait(10)
    assert renderer.progress.state == "failed" and isinstance(renderer.progress.error, AttributeError)
    renderer.start(small)
    assert renderer.wait(60) and renderer.progress.done


def test_idle_renderer():
    with ProgressiveRenderer() as r:
        assert r.wait(0) and r.version == 0 and r.image.shape == (0, 0, 3)
        p = r.progress
        assert p.state == "idle" and not p.done and p.fraction == 0.0


def test_each_pass_after_the_first_says_how_much_it_changed_the_image_shown(renderer, small):
    """spp 1: one change, the full image against the coarse blocks, in 8-bit levels of the
    displayed image, computed here from tracer.render on its own; spp 9: one per pass after
    the first, and a jittered image settles (its last changes are smaller than its first)."""
    from tracer.output import to_8bit

    scene = small.with_settings(samples_per_pixel=1)
    renderer.start(scene)
    assert renderer.wait(120)
    (change,) = renderer.progress.changes
    image = tracer.render(scene).image
    blocks = np.repeat(np.repeat(image[::COARSE_BLOCK, ::COARSE_BLOCK], COARSE_BLOCK, 0), COARSE_BLOCK, 1)
    blocks = blocks[:image.shape[0], :image.shape[1]]
    gamma = scene.render.gamma
    difference = to_8bit(image, gamma).astype(int) - to_8bit(blocks, gamma).astype(int)
    assert change.name == "full" and change.largest == np.abs(difference).max()
    assert change.rms == pytest.approx(np.sqrt((difference ** 2).mean()), rel=1e-12)
    jittered = small.with_settings(samples_per_pixel=9, sampler="jitter")
    renderer.start(jittered)
    assert renderer.wait(120)
    changes = renderer.progress.changes
    assert [c.name for c in changes] == ["full"] + [f"sample {m}/9" for m in range(2, 10)]
    assert np.mean([c.rms for c in changes[-3:]]) < np.mean([c.rms for c in changes[1:4]])


def test_a_job_wakes_its_window_when_its_first_and_its_last_image_are_out(renderer, small):
    """``wake`` (a window's post_empty_event) is called after a job's coarse image and after
    its finished one, not for the images between: the window shows those two at once
    instead of at its next paced frame."""
    calls = []
    renderer.wake = lambda: calls.append((renderer.image_generation, renderer.progress.done))
    generation = renderer.start(small.with_settings(samples_per_pixel=4))
    assert renderer.wait(120)
    assert calls == [(generation, False), (generation, True)]
    generation = renderer.start(small.with_settings(samples_per_pixel=1))
    assert renderer.wait(120) and calls[2:] == [(generation, False), (generation, True)]


def test_a_large_image_s_change_is_measured_on_a_grid_of_its_pixels(renderer, small):
    """320x240 is more than CHANGE_PIXELS: every other pixel of every other row."""
    from tracer.output import to_8bit
    from tracer.progressive import CHANGE_PIXELS

    scene = small.with_settings(width=320, height=240, samples_per_pixel=1)
    assert 320 * 240 > CHANGE_PIXELS >= 160 * 120
    renderer.start(scene)
    assert renderer.wait(120)
    (change,) = renderer.progress.changes
    image = tracer.render(scene).image
    blocks = np.repeat(np.repeat(image[::COARSE_BLOCK, ::COARSE_BLOCK], COARSE_BLOCK, 0), COARSE_BLOCK, 1)
    gamma = scene.render.gamma
    difference = (to_8bit(image[::2, ::2], gamma).astype(int) - to_8bit(blocks[:240:2, :320:2], gamma).astype(int))
    assert change.rms == pytest.approx(np.sqrt((difference ** 2).mean()), rel=1e-12)
    assert change.largest == np.abs(difference).max()
