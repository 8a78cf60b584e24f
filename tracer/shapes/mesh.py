"""A triangle mesh: vertices and faces written inline or read from a file (through pyvista).

Its triangles are met by the same watertight test as a lone triangle, after a test
against the mesh's bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from tracer.kernel.vec import INF, jit, row3
from tracer.shapes.box import slabs
from tracer.shapes.triangle import count, doubled_areas, nearest, point_and_normal, triangles_preview, vertex_list
from tracer.limits import DOCS, MAX_MAGNITUDE, MAX_MESH_BYTES, e, file_problem
from tracer.table import show

KEYS = ("file", "vertices", "faces")
#: Whether the kernel hands this shape its rows of the triangle table.
TRIANGLES = True


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles sharing vertices: ``vertices`` (V, 3) float, ``faces`` (F, 3) int."""

    kind: ClassVar[str] = "mesh"
    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    file: str | None = None


def parse(t, warnings: list) -> Mesh:
    if t.has("file") == t.has("vertices"):
        t.fail("needs either file = \"...\" or inline vertices and faces (one of the two)")
    if t.has("file"):
        vertices, faces = _read_file(t)
        name = t.data["file"]
    else:
        if not t.has("faces"):
            t.fail("gives vertices but no faces = [[0, 1, 2], ...]")
        vertices = np.array(vertex_list(t, "vertices"), dtype=np.float64).reshape(-1, 3)
        faces = t.data["faces"]
        if not isinstance(faces, list) or not all(
            isinstance(f, list) and len(f) == 3 and all(isinstance(x, int) and not isinstance(x, bool) for x in f)
            for f in faces
        ):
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
    return Mesh(vertices=vertices, faces=faces, file=name)


def _check_indices(t, indices: list, count: int) -> None:
    if not count:
        t.fail("has no vertices", "vertices")
    if indices and (min(indices) < 0 or max(indices) >= count):
        t.fail(f"index out of range: faces must index 0..{count - 1}, got {min(indices)}..{max(indices)}", "faces")


def _read_file(t):
    value = t.string("file", None)
    path = Path(value) if Path(value).is_absolute() else t.base / value
    problem = file_problem(path, MAX_MESH_BYTES)
    if problem == "no such file":
        looked = str(path) if len(str(path)) <= 80 else str(path)[:77] + "..."
        t.fail(f"{show(value)} not found (looked for {looked}; paths are relative to the scene file)", "file")
    if problem:
        t.fail(f"{show(value)} {problem}", "file")
    try:
        import pyvista  # noqa: PLC0415 -- heavy (VTK): only where a mesh file is read
    except ImportError:
        t.fail(f"'{value}': reading mesh files needs pyvista (pip install 'raytree[meshes]')", "file")
    try:
        mesh = pyvista.read(path).extract_surface().triangulate()
    except Exception as error:  # noqa: BLE001 -- any reader failure is an unreadable file
        t.fail(f"'{value}' is unreadable as a mesh: {error}", "file")
    faces = mesh.faces.reshape(-1, 4)[:, 1:]
    points = np.asarray(mesh.points, dtype=np.float64).reshape(-1, 3)
    if points.size and not (np.isfinite(points).all() and np.abs(points).max() <= MAX_MAGNITUDE):
        t.fail(f"{show(value)} has a vertex that is not finite or not within ±{e(MAX_MAGNITUDE)} ({DOCS})", "file")
    return points, np.asarray(faces, dtype=np.int64)


def pack(shape: Mesh):
    """Kernel row: bounds min (0..2), max (3..5); the triangles in the triangle table."""
    corners = np.asarray(shape.vertices)[np.asarray(shape.faces)].reshape(-1, 3, 3)
    return (*corners.reshape(-1, 3).min(0), *corners.reshape(-1, 3).max(0)), corners


def to_table(shape: Mesh) -> dict:
    return {"vertices": np.asarray(shape.vertices, float).tolist(),
            "faces": np.asarray(shape.faces, int).tolist()}


@jit
def in_bounds(f, o, d, t_max):
    """Does the segment 0 ≤ t ≤ t_max meet the mesh's bounding box?"""
    t_near, t_far, _, _ = slabs(row3(f, 0), row3(f, 3), o, d)
    return t_near <= t_max and t_far >= 0.0


@jit
def hit(f, tris, o, d, t_max):
    if not in_bounds(f, o, d, t_max):
        return INF, -1
    return nearest(tris, o, d, t_max)


@jit
def crossings(f, tris, o, d, t_max):
    if not in_bounds(f, o, d, t_max):
        return 0, INF
    return count(tris, o, d, t_max)


@jit
def surface(f, tris, part, o, d, t):
    return point_and_normal(tris, part, o, d, t)


@jit
def leaves_for_good(outward):
    """A mesh need not be convex: a ray leaving it may meet it again."""
    return False


def preview(shape: Mesh, center, extent: float, smooth: bool = False):
    return triangles_preview(shape.vertices, shape.faces, smooth)


def bounds(shape: Mesh) -> np.ndarray:
    return np.asarray(shape.vertices, np.float64)[np.unique(np.asarray(shape.faces))]


def contains(shape: Mesh, p) -> bool:
    return False


def flat_faces(shape: Mesh) -> list:
    return []
