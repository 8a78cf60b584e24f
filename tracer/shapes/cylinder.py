"""The capped cylinder: a solid around the axis from ``base`` to ``top``, of radius r.

Its surface is the side |q − axis| = r between the two end discs, closed by the discs
at base and top, whose normals point away from the cylinder along the axis. With a
the unit axis, h = |top − base| and, for a point q, s = (q − base)·a its height and
q⊥ = (q − base) − s·a its offset from the axis, the solid is |q⊥| ≤ r, 0 ≤ s ≤ h.
A ray meets it on the interval where it is inside both the infinite cylinder and the
slab 0 ≤ s ≤ h, as a box is met by its slabs; the side's quadratic is the sphere's
stable form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracer.kernel.roots import crossings_between, stable_quadratic
from tracer.kernel.vec import INF, dot, jit, madd, mul, row3, sub, unit
from tracer.limits import MIN_POSITIVE
from tracer.limits import unit as unit_vector

KEYS = ("base", "top", "radius")
#: The packed tables the kernel hands this shape besides its row: none.
TABLES = ()
#: Parts of the surface, as ``hit`` names them for ``surface``.
SIDE, BASE_CAP, TOP_CAP = 0, 1, 2


@dataclass(frozen=True)
class Cylinder:
    kind: ClassVar[str] = "cylinder"
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    top: tuple[float, float, float] = (0.0, 1.0, 0.0)
    radius: float = 1.0


def parse(t, warnings: list) -> Cylinder:
    base, top = t.vector("base", Cylinder.base), t.vector("top", Cylinder.top)
    if base == top:
        t.fail(f"must differ from top: a cylinder needs an axis, got base = top = {list(base)}", "base")
    return Cylinder(base=base, top=top, radius=t.number("radius", Cylinder.radius, above=0, at_least=MIN_POSITIVE))


def pack(shape: Cylinder):
    """Kernel row: base (0..2), unit axis a (3..5), height h (6), radius r (7)."""
    axis = np.subtract(shape.top, shape.base)
    height = float(np.linalg.norm(axis / np.abs(axis).max()) * np.abs(axis).max())   # no overflow
    return (*shape.base, *(axis / height), height, shape.radius), {}


def to_table(shape: Cylinder) -> dict:
    return {"base": [float(x) for x in shape.base], "top": [float(x) for x in shape.top],
            "radius": float(shape.radius)}


@jit
def _across(v, a):
    """v − (v·a)a: the part of v perpendicular to the unit axis a."""
    return madd(v, a, -dot(v, a))


@jit
def side_roots(q, d, a, radius):
    """Roots of |q⊥ + t·d⊥|² = r² for the infinite cylinder, stable as the sphere's.

    With A = d⊥·d⊥, B' = q⊥·d⊥, C = q⊥·q⊥ − r² and l = q⊥ − (B'/A)d⊥, the
    discriminant is A(r² − |l|²). A ray parallel to the axis (A = 0) is inside the
    infinite cylinder for all t or for none. Misses give (inf, inf).
    """
    qp, dp = _across(q, a), _across(d, a)
    c = dot(qp, qp) - radius * radius
    big_a = dot(dp, dp)
    if big_a == 0.0:
        return (-INF, INF) if c <= 0.0 else (INF, INF)
    b = dot(qp, dp)
    l = madd(qp, dp, -b / big_a)
    disc = big_a * (radius * radius - dot(l, l))
    if disc < 0.0:
        return INF, INF
    return stable_quadratic(big_a, b, c, disc)


@jit
def interval(f, o, d):
    """(t_near, t_far, part_near, part_far) where the ray is inside the solid; (inf, inf, −1, −1) if never."""
    base, a, height, radius = row3(f, 0), row3(f, 3), f[6], f[7]
    q = sub(o, base)
    t_near, t_far = side_roots(q, d, a, radius)
    if t_near == INF:
        return INF, INF, -1, -1
    part_near, part_far = SIDE, SIDE
    s, ds = dot(q, a), dot(d, a)
    if ds == 0.0:                                   # parallel to the caps: between them or never
        if s < 0.0 or s > height:
            return INF, INF, -1, -1
    else:
        inv = 1.0 / ds
        t_base, t_top = (0.0 - s) * inv, (height - s) * inv
        cap_near, cap_far = BASE_CAP, TOP_CAP
        if t_base > t_top:
            t_base, t_top = t_top, t_base
            cap_near, cap_far = TOP_CAP, BASE_CAP
        if t_base > t_near:
            t_near, part_near = t_base, cap_near
        if t_top < t_far:
            t_far, part_far = t_top, cap_far
    if t_near > t_far:
        return INF, INF, -1, -1
    return t_near, t_far, part_near, part_far


@jit
def hit(f, o, d, t_max):
    """The entry point if the cylinder lies ahead, else the exit point (a ray from inside)."""
    t_near, t_far, part_near, part_far = interval(f, o, d)
    t, part = (t_near, part_near) if t_near > 0.0 else (t_far, part_far)
    if 0.0 < t < t_max:
        return t, part
    return INF, -1


@jit
def crossings(f, o, d, t_max):
    t0, t1, _, _ = interval(f, o, d)
    return crossings_between(t0, t1, t_max)


@jit
def surface(f, part, o, d, t):
    """The hit point reprojected onto the part it lies on, and the outward normal there:
    side p ← foot + r·N with N = unit(q⊥); base cap N = −a; top cap N = +a."""
    base, a, height, radius = row3(f, 0), row3(f, 3), f[6], f[7]
    p = madd(o, d, t)
    s = dot(sub(p, base), a)
    if part == SIDE:
        foot = madd(base, a, min(max(s, 0.0), height))
        n = unit(sub(p, foot))
        return madd(foot, n, radius), n
    if part == BASE_CAP:
        return madd(p, a, -s), mul(a, -1.0)
    return madd(p, a, height - s), a


@jit
def leaves_for_good(outward):
    """A convex solid: a ray going outwards never meets it again."""
    return outward


#: Segments around the axis in the viewer's preview.
SLICES = 48


def _frame(shape: Cylinder):
    """Unit axis a and two unit vectors s, t across it (s, t, a right-handed), and h."""
    axis = np.subtract(shape.top, shape.base).astype(np.float64)
    height = float(np.linalg.norm(axis / np.abs(axis).max()) * np.abs(axis).max())   # as pack: no overflow
    a = unit_vector(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = np.cross(a, helper)
    s /= np.linalg.norm(s)
    return a, s, np.cross(a, s), height


def preview(shape: Cylinder, center, extent: float):
    """The side as SLICES quads with radial normals, and each cap as a fan with the axis normal."""
    a, s, t, height = _frame(shape)
    angle = np.linspace(0.0, 2.0 * np.pi, SLICES + 1)
    radial = np.cos(angle)[:, None] * s + np.sin(angle)[:, None] * t          # (SLICES + 1, 3)
    base = np.asarray(shape.base, np.float64)
    ring0, ring1 = base + shape.radius * radial, base + height * a + shape.radius * radial
    k = np.arange(SLICES)
    row = SLICES + 1
    side = np.concatenate([np.stack([k, k + 1, row + k + 1], -1), np.stack([k, row + k + 1, row + k], -1)])
    positions, normals, indices = [ring0, ring1], [radial, radial], [side]
    for centre, ring, normal, flip in ((base, ring0, -a, True), (base + height * a, ring1, a, False)):
        first = sum(len(p) for p in positions)
        positions.append(np.vstack([centre, ring]))
        normals.append(np.tile(normal, (row + 1, 1)))
        fan = np.stack([np.zeros(SLICES, int), k + 1, k + 2], -1) + first
        indices.append(fan[:, [0, 2, 1]] if flip else fan)      # CCW seen from outside
    return np.concatenate(positions), np.concatenate(normals), np.concatenate(indices)


def bounds(shape: Cylinder) -> np.ndarray:
    """The two end discs' bounding squares."""
    a, s, t, height = _frame(shape)
    base = np.asarray(shape.base, np.float64)
    square = shape.radius * np.array([s + t, s - t, -s + t, -s - t])
    return np.concatenate([base + square, base + height * a + square])


def contains(shape: Cylinder, p) -> bool:
    a, _, _, height = _frame(shape)
    q = np.asarray(p, np.float64) - np.asarray(shape.base, np.float64)
    along = float(q @ a)
    return 0.0 < along < height and float(np.linalg.norm(q - along * a)) < shape.radius


def flat_faces(shape: Cylinder) -> list:
    a, _, _, height = _frame(shape)
    base = np.asarray(shape.base, np.float64)
    return [("'s base cap", a, float(a @ base), float(np.abs(base).max())),
            ("'s top cap", a, float(a @ base) + height, float(np.abs(base + height * a).max()))]
