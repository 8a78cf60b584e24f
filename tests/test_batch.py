"""The image kernel's batches (tracer.kernel.batch): rays taken a batch at a time give
each pixel the value its own tree gives, the pool of waiting rays is as large as it
must be and no larger, and the box's slab test written as selects (so a batch runs it
in vector registers) answers as the branching one did; and each worker's arrays lie
where no two of their rows alias."""

import math

import numpy as np
import pytest

import tracer
from tracer import reference, tracing
from tracer.layout import RAY_FIELDS
from tracer.pack import pack

from conftest import make_scene

#: Stacked glass panes above and below a camera that looks down and forward: every ray
#: meets a pane and has two children (kr and kt, η = 1 so no TIR), down to max_depth
#: (eight panes on each side: no ray gets through them all): full binary ray trees,
#: the most a batch's pool has to hold.
PANES = {
    "camera": {"vrp": [0.0, 0.0, 0.0], "vpn": [0.0, -0.6, 1.0], "up": [0.0, 1.0, 0.0],
               "window": [-1.0, 1.0, -1.0, 1.0], "eye": [0.0, 0.0, -2.0]},
    "image": {"width": 8, "height": 8},
    "render": {"max_depth": 6, "min_contribution": 0.0, "background": [0.3, 0.5, 0.9]},
    "light": [{"position": [0.5, 0.5, 0.5], "intensity": [1.0, 1.0, 1.0]}],
    "material": {"pane": {"color": [0.8, 0.9, 1.0], "kd": 0.2, "kr": 0.4, "kt": 0.5, "ior": 1.0}},
    "object": [{"name": f"pane {k}", "shape": "plane", "point": [0.0, float(y), 0.0], "normal": [0.0, 1.0, 0.0],
                "material": "pane"}
               for k, y in enumerate([*range(1, 9), *range(-1, -9, -1)])],
}


def batch_as_python():
    """batch.trace_run as plain Python (each compiled function swapped for its py_func,
    as the readable tracer runs the shapes): its arrays are numpy's, bounds-checked."""
    from tracer.kernel import batch  # noqa: PLC0415

    return reference._as_python(vars(batch), {})


def run_in_python(scene, pool_rows=None):
    """The image of ``scene`` (one sample, at most one run of BATCH pixels) traced by the
    Python trace_run, with a pool of ``pool_rows`` rows (its proven size by default)."""
    from tracer.kernel import batch  # noqa: PLC0415

    packed = pack(scene)
    width, height = scene.image.width, scene.image.height
    pixels = tracing.all_pixels(width, height)
    assert len(pixels) <= batch.BATCH
    pool, work, hits, casters = batch.work_for(packed, 1)[0]
    if pool_rows is not None:
        pool = np.empty((pool_rows, pool.shape[1]))
    out, counts = np.empty((len(pixels), 3)), np.zeros(7, np.int64)
    batch_as_python()["trace_run"](packed, pixels, 0, len(pixels), 0, 1, out, np.arange(len(pixels)),
                                   pool, work, hits, casters, counts, counts[4:])
    return out.reshape(height, width, 3), counts[:4]


def test_full_binary_ray_trees_fit_the_pool_and_a_smaller_pool_does_not_hold_them():
    from tracer.kernel import batch  # noqa: PLC0415

    n = batch.BATCH                                  # one run: a batch of primary rays, 8 rows of n / 8
    scene = make_scene({**PANES, "image": {"width": n // 8, "height": 8},
                        "camera": {**PANES["camera"], "window": [-1.0, 1.0, -8 / (n // 8), 8 / (n // 8)]}})
    image, counts = run_in_python(scene)             # an IndexError if the pool overflowed
    depth = scene.render.max_depth
    assert counts[0] == n and counts[1] + counts[2] == n * (2 ** (depth + 1) - 2)   # every ray two children
    compiled = tracer.render(scene)
    assert np.array_equal(image, compiled.image)
    assert tuple(counts) == tuple(compiled.rays.as_dict()[k] for k in ("primary", "reflected", "transmitted",
                                                                         "shadow"))
    # full trees keep BATCH·(depth + 1) rays waiting at the most: half the proven bound overflows
    assert batch.pool_size(depth) // 2 < n * (depth + 1) <= batch.pool_size(depth)
    with pytest.raises(IndexError):
        run_in_python(scene, pool_rows=batch.pool_size(depth) // 2)


@pytest.mark.parametrize("settings", [{}, {"samples_per_pixel": 4}, {"max_depth": 8, "min_contribution": 0.0}])
def test_each_pixel_is_the_sum_of_its_own_recorded_tree(whitted, settings):
    """The image's pixel (batches of many pixels' rays) against the ray tree recorded for
    that pixel alone (trace_ray, depth first): the same terms, added in another order."""
    scene = whitted.with_settings(width=24, height=18, **settings)
    image = tracer.render(scene).image
    for i, j in [(3, 4), (11, 9), (12, 8), (20, 15), (7, 12)]:
        tree = tracer.trace_pixel(scene, i, j)
        assert np.allclose(image[j, i], tree.color, rtol=4e-16, atol=0.0), (i, j, image[j, i], tree.color)


def test_a_pixel_is_the_same_to_the_bit_in_any_company():
    """Traced among other pixels or alone, a pixel's value does not change: each tree's
    sum is rounded once, whatever order its rays came in."""
    scene = tracer.load_scene().with_settings(width=40, height=30, max_depth=8, min_contribution=0.0)
    packed = pack(scene)
    everything, _ = tracing.render_pixels(packed, tracing.all_pixels(40, 30), 0, 1)
    alone = np.concatenate([tracing.render_pixels(packed, np.array([pixel]), 0, 1)[0]
                            for pixel in tracing.all_pixels(40, 30)])
    assert np.array_equal(alone, everything)


def branching_slabs(lo, hi, o, d):
    """The slab test as the box wrote it before, branch by branch: the oracle."""
    t_near, t_far, face_near, face_far = -math.inf, math.inf, -1, -1
    for axis in range(3):
        if d[axis] == 0.0:
            if o[axis] < lo[axis] or o[axis] > hi[axis]:
                return math.inf, math.inf, -1, -1
            continue
        inv = 1.0 / d[axis]
        t_lo, t_hi = (lo[axis] - o[axis]) * inv, (hi[axis] - o[axis]) * inv
        face_lo, face_hi = 2 * axis, 2 * axis + 1
        if t_lo > t_hi:
            t_lo, t_hi, face_lo, face_hi = t_hi, t_lo, face_hi, face_lo
        if t_lo > t_near:
            t_near, face_near = t_lo, face_lo
        if t_hi < t_far:
            t_far, face_far = t_hi, face_hi
    if t_near > t_far or face_near < 0:
        return math.inf, math.inf, -1, -1
    return t_near, t_far, face_near, face_far


def test_the_slab_test_as_selects_answers_as_the_branching_one():
    """Rays from inside and outside, along the axes (d_i = 0), from points on the faces
    and edges, ties between axes: every answer the same, t to the bit."""
    from numba import njit  # noqa: PLC0415

    from tracer.shapes import box  # noqa: PLC0415

    compiled = njit(box.slabs.py_func)
    rng = np.random.default_rng(3)
    lo, hi = (-1.0, -0.5, 0.0), (1.0, 0.5, 2.0)
    origins = rng.choice([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0], size=(3000, 3))
    origins[::2] += rng.normal(size=(1500, 3))
    directions = rng.choice([-1.0, 0.0, 1.0, 0.5], size=(3000, 3))
    directions[::3] += rng.normal(size=(1000, 3))
    checked = 0
    for o, d in zip(origins, directions):
        if not d.any():
            continue
        o, d = tuple(o), tuple(d)
        want = branching_slabs(lo, hi, o, d)
        assert box.slabs.py_func(lo, hi, o, d) == want and compiled(lo, hi, o, d) == want, (o, d)
        checked += 1
    assert checked > 2500


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_no_two_rows_of_a_worker_s_batch_and_hits_begin_near_each_other_modulo_4096(workers):
    """A core takes a load whose address matches an in-flight store's last 12 bits to
    wait for it; rows 1,024 bytes apart (BATCH floats) put every fourth row of the batch
    on the same 12 bits, and np.empty put one worker's hits 16 bytes past its batch's
    rows, which made it 30% slower than the other."""
    from tracer.kernel import batch  # noqa: PLC0415

    work = batch.work_for(pack(tracer.load_scene().with_settings(max_depth=5)), workers)
    assert len(work) == workers
    for pool, rays, hits, _ in work:
        assert pool.shape == (batch.pool_size(5), RAY_FIELDS) and rays.shape[1] >= batch.BATCH
        assert hits.shape == (3, rays.shape[1]) and all(a.flags.c_contiguous for a in (pool, rays, hits))
        starts = [row.ctypes.data % 4096 for a in (rays, hits) for row in a]
        gaps = [min((x - y) % 4096, (y - x) % 4096) for k, x in enumerate(starts) for y in starts[k + 1:]]
        assert min(gaps) >= 160, sorted(gaps)[:5]
