"""Rays from pixels (slides 11–12, 30–31), and when a ray has no children (slide 24):
shared by the image kernel (:mod:`tracer.kernel.batch`) and the recorded ray tree
(:mod:`tracer.kernel.trace`)."""

import numpy as np

from tracer.kernel.vec import inline, jit, madd, mul, row3, unit
from tracer.layout import (
    FP_DU, FP_DV, FP_EYE_VCS, FP_EYE_WORLD, FP_MIN_CONTRIBUTION, FP_N, FP_U, FP_V, FP_WL, FP_WT,
    IP_GRID_K, IP_JITTER, IP_MAX_DEPTH, IP_SEED, STOP_CONTRIBUTION, STOP_DEPTH,
)


@jit
def _uniform(seed, i, j, m, dim):
    """A reproducible uniform number in [0, 1) for (seed, pixel, sample, dimension):
    splitmix64 hashing, the same whichever thread renders the pixel."""
    x = np.uint64(seed)
    for value in (i, j, m, dim):
        x = x ^ np.uint64(value)
        x = x + np.uint64(0x9E3779B97F4A7C15)
        x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        x = x ^ (x >> np.uint64(31))
    return float(x >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@inline
def primary_ray(packed, i, j, m):
    """Sample m of pixel (i, j): through (u_i, v_j, 0) for one sample, else through the
    centre (grid) or a random point (jitter) of sub-cell m of the k×k grid over
    [u_i ± Δu/2] × [v_j ± Δv/2]. dir = ((u, v, 0) − e)M, normalised (slides 11–12, 31)."""
    fp = packed.fp
    u = fp[FP_WL] + float(i) * fp[FP_DU]
    v = fp[FP_WT] - float(j) * fp[FP_DV]
    grid = packed.ip[IP_GRID_K]
    if grid > 1:
        a, b = m % grid, m // grid
        su, sv = 0.5, 0.5
        if packed.ip[IP_JITTER]:
            su = _uniform(packed.ip[IP_SEED], i, j, m, 0)
            sv = _uniform(packed.ip[IP_SEED], i, j, m, 1)
        u += ((float(a) + su) / float(grid) - 0.5) * fp[FP_DU]
        v -= ((float(b) + sv) / float(grid) - 0.5) * fp[FP_DV]
    eu, ev, en = row3(fp, FP_EYE_VCS)
    # ((u, v, 0) − e) M: the rows u, v, n of M weighted by the VCS components
    d = madd(madd(mul(row3(fp, FP_U), u - eu), row3(fp, FP_V), v - ev), row3(fp, FP_N), -en)
    return row3(fp, FP_EYE_WORLD), unit(d)


@inline
def child_stop(packed, depth, weight):
    """Why a child ray of this depth and weight is not traced (slide 24), or 0."""
    if depth > packed.ip[IP_MAX_DEPTH]:
        return STOP_DEPTH
    if weight < packed.fp[FP_MIN_CONTRIBUTION]:
        return STOP_CONTRIBUTION
    return 0
