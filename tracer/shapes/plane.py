"""The plane n·(p − q) = 0 (slide 13): infinite, met at most once by any ray."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracer.kernel.vec import INF, dot, jit, madd, row3, sub
from tracer.limits import unit

KEYS = ("point", "normal")
#: The packed tables the kernel hands this shape besides its row: none.
TABLES = ()


@dataclass(frozen=True)
class Plane:
    kind: ClassVar[str] = "plane"
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal: tuple[float, float, float] = (0.0, 1.0, 0.0)   # unit once loaded


def parse(t, warnings: list) -> Plane:
    normal = t.direction("normal", Plane.normal)
    return Plane(point=t.vector("point", Plane.point), normal=tuple(unit(normal).tolist()))


def pack(shape: Plane):
    """Kernel row: point q (0..2), unit normal n (3..5)."""
    return (*shape.point, *shape.normal), {}


def to_table(shape: Plane) -> dict:
    return {"point": [float(x) for x in shape.point], "normal": [float(x) for x in shape.normal]}


@jit
def root(point, normal, o, d):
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
def hit(f, o, d, t_max):
    t = root(row3(f, 0), row3(f, 3), o, d)
    if 0.0 < t < t_max:
        return t, 0
    return INF, -1


@jit
def crossings(f, o, d, t_max):
    t = root(row3(f, 0), row3(f, 3), o, d)
    if 0.0 < t < t_max:
        return 1, t
    return 0, INF


@jit
def surface(f, part, o, d, t):
    """p ← p − (n·(p − q))n (reprojected onto the plane); N = n."""
    q, n = row3(f, 0), row3(f, 3)
    p = madd(o, d, t)
    return madd(p, n, -dot(n, sub(p, q))), n


@jit
def leaves_for_good(outward):
    """A plane is met at most once: a ray leaving it never meets it again."""
    return True


def preview(shape: Plane, center, extent: float):
    """Square of side 2·extent on the plane, centred at the projection
    c − ((c − q)·n) n of ``center``; CCW seen from the side n points to."""
    n = np.asarray(shape.normal, np.float64)
    n = n / np.linalg.norm(n)
    c = np.asarray(center, np.float64)
    foot = c - np.dot(c - np.asarray(shape.point, np.float64), n) * n
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = np.cross(n, helper)
    s /= np.linalg.norm(s)                                  # s, t, n right-handed
    t = np.cross(n, s)
    corners = foot + extent * np.array([-s - t, s - t, s + t, -s + t])
    return corners, np.tile(n, (4, 1)), np.array([[0, 1, 2], [0, 2, 3]])


def bounds(shape: Plane):
    """None: a plane is infinite."""
    return None


def contains(shape: Plane, p) -> bool:
    return False


def flat_faces(shape: Plane) -> list:
    """(what, unit n, h with n·p = h, size of the numbers that made h)."""
    n, q = np.array(shape.normal), np.array(shape.point)
    return [("", n, float(n @ q), float(np.abs(q).max()))]
