"""Scene → the flat float64/int64 arrays that the compiled kernel reads.

Only what the scene uses is packed: no triangle array without triangles, no
transform work for objects without a transform (``O_TRANSFORMED`` = 0). Each
shape lays out its own row (its module's ``pack``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tracer import layout as L
from tracer import shapes
from tracer.scene import Scene


class Packed(NamedTuple):
    """A scene as arrays (see :mod:`tracer.layout` for the columns)."""

    obj_i: np.ndarray    # (objects, OBJ_INT_FIELDS) int64
    obj_f: np.ndarray    # (objects, OBJ_FLOAT_FIELDS) float64
    obj_inv: np.ndarray  # (objects, 3, 4) world → object
    obj_fwd: np.ndarray  # (objects, 3, 4) object → world
    obj_nrm: np.ndarray  # (objects, 3, 3) normals object → world: (M⁻¹)ᵀ
    tris: np.ndarray     # (triangles, 3, 3) object-space vertices
    tri_face: np.ndarray # (triangles,) which face of its object each triangle is
    tri_normals: np.ndarray  # (triangles, 3, 3) vertex normals of smooth meshes (zeros elsewhere), or (0, 3, 3)
    bvh_f: np.ndarray    # (nodes, 6·WIDTH) float32 children's boxes of the meshes' hierarchies (tracer.shapes.bvh)
    bvh_i: np.ndarray    # (nodes, WIDTH) int64 children: ref << 32 | triangle count
    mat: np.ndarray      # (objects, MAT_FIELDS): each object's material, checker included
    lights: np.ndarray   # (lights, LIGHT_FIELDS)
    bound: np.ndarray    # (objects, 4) a world-space sphere around each object: centre, radius (inf: unbounded)
    fp: np.ndarray       # (FLOAT_FIELDS,)
    ip: np.ndarray       # (INT_FIELDS,)


def pack(scene: Scene, offset_scale: float | None = None, precision: str = "float64") -> Packed:
    """Flatten ``scene``; ``offset_scale`` = 0 switches the self-intersection offset off
    (only for tests that show acne appears without it); by default it is the one of the
    ``precision`` (:data:`tracer.layout.PRECISIONS`). With ``"float32"`` every float table
    is float32, for the float32 kernel (:mod:`tracer.float32`)."""
    if precision not in L.PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(L.PRECISIONS)}, got {precision!r}")
    if offset_scale is None:
        offset_scale = L.OFFSET_SCALE if precision == "float64" else L.OFFSET_SCALE_SINGLE
    n = len(scene.objects)
    obj_i = np.zeros((n, L.OBJ_INT_FIELDS), np.int64)
    obj_f = np.zeros((n, L.OBJ_FLOAT_FIELDS))
    obj_inv = np.zeros((n, 3, 4))
    obj_fwd = np.zeros((n, 3, 4))
    obj_nrm = np.zeros((n, 3, 3))
    bound = np.zeros((n, 4))
    mat = np.zeros((n, L.MAT_FIELDS))
    tables = {"triangles": [], "faces": [], "normals": [], "bvh_f": [], "bvh_i": []}
    tri_count = node_count = 0
    for obj, thing in enumerate(scene.objects):
        obj_i[obj, L.O_KIND] = shapes.code(thing.kind)
        mat[obj] = _material_row(scene.material_of(thing))
        forward = thing.transform.array if thing.transform is not None else np.eye(4)
        obj_i[obj, L.O_TRANSFORMED] = thing.transform is not None
        inverse = np.linalg.inv(forward)
        obj_fwd[obj], obj_inv[obj] = forward[:3], inverse[:3]
        obj_nrm[obj] = inverse[:3, :3].T
        row, extra = shapes.of(thing.shape).pack(thing.shape)
        obj_f[obj, :len(row)] = row
        bound[obj] = _bounding_sphere(thing, forward)
        if "triangles" in extra:
            obj_i[obj, L.O_TRI_START], obj_i[obj, L.O_TRI_COUNT] = tri_count, len(extra["triangles"])
            tables["triangles"].append(extra["triangles"])
            tables["faces"].append(extra["faces"])
            tables["normals"].append(extra.get("normals"))
            tri_count += len(extra["triangles"])
        if "bvh" in extra:
            bounds, ints = extra["bvh"]
            obj_i[obj, L.O_BVH_START], obj_i[obj, L.O_BVH_COUNT] = node_count, len(bounds)
            tables["bvh_f"].append(bounds)
            tables["bvh_i"].append(ints)
            node_count += len(bounds)
    from tracer.shapes import bvh  # noqa: PLC0415 -- numba comes with the shapes' kernel code, not with import tracer

    lights = np.array([[*l.position, *l.intensity] for l in scene.lights], dtype=np.float64).reshape(-1, L.LIGHT_FIELDS)
    packed = Packed(
        obj_i=obj_i, obj_f=obj_f, obj_inv=obj_inv, obj_fwd=obj_fwd, obj_nrm=obj_nrm,
        tris=_joined(tables["triangles"], (0, 3, 3), np.float64),
        tri_face=_joined(tables["faces"], (0,), np.int32),      # Python reads it (face_of), not the kernel
        tri_normals=_normals(tables["triangles"], tables["normals"]),
        bvh_f=_joined(tables["bvh_f"], (0, 6 * bvh.WIDTH), np.float32),
        bvh_i=_joined(tables["bvh_i"], (0, bvh.WIDTH), np.int64),
        mat=mat, lights=lights, bound=bound,
        fp=_float_settings(scene, offset_scale), ip=_int_settings(scene),
    )
    if precision == "float32":
        packed = Packed(*(np.ascontiguousarray(a, np.float32) if a.dtype == np.float64 else a for a in packed))
    return packed


def precision_of(packed: Packed) -> str:
    """The precision ``packed`` was made for (its float tables' type)."""
    return "float32" if packed.fp.dtype == np.float32 else "float64"


def face_of(packed: Packed, obj: int, part: int) -> int | None:
    """Which face of object ``obj`` the hit ``part`` is, for objects made of triangles."""
    if packed.obj_i[obj, L.O_TRI_COUNT] == 0:
        return None
    return int(packed.tri_face[packed.obj_i[obj, L.O_TRI_START] + part])


def _normals(triangles: list, normals: list) -> np.ndarray:
    """The vertex-normal table, row for row beside the triangle table, only if a smooth
    mesh needs it (a scene without one packs no such table)."""
    if all(n is None for n in normals):
        return np.zeros((0, 3, 3))
    return _joined([np.zeros_like(t) if n is None else n for t, n in zip(triangles, normals)], (0, 3, 3), np.float64)


def _joined(parts: list, empty_shape: tuple, dtype) -> np.ndarray:
    return np.ascontiguousarray(np.concatenate(parts), dtype=dtype) if parts else np.zeros(empty_shape, dtype)


def _bounding_sphere(thing, forward: np.ndarray) -> tuple[float, float, float, float]:
    """A sphere in world space that holds the object: its own for a sphere, else the one
    about the middle of its bounds' box through the farthest corner; radius inf for a
    plane. Grown by 1e-6 of its numbers' size, so that rounded to float32 it still holds
    the object."""
    shape = thing.shape
    if thing.kind == "sphere":
        center = thing.to_world([shape.center])[0]
        radius = shape.radius * np.linalg.norm(forward[:3, :3], 2)
    else:
        points = thing.world_bounds()
        if points is None:
            return (0.0, 0.0, 0.0, math.inf)
        center = (points.min(axis=0) + points.max(axis=0)) / 2
        radius = float(np.sqrt(((points - center) ** 2).sum(axis=1).max()))
    radius += 1e-6 * (float(np.abs(center).max()) + radius)
    return (*center.tolist(), radius)


def _material_row(m) -> np.ndarray:
    row = np.zeros(L.MAT_FIELDS)
    row[L.M_COLOR:L.M_COLOR + 3] = m.color
    row[L.M_SPECULAR:L.M_SPECULAR + 3] = m.specular_color
    row[[L.M_KA, L.M_KD, L.M_KS, L.M_SHININESS, L.M_KR, L.M_KT, L.M_IOR]] = (
        m.ka, m.kd, m.ks, m.shininess, m.kr, m.kt, m.ior)
    if m.checker is not None:
        row[L.M_CHECKER] = 1.0
        row[L.M_COLOR2:L.M_COLOR2 + 3] = m.checker.color2
        row[L.M_CHECKER_SIZE] = m.checker.size
    return row


def _float_settings(scene: Scene, offset_scale: float) -> np.ndarray:
    cam, r = scene.camera, scene.render
    fp = np.zeros(L.FLOAT_FIELDS)
    fp[L.FP_WL:L.FP_WT + 1] = cam.window
    fp[L.FP_EYE_VCS:L.FP_EYE_VCS + 3] = cam.eye
    fp[L.FP_EYE_WORLD:L.FP_EYE_WORLD + 3] = cam.eye_world
    fp[L.FP_U:L.FP_U + 3], fp[L.FP_V:L.FP_V + 3], fp[L.FP_N:L.FP_N + 3] = cam.u, cam.v, cam.n
    fp[L.FP_DU], fp[L.FP_DV] = cam.pixel_step(scene.image.width, scene.image.height)
    fp[L.FP_MIN_CONTRIBUTION] = r.min_contribution
    fp[L.FP_BACKGROUND:L.FP_BACKGROUND + 3] = r.background
    fp[L.FP_AMBIENT:L.FP_AMBIENT + 3] = r.ambient
    fp[L.FP_OFFSET] = offset_scale
    return fp


def _int_settings(scene: Scene) -> np.ndarray:
    r = scene.render
    ip = np.zeros(L.INT_FIELDS, np.int64)
    ip[L.IP_WIDTH], ip[L.IP_HEIGHT] = scene.image.width, scene.image.height
    ip[L.IP_MAX_DEPTH] = r.max_depth
    ip[L.IP_SAMPLES] = r.samples_per_pixel
    ip[L.IP_GRID_K] = math.isqrt(r.samples_per_pixel)
    ip[L.IP_JITTER] = r.sampler == "jitter"
    ip[L.IP_SEED] = r.seed
    return ip
