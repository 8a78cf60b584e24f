"""Ray–shape intersection in object space (slides 13–14), exact and robust.

Every shape gives its roots along R(t) = o + t·d with d as carried into object
space by the inverse transform (not renormalised, so t stays the world t), and
a surface function that reprojects the hit point onto the surface and returns
the outward normal there (shared/research/hard-cases.md, item 4).
"""

import math

import numpy as np

from tracer.kernel.vec import inline, affine, cross, dot, jit, linear, madd, mul, row3, sub, unit
from tracer.layout import (
    BOX, MESH, O_KIND, O_TRANSFORMED, O_TRI_COUNT, O_TRI_START, PLANE, SPHERE, TRIANGLE,
)

INF = np.inf


@jit
def sphere_roots(center, radius, o, d):
    """The roots of |o + t·d − c|² = r² that can be positive, stable (Ray Tracing Gems ch. 7).

    With f = o − c, a = d·d, b' = f·d and l = f − (b'/a)d the discriminant is
    a(r² − |l|²), free of the cancellation in b'² − a(f·f − r²); then
    q = −(b' + sign(b')√disc), roots (f·f − r²)/q and q/a. A ray that starts
    outside (f·f > r²) and moves away (b' > 0) has two negative roots and is
    rejected before the square root. Misses give (inf, inf).
    """
    f = sub(o, center)
    b = dot(f, d)
    c = dot(f, f) - radius * radius
    if c > 0.0 and b > 0.0:
        return INF, INF
    a = dot(d, d)
    l = madd(f, d, -b / a)
    disc = a * (radius * radius - dot(l, l))
    if disc < 0.0:
        return INF, INF
    q = -(b + math.copysign(math.sqrt(disc), b))
    if q == 0.0:
        return INF, INF
    t0 = c / q
    t1 = q / a
    return (t0, t1) if t0 <= t1 else (t1, t0)


@jit
def plane_root(point, normal, o, d):
    """t = n·(q − o) / (n·d); a ray parallel to the plane never hits it.

    Taken as n·(q − o)·(1/(n·d)), the very operations of the box's slab test, so a
    plane lying on a box face gives bit for bit the same t and the tie goes to the
    earlier object, not to rounding (hard case 12).
    """
    denom = dot(normal, d)
    if denom == 0.0:
        return INF
    return dot(normal, sub(point, o)) * (1.0 / denom)


@jit
def box_slabs(lo, hi, o, d):
    """Slab test (Kay–Kajiya), branching on d_i = 0 so no 0·inf NaN appears.

    Returns (t_near, t_far, face_near, face_far); face = 2·axis + (1 at max side).
    Ties go to the lowest axis, so edges and corners are deterministic.
    """
    t_near, t_far = -INF, INF
    face_near, face_far = -1, -1
    for axis in range(3):
        if d[axis] == 0.0:
            if o[axis] < lo[axis] or o[axis] > hi[axis]:
                return INF, INF, -1, -1
            continue
        inv = 1.0 / d[axis]
        t_lo = (lo[axis] - o[axis]) * inv
        t_hi = (hi[axis] - o[axis]) * inv
        face_lo, face_hi = 2 * axis, 2 * axis + 1
        if t_lo > t_hi:
            t_lo, t_hi = t_hi, t_lo
            face_lo, face_hi = face_hi, face_lo
        if t_lo > t_near:
            t_near, face_near = t_lo, face_lo
        if t_hi < t_far:
            t_far, face_far = t_hi, face_hi
    if t_near > t_far or face_near < 0:
        return INF, INF, -1, -1
    return t_near, t_far, face_near, face_far


@jit
def triangle_hit(a, b, c, o, d):
    """Watertight ray–triangle test (Woop, Benthin & Wald, JCGT 2013).

    The ray is sheared to +z; the three edge functions U, V, W are the same
    numbers for two triangles sharing an edge, so no ray slips between them.
    Returns (t, U, V, W, det): weights of a, b, c are U/det, V/det, W/det.
    """
    kz = 0
    if abs(d[1]) > abs(d[kz]):
        kz = 1
    if abs(d[2]) > abs(d[kz]):
        kz = 2
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    if d[kz] < 0.0:
        kx, ky = ky, kx
    sx, sy, sz = d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]
    pa, pb, pc = sub(a, o), sub(b, o), sub(c, o)
    ax, ay = pa[kx] - sx * pa[kz], pa[ky] - sy * pa[kz]
    bx, by = pb[kx] - sx * pb[kz], pb[ky] - sy * pb[kz]
    cx, cy = pc[kx] - sx * pc[kz], pc[ky] - sy * pc[kz]
    u = cx * by - cy * bx
    v = ax * cy - ay * cx
    w = bx * ay - by * ax
    if (u < 0.0 or v < 0.0 or w < 0.0) and (u > 0.0 or v > 0.0 or w > 0.0):
        return INF, 0.0, 0.0, 0.0, 0.0
    det = u + v + w
    if det == 0.0:
        return INF, 0.0, 0.0, 0.0, 0.0
    t_scaled = (u * pa[kz] + v * pb[kz] + w * pc[kz]) * sz
    return t_scaled / det, u, v, w, det


@inline
def to_object(P, k, o, d):
    """The lecture's "equivalent transformation for the ray": o, d by the inverse transform."""
    if P.obj_i[k, O_TRANSFORMED] == 0:
        return o, d
    return affine(P.obj_inv[k], o), linear(P.obj_inv[k], d)


@inline
def _triangle(P, index):
    tri = P.tris[index]
    return ((tri[0, 0], tri[0, 1], tri[0, 2]),
            (tri[1, 0], tri[1, 1], tri[1, 2]),
            (tri[2, 0], tri[2, 1], tri[2, 2]))


@inline
def _in_bounds(P, k, o, d, t_max):
    t_near, t_far, _, _ = box_slabs(row3(P.obj_f[k], 0), row3(P.obj_f[k], 3), o, d)
    return t_near <= t_max and t_far >= 0.0


@inline
def first_hit(P, k, o, d, t_max):
    """Nearest root of object k with 0 < t < t_max, as (t, part); (inf, -1) if none.

    ``part`` tells :func:`surface` where it was hit: the box face or the triangle.
    """
    o, d = to_object(P, k, o, d)
    kind = P.obj_i[k, O_KIND]
    f = P.obj_f[k]
    t, part = INF, 0
    if kind == SPHERE:
        t0, t1 = sphere_roots(row3(f, 0), f[3], o, d)
        t = t0 if t0 > 0.0 else t1
    elif kind == PLANE:
        t = plane_root(row3(f, 0), row3(f, 3), o, d)
    elif kind == BOX:
        t_near, t_far, face_near, face_far = box_slabs(row3(f, 0), row3(f, 3), o, d)
        t, part = (t_near, face_near) if t_near > 0.0 else (t_far, face_far)
    else:
        if kind == MESH and not _in_bounds(P, k, o, d, t_max):
            return INF, -1
        start = P.obj_i[k, O_TRI_START]
        for index in range(start, start + P.obj_i[k, O_TRI_COUNT]):
            a, b, c = _triangle(P, index)
            ti = triangle_hit(a, b, c, o, d)[0]
            if 0.0 < ti < t:
                t, part = ti, index
    if 0.0 < t < t_max:
        return t, part
    return INF, -1


@inline
def crossings(P, k, o, d, t_max):
    """How many times the segment 0 < t < t_max crosses object k's surface, and the first t.

    A shadow ray's transmittance is the product of kt over the surfaces it crosses
    (shared/spec/model.md §5): a glass ball crossed through counts twice.
    """
    o, d = to_object(P, k, o, d)
    kind = P.obj_i[k, O_KIND]
    f = P.obj_f[k]
    count, first = 0, INF
    if kind == SPHERE or kind == BOX:
        if kind == SPHERE:
            t0, t1 = sphere_roots(row3(f, 0), f[3], o, d)
        else:
            t0, t1, _, _ = box_slabs(row3(f, 0), row3(f, 3), o, d)
        for t in (t0, t1):
            if 0.0 < t < t_max:
                count += 1
                first = min(first, t)
    elif kind == PLANE:
        t = plane_root(row3(f, 0), row3(f, 3), o, d)
        if 0.0 < t < t_max:
            count, first = 1, t
    else:
        if kind == MESH and not _in_bounds(P, k, o, d, t_max):
            return 0, INF
        start = P.obj_i[k, O_TRI_START]
        for index in range(start, start + P.obj_i[k, O_TRI_COUNT]):
            a, b, c = _triangle(P, index)
            t = triangle_hit(a, b, c, o, d)[0]
            if 0.0 < t < t_max:
                count += 1
                first = min(first, t)
    return count, first


@inline
def cannot_rehit(P, k, direction, n_out):
    """k if a ray leaving object k's surface along ``direction`` cannot meet k again, else −1.

    Exact geometry, not a tolerance: a plane or a lone triangle is met at most
    once, and a convex solid (sphere, box) is never met again by a ray going
    outwards. A mesh may be met again. Such rays skip the object altogether,
    which also saves the test.
    """
    kind = P.obj_i[k, O_KIND]
    if kind == PLANE or kind == TRIANGLE:
        return k
    if (kind == SPHERE or kind == BOX) and dot(direction, n_out) > 0.0:
        return k
    return -1


@inline
def surface(P, k, part, o, d, t):
    """Hit point reprojected onto object k's surface, and the unit outward normal, in world space.

    Sphere p ← c + r(p − c)/|p − c|; plane p ← p − (n·(p − q))n; box: the face
    coordinate set exactly; triangle: p from its barycentric weights. Normals go
    back to the world by the inverse transpose (M⁻¹)ᵀ.
    """
    oo, dd = to_object(P, k, o, d)
    p = madd(oo, dd, t)
    kind = P.obj_i[k, O_KIND]
    f = P.obj_f[k]
    if kind == SPHERE:
        center, radius = row3(f, 0), f[3]
        n = unit(sub(p, center))
        p = madd(center, n, radius)
    elif kind == PLANE:
        q, n = row3(f, 0), row3(f, 3)
        p = madd(p, n, -dot(n, sub(p, q)))
    elif kind == BOX:
        axis, at_max = part // 2, part % 2
        lo, hi = row3(f, 0), row3(f, 3)
        side = hi[axis] if at_max else lo[axis]
        sign = 1.0 if at_max else -1.0
        x, y, z = (min(max(p[0], lo[0]), hi[0]), min(max(p[1], lo[1]), hi[1]),
                   min(max(p[2], lo[2]), hi[2]))
        if axis == 0:
            p, n = (side, y, z), (sign, 0.0, 0.0)
        elif axis == 1:
            p, n = (x, side, z), (0.0, sign, 0.0)
        else:
            p, n = (x, y, side), (0.0, 0.0, sign)
    else:
        a, b, c = _triangle(P, part)
        _, wu, wv, ww, det = triangle_hit(a, b, c, oo, dd)
        if det != 0.0:
            p = mul(madd(madd(mul(a, wu), b, wv), c, ww), 1.0 / det)
        n = unit(cross(sub(b, a), sub(c, a)))
    if P.obj_i[k, O_TRANSFORMED] == 0:
        return p, n
    return affine(P.obj_fwd[k], p), unit(linear(P.obj_nrm[k], n))
