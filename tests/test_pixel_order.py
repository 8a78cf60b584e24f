"""The order the image kernel traces pixels in changes nothing in the image.

``tracer.render`` traces tile by tile (``tracing.tiled_pixels``: neighbouring rays
share a mesh's hierarchy nodes in cache) and writes each pixel's sums to its
row-major place; the kernel's threads take runs of pixels from a shared counter, so
which thread traces which run changes from call to call. A pixel's value is the sum of
its own ray trees, each tree's sum rounded once whatever order the batches took its
rays in (tracer.kernel.batch), so every order, thread count and number of workers must
give the same image to the bit.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from pathlib import Path

import numba
import numpy as np
import pytest

import tracer
from tracer import tracing
from tracer.pack import pack

SCENES = Path(__file__).resolve().parents[1] / "assets" / "scenes"


@pytest.mark.parametrize("width, height", [(1, 1), (13, 9), (64, 48), (17, 8), (8, 17)])
def test_tiles_cover_every_pixel_once_a_tile_at_a_time(width, height):
    pixels, rows = tracing.tiled_pixels(width, height)
    assert np.array_equal(tracing.all_pixels(width, height)[rows], pixels)   # rows name the pixels
    assert sorted(rows.tolist()) == list(range(width * height))              # each once
    tile = (pixels[:, 1] // tracing.TILE) * width + pixels[:, 0] // tracing.TILE
    changes = np.count_nonzero(np.diff(tile))
    across, down = -(-width // tracing.TILE), -(-height // tracing.TILE)
    assert changes == across * down - 1                                      # one stretch per tile


@pytest.mark.parametrize("name, depth", [("knot.toml", 1), ("whitted.toml", 5)])
def test_tiled_render_equals_row_by_row(name, depth):
    scene = tracer.load_scene(SCENES / name).with_settings(width=37, height=21, max_depth=depth)
    packed = pack(scene)
    by_rows, counts_rows = tracing.render_pixels(packed, tracing.all_pixels(37, 21), 0, 1)
    pixels, rows = tracing.tiled_pixels(37, 21)
    tiled, counts_tiled = tracing.render_pixels(packed, pixels, 0, 1, rows)
    assert np.array_equal(tiled, by_rows)
    assert np.array_equal(counts_tiled, counts_rows)
    assert np.array_equal(tracer.render(scene).image, by_rows.reshape(21, 37, 3))
    reversed_order = np.arange(37 * 21)[::-1]
    backwards, _ = tracing.render_pixels(packed, tracing.all_pixels(37, 21)[::-1], 0, 1, reversed_order)
    assert np.array_equal(backwards, by_rows)


def test_thread_count_changes_nothing():
    scene = tracer.load_scene(SCENES / "whitted.toml").with_settings(width=40, height=30)
    threads = numba.get_num_threads()
    try:
        images = []
        for n in sorted({1, threads}):
            numba.set_num_threads(n)
            images.append(tracer.render(scene).image)
    finally:
        numba.set_num_threads(threads)
    assert all(np.array_equal(image, images[0]) for image in images)


@pytest.mark.parametrize("workers", [1, 2, 3, 7])
def test_every_run_is_traced_once_whatever_the_workers(workers):
    """The kernel's workers take runs of pixels from one shared counter: whatever their
    number (more than the threads, here, as fewer), each run is traced exactly once."""
    scene = tracer.load_scene(SCENES / "whitted.toml").with_settings(width=37, height=21, max_depth=3)
    packed = pack(scene)
    expected, expected_counts = tracing.render_pixels(packed, tracing.all_pixels(37, 21), 0, 1)
    k = tracing.kernel()
    pixels = tracing.all_pixels(37, 21)
    out = np.full((len(pixels), 3), np.nan)
    counts = np.zeros((workers, 16), np.int64)
    next_run = np.zeros(1, np.int64)
    work = k.work_for(packed, workers)
    tracing._side_by_side(lambda w: k.render_runs(packed, pixels, 0, 1, out, np.arange(len(pixels)), *work[w], counts,
                                                  next_run, w), workers)
    assert np.array_equal(out, expected)
    assert np.array_equal(counts[:, :4].sum(axis=0), expected_counts)
    runs = -(-len(pixels) // k.BATCH)
    assert next_run[0] == runs + workers        # each worker took one number past the last run


def test_a_call_spreads_over_threads_only_when_each_gets_several_runs():
    threads = numba.get_num_threads()
    run = tracing.kernel().BATCH * tracing.RUNS_PER_WORKER   # pixels a worker must have
    assert tracing.workers_for(1) == 1
    assert tracing.workers_for(run * threads) == threads
    assert tracing.workers_for(run * threads * 100) == threads
    if threads > 1:
        assert tracing.workers_for(run * 2 - tracing.kernel().BATCH) == 1   # a run short of two workers' worth


def test_the_workers_run_in_threads_of_their_own_at_once():
    started, both = [], threading.Barrier(3, timeout=10)

    def job(w):
        started.append((w, threading.get_ident()))
        both.wait()                                      # returns only once all three jobs are running

    tracing._side_by_side(job, 3)
    assert sorted(w for w, _ in started) == [0, 1, 2]
    assert len({ident for _, ident in started}) == 3
    assert dict(started)[0] == threading.get_ident()    # worker 0 is the caller's thread


def _render_sum(scene, queue):
    queue.put(float(tracer.render(scene).image.sum()))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
def test_a_forked_child_renders_on_threads_of_its_own():
    """The kernel's helper threads are not in a forked child: it must start its own, not
    wait forever on its parent's (it did, before tracing.py cleared them at fork)."""
    scene = tracer.load_scene(SCENES / "whitted.toml").with_settings(width=64, height=48)
    parent = float(tracer.render(scene).image.sum())          # the parent's helper threads exist now
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_render_sum, args=(scene, queue))
    child.start()
    child.join(60)
    if child.is_alive():
        child.kill()
        pytest.fail("the forked child's render hung")
    assert child.exitcode == 0 and queue.get(timeout=5) == parent


def test_rows_must_match_the_pixels():
    packed = pack(tracer.load_scene().with_settings(width=4, height=3))
    with pytest.raises(ValueError, match="one row for each of the 12 pixels"):
        tracing.render_pixels(packed, tracing.all_pixels(4, 3), 0, 1, np.arange(11))
