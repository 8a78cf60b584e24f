"""The image kernel's runs of pixels, traced a batch of rays at a time (slides 14–27).

:func:`trace_run` renders the samples of one run of pixels. Its rays wait in a pool;
it takes up to BATCH of them at once, finds all their nearest hits together, object
by object (:func:`tracer.kernel.dispatch.hit_batch`, where a sphere's or a box's test
runs on several rays at once in vector registers), then shades each hit and puts its
children in the pool::

    pool ← the run's primary rays, BATCH at a time
    while the pool holds rays:
        batch ← the last BATCH rays put in it
        nearest hit of every ray of the batch, object by object
            (only the objects some ray of the batch may meet)
        for each light: the objects that may shadow some hit of the batch
        for each ray:  its tree += w·background            (a miss)
                       its tree += w·I_local, children → pool   (a hit)
        once the pool is empty: each tree's sum into its pixel

An object is left out of a batch's tests only where its bounding sphere lies too far
from all of the batch's rays to be met (:func:`may_be_hit`, :func:`shadow_casters`), so
every answer is the one testing it would have given: a scene of a thousand small balls
pays for the few near each batch, not for all of them.

It is the recursion I = I_local + kr·I(R) + kt·I(T) (slide 27) expanded as in
:func:`tracer.kernel.trace.trace_ray`, a pixel being Σ w·I_local over its tree: the
same functions give every hit, normal, shadow ray and child; only the order the rays
are taken in differs, and that order depends on the other pixels in the run. So that a
pixel's value does not, each tree's sum is kept with its rounding error (TwoSum,
Knuth), and rounded once when the tree is done: the sum of its terms correctly
rounded, whatever their order (the terms are never negative, so the one exception is
an exact sum within ~1e-30, relative, of a rounding midpoint). A pixel's samples are then added
in sample order, as a progressive render adds its passes. The ray trees a pixel
records come from ``trace_ray``, whose sum adds the same terms in its own order (the
two agree to an ulp).
"""

import math

import numpy as np

from tracer.kernel.dispatch import cannot_rehit, hit_batch
from tracer.kernel.rays import child_stop, primary_ray
from tracer.kernel.shade import reflected, shade_hit, spawn, transmitted
from tracer.kernel.vec import INF, REAL, dot, inline, jit, max_abs, mul, norm, row3, sub
from tracer.layout import (
    FP_BACKGROUND, FP_OFFSET, IP_MAX_DEPTH, L_POSITION, M_IOR, M_KR, M_KT, O_KIND, PRIMARY, R_DEPTH, R_KIND, R_SKIP, R_TREE,
    R_WEIGHT, RAY_FIELDS, REFLECTED, TRANSMITTED,
)

#: Rays whose nearest hits are found together; a run's pixels (trace._RUN), so one
#: sample of a run is one batch of primary rays (a wave of trees). 128 rather than 64:
#: 1-2.5% faster on the Whitted, glass and knot images, 32 was 7% slower and 256 no
#: better (docs/speed.md).
BATCH = 128
#: How far past its bounding sphere an object is still kept for a batch's rays
#: (may_be_hit, shadow_casters), relative to the size of the numbers: 2⁻²⁰, ~1e10 times
#: a float64 rounding and 16 times a float32 one, and four times the offset of a
#: secondary ray's origin besides (_margin).
CULL_MARGIN = REAL(2.0 ** -20)
# The batch's rows past a ray's fields: the run's pixel sums (column q: pixel q), and
# the trees' (column k: the tree of the wave's k-th primary ray): its sum and that
# sum's rounding error, and its pixel.
_SUM, _TREE_SUM, _TREE_ERROR, _TREE_PIXEL = RAY_FIELDS, RAY_FIELDS + 3, RAY_FIELDS + 6, RAY_FIELDS + 9
_BATCH_ROWS = RAY_FIELDS + 10


def pool_size(max_depth: int) -> int:
    """The rays that can wait in the pool: BATCH·2·max_depth.

    A batch is taken from the top, where the deepest rays are (children go on above
    their parents), so a ray of depth δ − 1 is only taken once no deeper ray waits, and
    at that moment every ray of depth δ in the pool is a child of that one batch: at
    most 2·BATCH of each depth from 1 to max_depth. Primary rays enter the batch
    directly, when the pool is empty.
    """
    return BATCH * 2 * max(max_depth, 1)


# Where each of a worker's arrays lies in memory, in bytes. A processor core that loads
# from an address whose last 12 bits match those of a store still in flight takes the
# load to depend on the store ("4K aliasing"), and stalls. Batch rows BATCH floats long
# (1,024 bytes) put every fourth row at the same column on the same 12 bits, and where
# np.empty happened to put the hits 16 bytes past the batch's rows modulo 4,096 every
# row of the hits too: that worker traced 30% fewer pixels than the other in the same
# time (docs/speed.md). With rows 1,312 bytes apart, and the hits 192 bytes past a page
# boundary where the batch starts on one, no two of their 24 rows begin within 160 bytes
# of each other modulo 4,096 (4,096 / 24 is the most there can be: 170). Where the pool
# lies made no difference (its rows are read and written a ray at a time).
_ROW_BYTES, _BATCH_AT, _HITS_AT, _POOL_AT = 1312, 0, 192, 2048
_PAGE = 4096


def _placed(shape: tuple[int, ...], at: int) -> np.ndarray:
    """An empty C-contiguous REAL array of ``shape`` whose data begins ``at`` bytes past a
    4,096-byte boundary."""
    size, item = int(np.prod(shape)), np.dtype(REAL).itemsize
    raw = np.empty(size + _PAGE // item, REAL)   # room to start up to a page late
    start = (at - raw.ctypes.data) % _PAGE // item
    return raw[start:start + size].reshape(shape)


def work_for(packed, workers: int) -> list[tuple[np.ndarray, ...]]:
    """What each of ``workers`` tracing the scene ``packed`` at once works in: its ray pool
    (a ray a row), its batch (a ray a column, and the pixel sums; BATCH columns used of
    each row) and the batch's hits (t, object, part), each placed so that their rows do
    not alias; and its lists of the objects a batch's rays may meet (a row for each
    light's shadow rays, :func:`shadow_casters`, and one for the rays themselves,
    :func:`may_be_hit`: a count, then the objects)."""
    row = _ROW_BYTES // np.dtype(REAL).itemsize
    lights, objects = packed.lights.shape[0], packed.obj_i.shape[0]
    return [(_placed((pool_size(int(packed.ip[IP_MAX_DEPTH])), RAY_FIELDS), _POOL_AT),
             _placed((_BATCH_ROWS, row), _BATCH_AT), _placed((3, row), _HITS_AT),
             np.empty((lights + 1, objects + 1), REAL)) for _ in range(workers)]


@inline
def _put3(a, row, col, v):
    a[row, col], a[row + 1, col], a[row + 2, col] = v[0], v[1], v[2]


@inline
def _get3(a, row, col):
    return a[row, col], a[row + 1, col], a[row + 2, col]


@inline
def _push(pool, top, o, d, w, depth, kind, skip, tree):
    ray = pool[top]
    ray[0], ray[1], ray[2], ray[3], ray[4], ray[5] = o[0], o[1], o[2], d[0], d[1], d[2]
    ray[R_WEIGHT], ray[R_DEPTH], ray[R_KIND], ray[R_SKIP], ray[R_TREE] = w, depth, kind, skip, tree
    return top + 1


@inline
def _two_sum(a, b):
    """a + b rounded, and its rounding error: s + e = a + b exactly (Knuth's TwoSum)."""
    s = a + b
    b_part = s - a
    return s, (a - (s - b_part)) + (b - b_part)


@inline
def _add_to_tree(batch, tree, c, w):
    """The tree's sum += w·c, its rounding error kept."""
    r, er = _two_sum(batch[_TREE_SUM, tree], w * c[0])
    g, eg = _two_sum(batch[_TREE_SUM + 1, tree], w * c[1])
    b, eb = _two_sum(batch[_TREE_SUM + 2, tree], w * c[2])
    _put3(batch, _TREE_SUM, tree, (r, g, b))
    _put3(batch, _TREE_ERROR, tree, (batch[_TREE_ERROR, tree] + er, batch[_TREE_ERROR + 1, tree] + eg,
                                     batch[_TREE_ERROR + 2, tree] + eb))


@inline
def _nearest(packed, batch, n, hits, casters):
    """The closest hit of rays 0..n−1 of the batch over all objects but the one each
    cannot hit (slide 14); ties go to the earlier object, as in trace._nearest. Only
    the objects that some ray of the batch may meet are tested (:func:`may_be_hit`)."""
    tt, oo, pp = hits[0], hits[1], hits[2]
    for k in range(n):
        tt[k], oo[k], pp[k] = INF, -1.0, -1.0
    row = packed.lights.shape[0]
    may_be_hit(packed, batch, n, casters, row)
    for i in range(int(casters[row, 0])):
        obj = int(casters[row, 1 + i])
        hit_batch(packed, obj, packed.obj_i[obj, O_KIND], batch, n, tt, oo, pp)


@inline
def may_be_hit(packed, batch, n, casters, row):
    """Row ``row`` of ``casters``: how many objects, then which (in order), some ray of
    0..n−1 of the batch may meet.

    The rays start within ρ of m (the centre and half diagonal of the box around their
    origins) and go in directions within θ of a (their mean direction, made unit; cos θ
    the least d·a), so every point of them lies within ρ of the cone of apex m, axis a
    and half-angle θ. An object whose bounding sphere (c, r) is farther than r + ρ from
    that cone is met by none, with the margin of :func:`shadow_casters`. The distance
    from c to the cone is |c − m|·sin(φ − θ), φ the angle between c − m and a, or |c − m|
    where φ − θ is over 90°. A batch whose cone is wider than a half-space keeps every object.
    """
    lo0, lo1, lo2, hi0, hi1, hi2, a0, a1, a2 = INF, INF, INF, -INF, -INF, -INF, 0.0, 0.0, 0.0
    for k in range(n):
        lo0, lo1, lo2 = min(lo0, batch[0, k]), min(lo1, batch[1, k]), min(lo2, batch[2, k])
        hi0, hi1, hi2 = max(hi0, batch[0, k]), max(hi1, batch[1, k]), max(hi2, batch[2, k])
        a0, a1, a2 = a0 + batch[3, k], a1 + batch[4, k], a2 + batch[5, k]
    objects = packed.obj_i.shape[0]
    length = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    cos_t = -1.0
    if length > 0.0:
        a0, a1, a2 = a0 / length, a1 / length, a2 / length
        cos_t = 1.0
        for k in range(n):
            cos_t = min(cos_t, a0 * batch[3, k] + a1 * batch[4, k] + a2 * batch[5, k])
    if not cos_t > 0.0:
        for obj in range(objects):
            casters[row, 1 + obj] = obj
        casters[row, 0] = objects
        return
    cos_t = min(cos_t, 1.0)
    sin_t = math.sqrt(1.0 - cos_t * cos_t)
    m, rho = _ball_around(lo0, lo1, lo2, hi0, hi1, hi2)
    count = 0
    for obj in range(objects):
        c, r = row3(packed.bound[obj], 0), packed.bound[obj, 3]
        w = sub(c, m)
        far = norm(w)
        reach = r + rho + _margin(packed, max_abs(m) + rho + max_abs(c) + r + far)
        keep = True
        if far > reach:
            cos_p = dot(w, (a0, a1, a2)) / far
            if cos_p < cos_t:               # c lies outside the cone
                sin_p = math.sqrt(max(1.0 - cos_p * cos_p, 0.0))
                gap = far
                if cos_p * cos_t + sin_p * sin_t > 0.0:   # φ − θ under 90°
                    gap = far * (sin_p * cos_t - cos_p * sin_t)
                keep = not gap > reach
        if keep:
            casters[row, 1 + count] = obj
            count += 1
    casters[row, 0] = count


@inline
def _ball_around(lo0, lo1, lo2, hi0, hi1, hi2):
    """The centre and half diagonal of the box lo..hi: a ball around the points in it."""
    m = (0.5 * (lo0 + hi0), 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2))
    return m, 0.5 * math.sqrt((hi0 - lo0) ** 2 + (hi1 - lo1) ** 2 + (hi2 - lo2) ** 2)


@inline
def _margin(packed, size):
    """How far past an object's bounding sphere a ray whose numbers are about ``size``
    may still meet it, as the kernel computes it: far above the rounding of the ray's
    hit point and test, and of its origin's offset off the surface (FP_OFFSET·size at
    most)."""
    return (CULL_MARGIN + 4.0 * packed.fp[FP_OFFSET]) * size


@inline
def shadow_casters(packed, batch, n, hits, casters):
    """Row l of ``casters``: how many objects, then which (in order), may lie on a shadow
    ray from a hit of rays 0..n−1 of the batch to light l; the others are left out of
    those rays' tests, which they would all have missed.

    Every such ray lies within ρ of the segment from the light to m, where m and ρ are
    the centre and half diagonal of the box around the batch's hit points o + t·d. An
    object whose bounding sphere (c, r) is farther than r + ρ from that segment cannot
    meet one, with a margin (:func:`_margin`) far above the distance from o + t·d to the
    hit point the shading finds and to the shadow ray's offset origin. Left as they were
    where the batch has no hit (and so no shadow ray).
    """
    lo0, lo1, lo2, hi0, hi1, hi2, size = INF, INF, INF, -INF, -INF, -INF, 0.0
    for k in range(n):
        hit = hits[1, k] >= 0.0
        t = hits[0, k] if hit else 0.0
        p0, p1, p2 = batch[0, k] + t * batch[3, k], batch[1, k] + t * batch[4, k], batch[2, k] + t * batch[5, k]
        lo0, lo1, lo2 = min(lo0, p0) if hit else lo0, min(lo1, p1) if hit else lo1, min(lo2, p2) if hit else lo2
        hi0, hi1, hi2 = max(hi0, p0) if hit else hi0, max(hi1, p1) if hit else hi1, max(hi2, p2) if hit else hi2
        size = max(size, abs(batch[0, k]) + abs(batch[1, k]) + abs(batch[2, k]) + t) if hit else size
    if not hi0 >= lo0:          # no hit: no shadow ray
        return
    m, rho = _ball_around(lo0, lo1, lo2, hi0, hi1, hi2)
    objects = packed.obj_i.shape[0]
    for light in range(packed.lights.shape[0]):
        source = row3(packed.lights[light], L_POSITION)
        a = sub(m, source)
        aa = dot(a, a)
        count = 0
        for obj in range(objects):
            c, r = row3(packed.bound[obj], 0), packed.bound[obj, 3]
            w = sub(c, source)
            s = min(max(dot(w, a) / aa, 0.0), 1.0) if aa > 0.0 else 0.0
            gap = norm(sub(w, mul(a, s)))
            if not gap > r + rho + _margin(packed, size + max_abs(source) + max_abs(c) + r + rho):
                casters[light, 1 + count] = obj
                count += 1
        casters[light, 0] = count


@jit
def trace_run(packed, pixels, lo, hi, s0, s1, out, rows, pool, batch, hits, casters, counts, rc):
    """Samples s0..s1−1 of pixels lo..hi−1 of ``pixels`` (at most BATCH of them) into
    ``out`` (sums, pixel k's in row ``rows[k]``); ``counts`` gains the rays by kind."""
    no_record = pool[:0, :0]
    for q in range(hi - lo):
        _put3(batch, _SUM, q, (0.0, 0.0, 0.0))
    bg = row3(packed.fp, FP_BACKGROUND)
    q, m = 0, s0                  # the next primary ray: sample m of the run's pixel q
    top, trees = 0, 0
    while top > 0 or (q < hi - lo and s1 > s0):
        n = 0
        if top == 0:              # a new wave: primary rays, one tree each
            while q < hi - lo and n < BATCH:
                o, d = primary_ray(packed, pixels[lo + q, 0], pixels[lo + q, 1], m)
                _put3(batch, 0, n, o)
                _put3(batch, 3, n, d)
                batch[R_WEIGHT, n], batch[R_DEPTH, n], batch[R_KIND, n] = 1.0, 0.0, PRIMARY
                batch[R_SKIP, n], batch[R_TREE, n], batch[_TREE_PIXEL, n] = -1.0, n, q
                _put3(batch, _TREE_SUM, n, (0.0, 0.0, 0.0))
                _put3(batch, _TREE_ERROR, n, (0.0, 0.0, 0.0))
                n += 1
                m += 1
                if m == s1:
                    q, m = q + 1, s0
            trees = n
        else:
            n = min(BATCH, top)
            top -= n
            for k in range(n):
                ray = pool[top + k]
                for field in range(RAY_FIELDS):
                    batch[field, k] = ray[field]
        _nearest(packed, batch, n, hits, casters)
        shadow_casters(packed, batch, n, hits, casters)
        for k in range(n):
            w, depth, tree = batch[R_WEIGHT, k], int(batch[R_DEPTH, k]), int(batch[R_TREE, k])
            counts[int(batch[R_KIND, k])] += 1
            obj = int(hits[1, k])
            if obj < 0:
                _add_to_tree(batch, tree, bg, w)
                continue
            o, d, t, part = _get3(batch, 0, k), _get3(batch, 3, k), hits[0, k], int(hits[2, k])
            p, n_out, entering, Ng, N, eps, local, _ = shade_hit(packed, obj, part, o, d, t, -1, no_record, rc,
                                                                  False, counts, casters)
            _add_to_tree(batch, tree, local, w)

            # Secondary rays (slides 17–20), as trace_ray spawns them.
            kr, kt = packed.mat[obj, M_KR], packed.mat[obj, M_KT]
            tir = False
            if kt > 0.0:
                ior = packed.mat[obj, M_IOR]
                eta = 1.0 / ior if entering else ior
                T, tir = transmitted(d, N, Ng, eta)
                if not tir and child_stop(packed, depth + 1, w * kt) == 0:
                    top = _push(pool, top, spawn(p, n_out, T, eps), T, w * kt, depth + 1, TRANSMITTED,
                                cannot_rehit(packed, obj, T, n_out), tree)
            k_reflect = kr + kt if tir else kr
            if k_reflect > 0.0:
                R = reflected(d, N, Ng)
                if child_stop(packed, depth + 1, w * k_reflect) == 0:
                    top = _push(pool, top, spawn(p, n_out, R, eps), R, w * k_reflect, depth + 1, REFLECTED,
                                cannot_rehit(packed, obj, R, n_out), tree)
        if top == 0:              # the wave's trees are done: each rounded once, into its pixel
            for tree in range(trees):
                pixel = int(batch[_TREE_PIXEL, tree])
                batch[_SUM, pixel] += batch[_TREE_SUM, tree] + batch[_TREE_ERROR, tree]
                batch[_SUM + 1, pixel] += batch[_TREE_SUM + 1, tree] + batch[_TREE_ERROR + 1, tree]
                batch[_SUM + 2, pixel] += batch[_TREE_SUM + 2, tree] + batch[_TREE_ERROR + 2, tree]
    for q in range(hi - lo):
        row = rows[lo + q]
        out[row, 0], out[row, 1], out[row, 2] = _get3(batch, _SUM, q)
