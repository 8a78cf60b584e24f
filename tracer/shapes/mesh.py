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

from tracer.kernel.scratch import STACK, get, put, stack_slots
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


#: Slack on a box's far side: the slab test's rounding must never cut off a triangle
#: the ray meets at its edge (pbrt-v4 §6.8: 1 + 2γ₃).
BOX_SLACK = 1.0 + 6.7e-16


#: Stands in for 1/0 on an axis the ray does not move along: 0·(1/0) would be NaN, while
#: 0·HUGE is 0 and anything else ·HUGE is beyond any box, so the slab test needs no branch.
HUGE = 1e300


@inline
def ray_boxes(d):
    """A ray's constants for the box test: 1/d per axis (±HUGE where d is 0), and the
    columns of a box's near and far planes on each axis (min near where d ≥ 0)."""
    inv = (1.0 / d[0] if d[0] != 0.0 else math.copysign(HUGE, d[0]),
           1.0 / d[1] if d[1] != 0.0 else math.copysign(HUGE, d[1]),
           1.0 / d[2] if d[2] != 0.0 else math.copysign(HUGE, d[2]))
    near = (0 if inv[0] >= 0.0 else 3, 1 if inv[1] >= 0.0 else 4, 2 if inv[2] >= 0.0 else 5)
    far = (3 - near[0] if near[0] == 0 else 0, 5 - near[1] if near[1] == 1 else 1, 7 - near[2] if near[2] == 2 else 2)
    return inv, near, far


@inline
def box_entry(nodes_f, node, o, inv, near, far, t_max):
    """Where the segment 0 ≤ t ≤ t_max enters the box of ``node`` (min 0..2, max 3..5),
    or inf if it misses it: the slab test without branches, the far side widened by
    BOX_SLACK so that rounding never loses a triangle on the box's edge."""
    t0 = max(max((nodes_f[node, near[0]] - o[0]) * inv[0], (nodes_f[node, near[1]] - o[1]) * inv[1]),
             max((nodes_f[node, near[2]] - o[2]) * inv[2], 0.0))
    t1 = min(min((nodes_f[node, far[0]] - o[0]) * inv[0], (nodes_f[node, far[1]] - o[1]) * inv[1]),
             min((nodes_f[node, far[2]] - o[2]) * inv[2], t_max)) * BOX_SLACK
    return t0 if t0 <= t1 else INF


@inline
def nearer(ti, index, t, part):
    """Does triangle ``index``, met at ti, beat the best so far (t, part)? The smaller t
    wins, and at a tie (two triangles met at the very same t, as at a shared edge) the
    smaller index: so the hit does not depend on the order the walk meets them."""
    return 0.0 < ti and (ti < t or (ti == t and index < part))


@jit
def hit(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """The nearest triangle with 0 < t < t_max, as (t, its index); (inf, −1) if none.

    Near child first, the far one kept on a stack: once a hit is found, every box
    that begins beyond it is left out.
    """
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    t, part = t_max, -1
    stack = stack_slots(STACK)
    top = 0
    node = 0 if box_entry(nodes_f, 0, o, inv, near, far, t) < INF else -1
    while node >= 0:
        count = nodes_i[node, bvh.N_COUNT]
        if count > 0:                                   # a leaf: its triangles
            first = nodes_i[node, bvh.N_FIRST]
            for index in range(first, first + count):
                ti = sheared(tris, index, ok, kx, ky, kz, sx, sy, sz)
                if nearer(ti, index, t, part):
                    t, part = ti, index
            node = -1
        else:                                           # children: node + 1 and its skip
            left = node + 1
            right = nodes_i[left, bvh.N_SKIP]
            t_left = box_entry(nodes_f, left, o, inv, near, far, t)
            t_right = box_entry(nodes_f, right, o, inv, near, far, t)
            if t_right < t_left:
                left, right, t_left, t_right = right, left, t_right, t_left
            node = left if t_left < INF else -1
            if t_right < INF:
                put(stack, top, right)
                top += 1
        while node < 0 and top > 0:                     # the next far child still ahead
            top -= 1
            candidate = get(stack, top)
            if box_entry(nodes_f, candidate, o, inv, near, far, t) < INF:
                node = candidate
    if part < 0:
        return INF, -1
    return t, part


@jit
def crossings(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """How many triangles the segment 0 < t < t_max crosses, and the first t."""
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    count, first_t = 0, INF
    node = 0
    while node < nodes_i.shape[0]:
        if box_entry(nodes_f, node, o, inv, near, far, t_max) == INF:
            node = nodes_i[node, bvh.N_SKIP]
            continue
        first = nodes_i[node, bvh.N_FIRST]
        for index in range(first, first + nodes_i[node, bvh.N_COUNT]):
            ti = sheared(tris, index, ok, kx, ky, kz, sx, sy, sz)
            if 0.0 < ti < t_max:
                count += 1
                first_t = min(first_t, ti)
        node += 1
    return count, first_t


@jit
def occludes(f, tris, nodes_f, nodes_i, normals, o, d, t_max):
    """Does any triangle lie on the segment 0 < t < t_max? Stops at the first one found
    (a shadow ray past an opaque mesh needs no more)."""
    inv, near, far = ray_boxes(d)
    kx, ky, kz, sx, sy, sz = shear(d)
    ok = (o[kx], o[ky], o[kz])
    node = 0
    while node < nodes_i.shape[0]:
        if box_entry(nodes_f, node, o, inv, near, far, t_max) == INF:
            node = nodes_i[node, bvh.N_SKIP]
            continue
        first = nodes_i[node, bvh.N_FIRST]
        for index in range(first, first + nodes_i[node, bvh.N_COUNT]):
            if 0.0 < sheared(tris, index, ok, kx, ky, kz, sx, sy, sz) < t_max:
                return True
        node += 1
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
    return np.asarray(shape.vertices, np.float64)[np.unique(np.asarray(shape.faces))]


def contains(shape: Mesh, p) -> bool:
    return False


def flat_faces(shape: Mesh) -> list:
    return []
