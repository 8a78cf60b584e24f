"""The sphere |p − c|² = r² (slide 13), intersected with a stable quadratic."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracer.kernel.roots import crossings_between, stable_quadratic
from tracer.kernel.vec import INF, dot, jit, madd, row3, sub, unit
from tracer.limits import MIN_POSITIVE

KEYS = ("center", "radius")
#: The packed tables the kernel hands this shape besides its row: none.
TABLES = ()
#: hit has no branch a compiler cannot turn into selects: the image kernel's batch loop
#: inlines it and tests several rays at once in vector registers.
VECTOR_HIT = True


@dataclass(frozen=True)
class Sphere:
    kind: ClassVar[str] = "sphere"
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 1.0


def parse(t, warnings: list) -> Sphere:
    return Sphere(center=t.vector("center", Sphere.center),
                  radius=t.number("radius", Sphere.radius, above=0, at_least=MIN_POSITIVE))


def pack(shape: Sphere):
    """Kernel row: centre (0..2), radius (3)."""
    return (*shape.center, shape.radius), {}


def to_table(shape: Sphere) -> dict:
    return {"center": [float(x) for x in shape.center], "radius": float(shape.radius)}


@jit
def roots(center, radius, o, d):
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
    return stable_quadratic(a, b, c, disc)


@jit
def hit(f, o, d, t_max):
    """Nearest root with 0 < t < t_max, as (t, part = 0); (inf, −1) if none."""
    t0, t1 = roots(row3(f, 0), f[3], o, d)
    t = t0 if t0 > 0.0 else t1
    if 0.0 < t < t_max:
        return t, 0
    return INF, -1


@jit
def crossings(f, o, d, t_max):
    """How many of the two roots lie in 0 < t < t_max, and the first of them."""
    t0, t1 = roots(row3(f, 0), f[3], o, d)
    return crossings_between(t0, t1, t_max)


@jit
def surface(f, part, o, d, t):
    """p ← c + r(p − c)/|p − c| (reprojected onto the sphere); N = (p − c)/r."""
    center, radius = row3(f, 0), f[3]
    n = unit(sub(madd(o, d, t), center))
    return madd(center, n, radius), n


@jit
def leaves_for_good(outward):
    """A convex solid: a ray going outwards never meets it again."""
    return outward


#: UV-sphere resolution of the viewer's preview: slices around the axis, stacks pole to pole.
SLICES, STACKS = 48, 24


def preview(shape: Sphere, center, extent: float):
    """UV sphere: p = c + r (sin φ cos θ, cos φ, sin φ sin θ), n = (p − c)/r; CCW from outside."""
    phi = np.linspace(0.0, np.pi, STACKS + 1)                 # from the +y pole down
    theta = np.linspace(0.0, 2.0 * np.pi, SLICES + 1)         # seam duplicated, as a UV grid
    phi, theta = np.meshgrid(phi, theta, indexing="ij")
    n = np.stack([np.sin(phi) * np.cos(theta), np.cos(phi), np.sin(phi) * np.sin(theta)], -1).reshape(-1, 3)
    positions = np.asarray(shape.center, np.float64) + shape.radius * n
    row = SLICES + 1
    i, j = np.meshgrid(np.arange(STACKS), np.arange(SLICES), indexing="ij")
    a, b = (i * row + j).ravel(), (i * row + j + 1).ravel()
    c, dd = a + row, b + row
    # a → b → c is counter-clockwise seen from outside; the degenerate pole triangles are dropped.
    indices = np.concatenate([np.stack([a, b, c], -1)[(i.ravel() > 0)],
                              np.stack([b, dd, c], -1)[(i.ravel() < STACKS - 1)]])
    return positions, n, indices


def bounds(shape: Sphere) -> np.ndarray:
    """The 8 corners of the cube around the sphere."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return np.asarray(shape.center, np.float64) + shape.radius * corners


def contains(shape: Sphere, p) -> bool:
    return float(np.linalg.norm(np.asarray(p) - np.array(shape.center))) < shape.radius


def flat_faces(shape: Sphere) -> list:
    return []
