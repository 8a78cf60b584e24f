"""The axis-aligned box from ``min`` to ``max`` (in object space), met by the slab test."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracer.kernel.roots import crossings_between
from tracer.kernel.vec import INF, inline, jit, madd, row3

KEYS = ("min", "max")
#: The packed tables the kernel hands this shape besides its row: none.
TABLES = ()
#: hit is branch-free to the end (the slab test as selects): the image kernel's batch
#: loop inlines it and tests several rays at once in vector registers.
VECTOR_HIT = True


@dataclass(frozen=True)
class Box:
    kind: ClassVar[str] = "box"
    min: tuple[float, float, float] = (-1.0, -1.0, -1.0)
    max: tuple[float, float, float] = (1.0, 1.0, 1.0)


def parse(t, warnings: list) -> Box:
    lo, hi = t.vector("min", Box.min), t.vector("max", Box.max)
    if not all(a < b for a, b in zip(lo, hi)):
        t.fail(f"must be < max on every axis, got min {list(lo)}, max {list(hi)}", "min")
    return Box(min=lo, max=hi)


def pack(shape: Box):
    """Kernel row: min (0..2), max (3..5)."""
    return (*shape.min, *shape.max), {}


def to_table(shape: Box) -> dict:
    return {"min": [float(x) for x in shape.min], "max": [float(x) for x in shape.max]}


@jit
def _slab(lo, hi, o, d, face, state):
    """One axis of the slab test: its entry and exit t, and whether the ray, parallel
    to this axis's planes (d = 0, where no t is taken: no 0·inf NaN), lies outside them.
    Written as selects, not branches, so a batch of rays can take it in vector registers."""
    t_near, t_far, face_near, face_far, outside = state
    parallel = d == 0.0
    outside = outside | (parallel & ((o < lo) | (o > hi)))
    inv = 0.0 if parallel else 1.0 / d
    t_lo, t_hi = (lo - o) * inv, (hi - o) * inv
    swap = t_lo > t_hi
    t_in, t_out = (t_hi if swap else t_lo), (t_lo if swap else t_hi)
    face_in, face_out = (face + 1 if swap else face), (face if swap else face + 1)
    nearer = (not parallel) & (t_in > t_near)
    farther = (not parallel) & (t_out < t_far)
    return ((t_in if nearer else t_near), (t_out if farther else t_far),
            (face_in if nearer else face_near), (face_out if farther else face_far), outside)


@inline
def slabs(lo, hi, o, d):
    """Slab test (Kay–Kajiya): an axis with d_i = 0 takes no t (so no 0·inf NaN) and
    only rejects a ray outside its slab. Returns (t_near, t_far, face_near, face_far);
    face = 2·axis + (1 at max side). Ties go to the lowest axis, so edges and corners
    are deterministic.
    """
    state = (-INF, INF, -1, -1, False)
    state = _slab(lo[0], hi[0], o[0], d[0], 0, state)
    state = _slab(lo[1], hi[1], o[1], d[1], 2, state)
    state = _slab(lo[2], hi[2], o[2], d[2], 4, state)
    t_near, t_far, face_near, face_far, outside = state
    if outside or t_near > t_far or face_near < 0:
        return INF, INF, -1, -1
    return t_near, t_far, face_near, face_far


@jit
def hit(f, o, d, t_max):
    """The entry face if the box lies ahead, else the exit face (a ray from inside)."""
    t_near, t_far, face_near, face_far = slabs(row3(f, 0), row3(f, 3), o, d)
    t, part = (t_near, face_near) if t_near > 0.0 else (t_far, face_far)
    if 0.0 < t < t_max:
        return t, part
    return INF, -1


@jit
def crossings(f, o, d, t_max):
    t0, t1, _, _ = slabs(row3(f, 0), row3(f, 3), o, d)
    return crossings_between(t0, t1, t_max)


@jit
def occludes(f, o, d, t_max):
    """Does the segment 0 < t < t_max meet the box? A ray outside a slab and not moving
    towards it never enters (found before any division: a shadow ray from above the
    floor to a light above it); otherwise whether it crosses the surface in the segment."""
    if ((o[0] > f[3] and d[0] >= 0.0) or (o[0] < f[0] and d[0] <= 0.0)
            or (o[1] > f[4] and d[1] >= 0.0) or (o[1] < f[1] and d[1] <= 0.0)
            or (o[2] > f[5] and d[2] >= 0.0) or (o[2] < f[2] and d[2] <= 0.0)):
        return False
    return crossings(f, o, d, t_max)[0] > 0


@jit
def surface(f, part, o, d, t):
    """The face coordinate set exactly (the others clamped into the box); N = ±axis."""
    p = madd(o, d, t)
    axis, at_max = part // 2, part % 2
    lo, hi = row3(f, 0), row3(f, 3)
    side = hi[axis] if at_max else lo[axis]
    sign = 1.0 if at_max else -1.0
    x, y, z = (min(max(p[0], lo[0]), hi[0]), min(max(p[1], lo[1]), hi[1]),
               min(max(p[2], lo[2]), hi[2]))
    if axis == 0:
        return (side, y, z), (sign, 0.0, 0.0)
    if axis == 1:
        return (x, side, z), (0.0, sign, 0.0)
    return (x, y, side), (0.0, 0.0, sign)


@jit
def leaves_for_good(outward):
    """A convex solid: a ray going outwards never meets it again."""
    return outward


def preview(shape: Box, center, extent: float):
    """6 faces × 4 corners (24 vertices), so each face has its flat normal; CCW from outside."""
    lo, hi = np.asarray(shape.min, np.float64), np.asarray(shape.max, np.float64)
    positions, normals, indices = [], [], []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3              # (u, v, axis) is a right-handed triple
        for sign in (-1.0, 1.0):
            corners = np.empty((4, 3))
            corners[:, axis] = hi[axis] if sign > 0 else lo[axis]
            uv = [(0, 0), (1, 0), (1, 1), (0, 1)]
            if sign < 0:
                uv = uv[::-1]                               # CCW seen from the −axis side
            for k, (su, sv) in enumerate(uv):
                corners[k, u] = hi[u] if su else lo[u]
                corners[k, v] = hi[v] if sv else lo[v]
            base = len(positions) * 4
            positions.append(corners)
            normal = np.zeros(3)
            normal[axis] = sign
            normals.append(np.tile(normal, (4, 1)))
            indices += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.concatenate(positions), np.concatenate(normals), np.array(indices)


def bounds(shape: Box) -> np.ndarray:
    lo, hi = shape.min, shape.max
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def contains(shape: Box, p) -> bool:
    return bool(np.all(np.asarray(p) > shape.min) and np.all(np.asarray(p) < shape.max))


def flat_faces(shape: Box) -> list:
    faces = []
    for axis, name in enumerate("xyz"):
        for side, value in (("min", shape.min[axis]), ("max", shape.max[axis])):
            faces.append((f"'s face {name} = {side}", np.eye(3)[axis], value, abs(value)))
    return faces
