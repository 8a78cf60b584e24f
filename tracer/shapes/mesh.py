"""A triangle mesh: vertices and faces written inline or read from a file (through pyvista).

Its triangles are met by the same watertight test as a lone triangle; a bounding
volume hierarchy (:mod:`tracer.shapes.bvh`) leaves out the ones a ray cannot meet.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from tracer.kernel import slabs
from tracer.kernel.scratch import float_slots, get, put, stack_slots
from tracer.kernel.slabs import BOX_SLACK
from tracer.kernel.vec import INF, inline, jit, madd, mul
from tracer.limits import DOCS, MAX_MAGNITUDE, MAX_MESH_BYTES, e, file_problem
from tracer.shapes import bvh
from tracer.shapes.triangle import corners, doubled_areas, point_and_normal, shear, sheared, triangles_preview, watertight
from tracer.table import SceneError, show

KEYS = ("file", "vertices", "faces", "smooth")
#: The packed tables the kernel hands this shape besides its row: its rows of the
#: triangle table, its hierarchy's nodes (bounds, and skip / first / count), and its
#: rows of the vertex-normal table (read only when it is smooth).
TABLES = ("triangles", "bvh", "normals")


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles sharing vertices: ``vertices`` (V, 3) float, ``faces`` (F, 3) int."""

    kind: ClassVar[str] = "mesh"
    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    file: str | None = None
    smooth: bool = False     # shade with normals interpolated from the vertices


def parse(t, warnings: list) -> Mesh:
    if t.has("file") == t.has("vertices"):
        t.fail("needs either file = \"...\" or inline vertices and faces (one of the two)")
    if t.has("file"):
        vertices, faces = _read_file(t)
        name = t.data["file"]
    else:
        if not t.has("faces"):
            t.fail("gives vertices but no faces = [[0, 1, 2], ...]")
        vertices = t.points("vertices")
        faces = t.data["faces"]
        if not isinstance(faces, list) or not all(isinstance(f, list) and len(f) == 3 for f in faces) \
                or not {type(x) for f in faces for x in f} <= {int}:
            t.fail(f"must be a list of [a, b, c] vertex indices, got {show(faces)}", "faces")
        _check_indices(t, [x for f in faces for x in f], len(vertices))   # before int64 could overflow
        faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
        name = None
    _check_indices(t, faces.ravel().tolist(), len(vertices))
    degenerate = doubled_areas(vertices, faces) == 0 if faces.size else np.zeros(0, bool)
    if degenerate.any():
        warnings.append(f"{t.name}: dropped {int(degenerate.sum())} zero-area face(s), which no ray can hit")
        faces = faces[~degenerate]
    if not faces.size:
        t.fail("has no triangle of non-zero area")
    smooth = t.data.get("smooth", False)
    if not isinstance(smooth, bool):
        t.fail(f"must be true or false, got {show(smooth)}", "smooth")
    return Mesh(vertices=vertices, faces=faces, file=name, smooth=smooth)


def _check_indices(t, indices: list, count: int) -> None:
    if not count:
        t.fail("has no vertices", "vertices")
    if indices and (min(indices) < 0 or max(indices) >= count):
        t.fail(f"index out of range: faces must index 0..{count - 1}, got {min(indices)}..{max(indices)}", "faces")


def _read_file(t):
    """The vertices and triangles of the mesh file ``file`` names: any format pyvista reads
    (PLY, OBJ, STL, VTK/VTP, glTF, ...), its surface triangulated."""
    value = t.string("file", None)
    path = Path(value) if Path(value).is_absolute() else t.base / value
    problem = file_problem(path, MAX_MESH_BYTES)
    if problem == "no such file":
        looked = str(path) if len(str(path)) <= 80 else str(path)[:77] + "..."
        t.fail(f"{show(value)} not found (looked for {looked}; paths are relative to the scene file)", "file")
    if problem:
        t.fail(f"{show(value)} {problem}", "file")
    points, faces = read_surface(path, lambda why: t.fail(f"{show(value)} {why}", "file"))
    if points.size and not (np.isfinite(points).all() and np.abs(points).max() <= MAX_MAGNITUDE):
        t.fail(f"{show(value)} has a vertex that is not finite or not within ±{e(MAX_MAGNITUDE)} ({DOCS})", "file")
    return points, faces


def read_surface(path: Path, fail) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3), faces (F, 3)) of the mesh file at ``path``; ``fail(why)`` refuses it."""
    import pyvista  # noqa: PLC0415 -- heavy (VTK): only where a mesh file is read
    from vtkmodules.vtkCommonCore import vtkObject  # noqa: PLC0415

    vtkObject.GlobalWarningDisplayOff()         # a bad file is our one-line refusal, not VTK's log
    try:
        data = pyvista.read(path)
        if isinstance(data, pyvista.MultiBlock):        # glTF and other scene formats: every part
            data = data.combine()
        if data is None or data.n_cells == 0:
            fail("holds no triangles: it is empty, or not a mesh pyvista can read")
        surface = data.extract_surface(algorithm="dataset_surface").triangulate()
    except SceneError:
        raise
    except Exception as error:  # noqa: BLE001 -- any reader failure is an unreadable file
        fail(f"is unreadable as a mesh: {error}")
    faces = surface.faces.reshape(-1, 4)[:, 1:]
    if not len(faces):
        fail("holds no triangles: it is empty, or not a mesh pyvista can read")
    return np.asarray(surface.points, dtype=np.float64).reshape(-1, 3), np.asarray(faces, dtype=np.int64)


@functools.lru_cache(maxsize=8)
def pack(shape: Mesh):
    """Kernel row: bounds min (0..2), max (3..5), smooth (6); the triangles in leaf order
    in the triangle table, with the face each one is; the hierarchy's nodes; and, when
    smooth, each triangle's three vertex normals.

    Kept for the last few meshes (a mesh is the same object while its scene is edited):
    the hierarchy is built once per mesh, not each time an edit restarts the image. The
    tables are only read."""
    triangles = np.asarray(shape.vertices, np.float64)[np.asarray(shape.faces)].reshape(-1, 3, 3)
    bounds, ints, order = bvh.build(triangles)
    row = (*triangles.reshape(-1, 3).min(0), *triangles.reshape(-1, 3).max(0), float(shape.smooth))
    tables = {"triangles": triangles[order], "faces": order, "bvh": (bounds, ints)}
    if shape.smooth:
        tables["normals"] = vertex_normals(shape)[np.asarray(shape.faces)][order]
    return row, tables


def vertex_normals(shape: Mesh) -> np.ndarray:
    """Each vertex's normal: the sum of its faces' (b − a) × (c − a), area-weighted, unit."""
    vertices, faces = np.asarray(shape.vertices, np.float64), np.asarray(shape.faces)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0.0, length, 1.0)


def to_table(shape: Mesh) -> dict:
    table = {"vertices": np.asarray(shape.vertices, float).tolist(),
             "faces": np.asarray(shape.faces, int).tolist()}
    return {**table, "smooth": True} if shape.smooth else table


#: Slots of a walk's stack (a compile-time constant, as the frame's room must be).
STACK = bvh.STACK


@inline
def ray_boxes(d):
    """A ray's constants for the box test, computed once per ray: 1/d per axis (±inf
    where d is 0, see tracer.kernel.slabs.enters), and on each axis the first column of
    the children's near planes and of their far planes in a node's row (lo near where
    d ≥ 0, see tracer.shapes.bvh)."""
    inv = (1.0 / d[0] if d[0] != 0.0 else math.copysign(INF, d[0]),
           1.0 / d[1] if d[1] != 0.0 else math.copysign(INF, d[1]),
           1.0 / d[2] if d[2] != 0.0 else math.copysign(INF, d[2]))
    lo, hi = (0, bvh.WIDTH, 2 * bvh.WIDTH), (3 * bvh.WIDTH, 4 * bvh.WIDTH, 5 * bvh.WIDTH)
    near = (lo[0] if inv[0] >= 0.0 else hi[0], lo[1] if inv[1] >= 0.0 else hi[1], lo[2] if inv[2] >= 0.0 else hi[2])
    far = (hi[0] if inv[0] >= 0.0 else lo[0], hi[1] if inv[1] >= 0.0 else lo[1], hi[2] if inv[2] >= 0.0 else lo[2])
    return inv, near, far


@inline
def open_node(nodes_f, nodes_i, node, o, inv, near, far, t_max, items, entries, top):
    """Put the children of ``node`` that the segment 0 ≤ t ≤ t_max enters on the stack
    (``items``, and ``entries``: where the ray enters each); returns the new top."""
    entry = slabs.entries(nodes_f[node], o, inv, near, far, t_max)
    for k in range(bvh.WIDTH):
        if entry[k] < INF:
            put(items, top, nodes_i[node, k])
            put(entries, top, entry[k])
            top += 1
    return top


@inline
def nearest_on_top(items, entries, bottom, top):
    """Sort the stack's slots bottom..top − 1 by entry, the nearest on top (insertion
    sort: they are at most WIDTH, most often one to three)."""
    for i in range(bottom + 1, top):
        item, entry = get(items, i), get(entries, i)
        j = i
        while j > bottom and get(entries, j - 1) < entry:
            put(items, j, get(items, j - 1))
            put(entries, j, get(entries, j - 1))
            j -= 1
        put(items, j, item)
        put(entries, j, entry)


@inline
def nearer(ti, index, t, part):
    """Does triangle ``index``, met at ti, beat the best so far (t, part)? The smaller t
    wins, and at a tie (two triangles met at the very same t, as at a shared edge) the
    smaller index: so the hit does not depend on the order the walk meets them."""
    return 0.0 < ti and (ti < t or (ti == t and index < part))


@inline
def hit(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """The nearest triangle with 0 < t < t_max, as (t, its index); (inf, −1) if none."""
    return nearest(tris, nodes_f, nodes_i, o, d, t_max)


@inline
def crossings(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """How many triangles the segment 0 < t < t_max crosses, and the first t."""
    return crossed(tris, nodes_f, nodes_i, o, d, t_max)


@inline
def occludes(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """Does any triangle lie on the segment 0 < t < t_max?"""
    return occluded(tris, nodes_f, nodes_i, o, d, t_max)


# The walks take only the tables they read: a compiled call passes each array as its
# 7–11 fields, and the mesh's row and normal table made a third of a walk's arguments
# (~8 ns a call of the ~23 it costs; walking inline instead doubles the compile time).

@jit
def nearest(tris, nodes_f, nodes_i, o, d, t_max):
    """The nearest triangle with 0 < t < t_max, as (t, its index); (inf, −1) if none.

    Nearest child first, the others kept on a stack with where the ray enters them:
    once a hit is found, every box that begins beyond it is left out (a box entered at
    e, tested against t_max, is still entered against t < t_max exactly when
    e ≤ t·BOX_SLACK).
    """
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    t, part = t_max, -1
    items, entries = stack_slots(STACK), float_slots(STACK)
    top = open_node(nodes_f, nodes_i, 0, o, inv, near, far, t, items, entries, 0)
    nearest_on_top(items, entries, 0, top)
    while top > 0:
        top -= 1
        if get(entries, top) > t * BOX_SLACK:           # begins beyond the nearest hit so far
            continue
        item = get(items, top)
        ref, count = item >> 32, item & bvh.COUNT_BITS
        if count == 0:
            bottom = top
            top = open_node(nodes_f, nodes_i, ref, o, inv, near, far, t, items, entries, top)
            nearest_on_top(items, entries, bottom, top)
            continue
        for index in range(ref, ref + count):           # a leaf: its triangles
            ti = sheared(tris, index, ok, kx, ky, kz, sx, sy, sz)
            if nearer(ti, index, t, part):
                t, part = ti, index
    if part < 0:
        return INF, -1
    return t, part


@jit
def crossed(tris, nodes_f, nodes_i, o, d, t_max):
    """How many triangles the segment 0 < t < t_max crosses, and the first t. Every box
    the segment enters is opened, in any order."""
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    count, first_t = 0, INF
    items, entries = stack_slots(STACK), float_slots(STACK)
    top = open_node(nodes_f, nodes_i, 0, o, inv, near, far, t_max, items, entries, 0)
    while top > 0:
        top -= 1
        item = get(items, top)
        ref, n = item >> 32, item & bvh.COUNT_BITS
        if n == 0:
            top = open_node(nodes_f, nodes_i, ref, o, inv, near, far, t_max, items, entries, top)
            continue
        for index in range(ref, ref + n):
            ti = sheared(tris, index, ok, kx, ky, kz, sx, sy, sz)
            if 0.0 < ti < t_max:
                count += 1
                first_t = min(first_t, ti)
    return count, first_t


@jit
def occluded(tris, nodes_f, nodes_i, o, d, t_max):
    """Does any triangle lie on the segment 0 < t < t_max? Stops at the first one found
    (a shadow ray past an opaque mesh needs no more)."""
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    items, entries = stack_slots(STACK), float_slots(STACK)
    top = open_node(nodes_f, nodes_i, 0, o, inv, near, far, t_max, items, entries, 0)
    while top > 0:
        top -= 1
        item = get(items, top)
        ref, count = item >> 32, item & bvh.COUNT_BITS
        if count == 0:
            top = open_node(nodes_f, nodes_i, ref, o, inv, near, far, t_max, items, entries, top)
            continue
        for index in range(ref, ref + count):
            if 0.0 < sheared(tris, index, ok, kx, ky, kz, sx, sy, sz) < t_max:
                return True
    return False


@jit
def surface(f, tris, nodes_f, nodes_i, normals, part, o, d, t):
    """The point from the hit triangle's barycentric weights, and its flat normal: the
    geometric one, which offsets and spawns every secondary ray."""
    return point_and_normal(tris, part, o, d, t)


@jit
def shading_normal(f, tris, nodes_f, nodes_i, normals, part, o, d, t):
    """For a smooth mesh, the normal that shades the hit: the vertex normals of triangle
    ``part`` weighted by the hit's barycentric coordinates (Phong's interpolation), in
    object space, not unit; and whether there is one (a flat mesh shades with its flat
    normal)."""
    if f[6] == 0.0:
        return (0.0, 0.0, 0.0), False
    a, b, c = corners(tris, part)
    _, wu, wv, ww, det = watertight(a, b, c, o, d)
    if det == 0.0:
        return (0.0, 0.0, 0.0), False
    na, nb, nc = corners(normals, part)
    return madd(madd(mul(na, wu), nb, wv), nc, ww), True


@jit
def leaves_for_good(outward):
    """A mesh need not be convex: a ray leaving it may meet it again."""
    return False


def preview(shape: Mesh, center, extent: float):
    """The mesh's own triangles, with flat normals or, if smooth, the vertex normals."""
    return triangles_preview(shape.vertices, shape.faces, shape.smooth)


def bounds(shape: Mesh) -> np.ndarray:
    """The vertices the faces use (a mask, not a sort: the viewer asks on every edit)."""
    vertices = np.asarray(shape.vertices, np.float64)
    used = np.zeros(len(vertices), bool)
    used[np.asarray(shape.faces).ravel()] = True
    return vertices[used]


def contains(shape: Mesh, p) -> bool:
    return False


def flat_faces(shape: Mesh) -> list:
    return []
