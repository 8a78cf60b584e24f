"""The triangle (a, b, c), met by the watertight test of Woop, Benthin & Wald."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tracer.kernel.vec import INF, cross, inline, jit, madd, mul, sub, unit
from tracer.table import show

KEYS = ("vertices",)
#: The packed tables the kernel hands this shape besides its row: its rows of the
#: triangle table.
TABLES = ("triangles",)


@dataclass(frozen=True)
class Triangle:
    kind: ClassVar[str] = "triangle"
    vertices: tuple = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def parse(t, warnings: list) -> Triangle:
    vertices = vertex_list(t, "vertices", exactly=3)
    if doubled_areas(np.array(vertices), np.array([[0, 1, 2]]))[0] == 0:
        warnings.append(f"{t.name}: the triangle has zero area, so no ray can hit it")
    return Triangle(vertices=tuple(vertices))


def vertex_list(t, key: str, exactly: int | None = None) -> list:
    """The list of [x, y, z] points under ``key`` (of ``exactly`` points, if given)."""
    value = t.data.get(key)
    if not isinstance(value, list) or (exactly is not None and len(value) != exactly):
        count = f"{exactly} " if exactly else ""
        t.fail(f"must be a list of {count}[x, y, z] points, got {show(value)}", key)
    return [t.vector(key, None, value=v) for v in value]


def doubled_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """|(b − a) × (c − a)| of each face: twice its area."""
    a, b, c = (vertices[faces[:, m]] for m in range(3))
    return np.linalg.norm(np.cross(b - a, c - a), axis=-1)


def pack(shape: Triangle):
    """Kernel row: bounds min (0..2), max (3..5); the triangle itself in the triangle table
    (it is face 0)."""
    corners = np.array(shape.vertices, np.float64).reshape(1, 3, 3)
    return ((*corners.reshape(-1, 3).min(0), *corners.reshape(-1, 3).max(0)),
            {"triangles": corners, "faces": np.zeros(1, np.int64)})


def to_table(shape: Triangle) -> dict:
    return {"vertices": [[float(x) for x in v] for v in shape.vertices]}


@jit
def watertight(a, b, c, o, d):
    """Watertight ray–triangle test (Woop, Benthin & Wald, JCGT 2013).

    The ray is sheared to +z; the three edge functions U, V, W are the same
    numbers for two triangles sharing an edge, so no ray slips between them.
    Returns (t, U, V, W, det): weights of a, b, c are U/det, V/det, W/det.
    """
    kx, ky, kz, sx, sy, sz = shear(d)
    return edge_functions((a[kx] - o[kx], a[ky] - o[ky], a[kz] - o[kz]),
                          (b[kx] - o[kx], b[ky] - o[ky], b[kz] - o[kz]),
                          (c[kx] - o[kx], c[ky] - o[ky], c[kz] - o[kz]), sx, sy, sz)


@inline
def shear(d):
    """The watertight test's per-ray constants (Woop, Benthin & Wald §3): kz the axis
    where |d| is largest, kx, ky the other two (swapped when d_kz < 0, to keep the
    winding), and the shear sx, sy, sz that takes d to +z."""
    kz = 0
    if abs(d[1]) > abs(d[kz]):
        kz = 1
    if abs(d[2]) > abs(d[kz]):
        kz = 2
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    if d[kz] < 0.0:
        kx, ky = ky, kx
    return kx, ky, kz, d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]


@inline
def edge_functions(pa, pb, pc, sx, sy, sz):
    """The test itself, for the corners less the ray's origin, in the sheared axes'
    order (kx, ky, kz): (t, U, V, W, det), t = inf for a miss."""
    ax, ay = pa[0] - sx * pa[2], pa[1] - sy * pa[2]
    bx, by = pb[0] - sx * pb[2], pb[1] - sy * pb[2]
    cx, cy = pc[0] - sx * pc[2], pc[1] - sy * pc[2]
    u = cx * by - cy * bx
    v = ax * cy - ay * cx
    w = bx * ay - by * ax
    det = u + v + w
    t = (u * pa[2] + v * pb[2] + w * pc[2]) * sz / det
    # U, V, W of mixed signs: the ray passes outside; all zero: the triangle is edge-on.
    # Tested without branching (| and & do not short-circuit), the miss chosen by selects:
    # whether a ray meets a leaf's triangle is not a branch the processor can predict (an
    # early return on the miss instead made the knot 1.8% slower).
    miss = (((u < 0.0) | (v < 0.0) | (w < 0.0)) & ((u > 0.0) | (v > 0.0) | (w > 0.0))) | (det == 0.0)
    return ((INF if miss else t), (0.0 if miss else u), (0.0 if miss else v), (0.0 if miss else w),
            (0.0 if miss else det))


@inline
def sheared(tris, index, o, kx, ky, kz, sx, sy, sz):
    """The watertight test of triangle ``index`` of ``tris`` for a ray already sheared
    (:func:`shear`, ``o`` in the sheared axes' order), read straight from the table:
    the numbers of :func:`watertight`. Returns t, or inf for a miss."""
    return edge_functions((tris[index, 0, kx] - o[0], tris[index, 0, ky] - o[1], tris[index, 0, kz] - o[2]),
                          (tris[index, 1, kx] - o[0], tris[index, 1, ky] - o[1], tris[index, 1, kz] - o[2]),
                          (tris[index, 2, kx] - o[0], tris[index, 2, ky] - o[1], tris[index, 2, kz] - o[2]),
                          sx, sy, sz)[0]


@jit
def corners(tris, index):
    tri = tris[index]
    return ((tri[0, 0], tri[0, 1], tri[0, 2]),
            (tri[1, 0], tri[1, 1], tri[1, 2]),
            (tri[2, 0], tri[2, 1], tri[2, 2]))


@jit
def nearest(tris, o, d, t_max):
    """The nearest of ``tris`` with 0 < t < t_max, as (t, its index); (inf, −1) if none."""
    t, part = INF, -1
    for index in range(tris.shape[0]):
        a, b, c = corners(tris, index)
        ti = watertight(a, b, c, o, d)[0]
        if 0.0 < ti < t:
            t, part = ti, index
    if 0.0 < t < t_max:
        return t, part
    return INF, -1


@jit
def count(tris, o, d, t_max):
    """How many of ``tris`` the segment 0 < t < t_max crosses, and the first t."""
    n, first = 0, INF
    for index in range(tris.shape[0]):
        a, b, c = corners(tris, index)
        t = watertight(a, b, c, o, d)[0]
        if 0.0 < t < t_max:
            n += 1
            first = min(first, t)
    return n, first


@jit
def point_and_normal(tris, part, o, d, t):
    """p from the barycentric weights of triangle ``part``; N = unit((b − a) × (c − a))."""
    a, b, c = corners(tris, part)
    _, wu, wv, ww, det = watertight(a, b, c, o, d)
    p = madd(o, d, t)
    if det != 0.0:
        p = mul(madd(madd(mul(a, wu), b, wv), c, ww), 1.0 / det)
    return p, unit(cross(sub(b, a), sub(c, a)))


@jit
def hit(f, tris, o, d, t_max):
    return nearest(tris, o, d, t_max)


@jit
def crossings(f, tris, o, d, t_max):
    return count(tris, o, d, t_max)


@jit
def surface(f, tris, part, o, d, t):
    return point_and_normal(tris, part, o, d, t)


@jit
def leaves_for_good(outward):
    """A lone triangle is met at most once."""
    return True


def triangles_preview(vertices, faces, smooth: bool = False):
    """Flat normals n = (b − a) × (c − a) (three vertices per face), or, with ``smooth``,
    shared vertices with area-weighted averaged normals."""
    vertices = np.asarray(vertices, np.float64).reshape(-1, 3)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)                   # length = twice the area
    if smooth:
        normals = np.zeros_like(vertices)
        for k in range(3):
            np.add.at(normals, faces[:, k], face_normals)
        return vertices, normals, faces
    positions = np.stack([a, b, c], axis=1).reshape(-1, 3)
    return positions, np.repeat(face_normals, 3, axis=0), np.arange(len(positions)).reshape(-1, 3)


def preview(shape: Triangle, center, extent: float):
    return triangles_preview(shape.vertices, [[0, 1, 2]])


def bounds(shape: Triangle) -> np.ndarray:
    return np.array(shape.vertices, np.float64)


def contains(shape: Triangle, p) -> bool:
    return False


def flat_faces(shape: Triangle) -> list:
    return []
