"""Roots along a ray shared by the shapes: the stable quadratic, and counting crossings."""

import math

from tracer.kernel.vec import INF, jit


@jit
def stable_quadratic(a, b, c, disc):
    """The roots of a·t² + 2b·t + c = 0, given its discriminant disc = b² − ac ≥ 0
    computed without cancellation, sorted (Ray Tracing Gems ch. 7):
    q = −(b + sign(b)√disc), roots c/q and q/a. (inf, inf) when q = 0."""
    q = -(b + math.copysign(math.sqrt(disc), b))
    if q == 0.0:
        return INF, INF
    t0 = c / q
    t1 = q / a
    return (t0, t1) if t0 <= t1 else (t1, t0)


@jit
def crossings_between(t0, t1, t_max):
    """How many of the roots t0, t1 lie in 0 < t < t_max, and the first of them
    (a shadow ray crossing a solid's surface: in, out, or both)."""
    count, first = 0, INF
    for t in (t0, t1):
        if 0.0 < t < t_max:
            count += 1
            first = min(first, t)
    return count, first
