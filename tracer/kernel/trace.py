"""The recursive ray tracer (slides 15–27) and the image kernel (slides 11–12, 30–31).

    I(P) = I_local(P) + kr·I(P_r) + kt·I(P_t)      (slide 27)

Expanding the recursion, a pixel is Σ w·I_local over the rays of its tree plus
w·background for each ray that leaves the scene, where w is the product of the
k's along the path (the ray's weight). ``trace_ray`` walks one pixel's tree with an
explicit stack in that form, so deep trees (TIR trapped in a ball, two facing
mirrors) never hit a recursion limit, and with ``record`` on writes every ray to the
ray-tree arrays (a clicked pixel's tree). The image kernel, :func:`render_runs`,
takes the same sum over many pixels' trees at once, a batch of rays at a time
(:mod:`tracer.kernel.batch`), with the same functions for every hit, shadow ray and
child: a pixel's tree and its value in the image agree to the last bits.
"""

import math

import numpy as np

from tracer.kernel.atomic import take
from tracer.kernel.batch import BATCH, trace_run, work_for  # noqa: F401 -- work_for: tracing's buffers
from tracer.kernel.dispatch import cannot_rehit, first_hit
from tracer.kernel.rays import child_stop, primary_ray
from tracer.kernel.shade import reflected, shade_hit, spawn, transmitted
from tracer.kernel.vec import REAL, inline, jit, put3, row3
from tracer.layout import (
    FP_AMBIENT, FP_BACKGROUND, M_IOR, M_KA, M_KR, M_KT, N_AMBIENT, N_DEPTH, N_DIRECTION, N_ENTERING,
    N_HIT, N_KIND, N_KR, N_KT, N_LOCAL, N_NORMAL, N_OBJECT, N_OD, N_ORIGIN, N_PARENT, N_PART, N_POINT,
    N_SAMPLE, N_SHADOW_COUNT, N_SHADOW_FIRST, N_STOP, N_T, N_TIR, N_WEIGHT, PRIMARY, RC_NODES,
    RC_SHADOWS, RC_TRUNCATED, REFLECTED, STOP_MISS, TRANSMITTED,
)

# Stack rows: origin (0..2), direction (3..5), weight, depth, kind, parent node, tir,
# and the object the ray cannot hit (the one it leaves, see shapes.cannot_rehit).
_WEIGHT, _DEPTH, _KIND, _PARENT, _TIR, _SKIP = 6, 7, 8, 9, 10, 11
_STACK_FIELDS = 12


def stack_for(max_depth: int) -> np.ndarray:
    """The ray stack of one pixel's recorded tree: depth first, it never holds more
    than max_depth + 2 rays."""
    return np.empty((2 * max_depth + 4, _STACK_FIELDS), REAL)


@inline
def _push(stack, top, o, d, weight, depth, kind, parent, tir, skip):
    row = stack[top]
    put3(row, 0, o)
    put3(row, 3, d)
    row[_WEIGHT], row[_DEPTH], row[_KIND], row[_PARENT], row[_TIR] = weight, depth, kind, parent, tir
    row[_SKIP] = skip
    return top + 1


@inline
def _new_node(nodes, rc, o, d, weight, depth, kind, parent, tir, sample):
    row = rc[RC_NODES]
    if rc[RC_TRUNCATED] != 0 or row >= nodes.shape[0]:
        rc[RC_TRUNCATED] = 1
        return -1
    rc[RC_NODES] += 1
    rec = nodes[row]
    rec[:] = 0.0
    rec[N_PARENT], rec[N_KIND], rec[N_DEPTH], rec[N_WEIGHT] = parent, kind, depth, weight
    put3(rec, N_ORIGIN, o)
    put3(rec, N_DIRECTION, d)
    rec[N_TIR], rec[N_SAMPLE], rec[N_OBJECT] = tir, sample, -1
    rec[N_SHADOW_FIRST] = rc[RC_SHADOWS]
    return row


@jit
def trace_ray(packed, o, d, stack, nodes, shadows, rc, record, counts, sample):
    """I of the primary ray o + t·d (d unit): the whole ray tree, depth first.

    ``counts`` gains the rays traced by kind (primary, reflected, transmitted, shadow).
    """
    bg = row3(packed.fp, FP_BACKGROUND)
    r, g, b = 0.0, 0.0, 0.0
    top = _push(stack, 0, o, d, 1.0, 0, PRIMARY, -1, 0, -1)
    while top > 0:
        top -= 1
        ray = stack[top]
        o, d = row3(ray, 0), row3(ray, 3)
        w, depth, kind, skip = ray[_WEIGHT], int(ray[_DEPTH]), int(ray[_KIND]), int(ray[_SKIP])
        counts[kind] += 1
        node = -1
        if record:
            node = _new_node(nodes, rc, o, d, w, depth, kind, int(ray[_PARENT]), ray[_TIR], sample)
        t, obj, part = _nearest(packed, o, d, skip)
        if obj < 0:
            r, g, b = r + w * bg[0], g + w * bg[1], b + w * bg[2]
            if node >= 0:
                nodes[node, N_STOP] = STOP_MISS
            continue
        p, n_out, entering, Ng, N, eps, local, od = shade_hit(packed, obj, part, o, d, t, node, shadows, rc,
                                                              record and node >= 0, counts, stack[:0, :0])
        r, g, b = r + w * local[0], g + w * local[1], b + w * local[2]

        # Secondary rays (slides 17–20); the transmitted one is pushed first so
        # the reflected one is traced (and recorded) first.
        kr, kt = packed.mat[obj, M_KR], packed.mat[obj, M_KT]
        stop, tir = 0, False
        if kt > 0.0:
            ior = packed.mat[obj, M_IOR]
            eta = 1.0 / ior if entering else ior
            T, tir = transmitted(d, N, Ng, eta)
            if not tir:
                why = child_stop(packed, depth + 1, w * kt)
                if why == 0:
                    top = _push(stack, top, spawn(p, n_out, T, eps), T, w * kt, depth + 1,
                                TRANSMITTED, node, 0, cannot_rehit(packed, obj, T, n_out))
                stop = why
        k_reflect = kr + kt if tir else kr
        if k_reflect > 0.0:
            R = reflected(d, N, Ng)
            why = child_stop(packed, depth + 1, w * k_reflect)
            if why == 0:
                top = _push(stack, top, spawn(p, n_out, R, eps), R, w * k_reflect, depth + 1,
                            REFLECTED, node, 1 if tir else 0, cannot_rehit(packed, obj, R, n_out))
            if stop == 0:
                stop = why
        if node >= 0:
            rec = nodes[node]
            rec[N_HIT], rec[N_T], rec[N_OBJECT], rec[N_PART] = 1.0, t, obj, part
            rec[N_ENTERING] = 1.0 if entering else 0.0
            put3(rec, N_POINT, p)
            put3(rec, N_NORMAL, N)
            put3(rec, N_LOCAL, local)
            put3(rec, N_OD, od)
            ka, ia = packed.mat[obj, M_KA], row3(packed.fp, FP_AMBIENT)
            put3(rec, N_AMBIENT, (ka * ia[0] * od[0], ka * ia[1] * od[1], ka * ia[2] * od[2]))
            rec[N_KR], rec[N_KT], rec[N_STOP] = kr, kt, stop
            rec[N_SHADOW_COUNT] = rc[RC_SHADOWS] - rec[N_SHADOW_FIRST]
    return r, g, b


@inline
def _nearest(packed, o, d, skip):
    """The closest hit over all objects but ``skip`` (slide 14); ties go to the earlier object."""
    best_t, best_obj, best_part = math.inf, -1, -1
    for obj in range(packed.obj_i.shape[0]):
        if obj == skip:
            continue
        t, part = first_hit(packed, obj, o, d, best_t)
        if t < best_t:
            best_t, best_obj, best_part = t, obj, part
    return best_t, best_obj, best_part


@inline
def trace_pixel(packed, i, j, s0, s1, stack, nodes, shadows, rc, record, counts):
    """Σ over samples s0..s1−1 of pixel (i, j) of I(primary ray); the caller divides.
    A pixel's recorded tree (tracing.record_pixel); the image kernel's runs of pixels are
    :func:`tracer.kernel.batch.trace_run`."""
    r, g, b = 0.0, 0.0, 0.0
    for m in range(s0, s1):
        o, d = primary_ray(packed, i, j, m)
        c = trace_ray(packed, o, d, stack, nodes, shadows, rc, record, counts, m)
        r, g, b = r + c[0], g + c[1], b + c[2]
    return r, g, b


#: Pixels in a run: neighbours follow similar paths, which the branch predictor likes
#: (and a run of two 8 × 8 tiles side by side, tracing.tiled_pixels, keeps a mesh's nodes
#: in cache); one sample of a run is one batch of primary rays (batch.BATCH).
_RUN = BATCH


@jit
def render_runs(packed, pixels, s0, s1, out, rows, pool, batch, hits, casters, counts, next_run, w):
    """Worker w's share of tracing samples s0..s1−1 of each (i, j) in ``pixels`` into
    ``out`` (sums): pixel k's into row ``rows[k]`` of it.

    The pixels go in runs of _RUN neighbours, each traced by batch.trace_run. Each
    worker (tracing.render_pixels starts one a thread, all on the same ``next_run``)
    takes the next run nobody has taken (``next_run[0]``, counted atomically) until none
    is left, so a thread that the machine slows, or that drew the harder pixels, takes
    fewer of them. Worker w works in its own ``pool``, ``batch`` and ``hits``
    (batch.work_for) and adds its rays by kind to ``counts[w]``. A run is the same
    pixels whichever worker takes it, and is traced the same way, so the image is the
    same to the bit. Nothing is allocated here (see vec.OPTIONS), and the GIL is not
    held, so the workers run side by side.
    """
    n = pixels.shape[0]
    runs = (n + _RUN - 1) // _RUN
    rc = counts[w, 4:]
    run = take(next_run)
    while run < runs:
        start = run * _RUN
        trace_run(packed, pixels, start, min(start + _RUN, n), s0, s1, out, rows, pool, batch, hits, casters, counts[w],
                  rc)
        run = take(next_run)
