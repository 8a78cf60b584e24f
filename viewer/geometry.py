"""Triangle meshes of the scene's objects for the 3D pane: numpy only, no GL.

The tracer intersects rays with exact shapes; the preview needs triangles. Each
object is tessellated in *object space* and carried to world space by its
transform (slide 14), with normals by the inverse transpose::

    p_world = M · [p_object, 1]
    n_world = (M₃ₓ₃⁻¹)ᵀ · n_object,   renormalised

so a scaled sphere (an ellipsoid) keeps normals perpendicular to its surface.
A mirroring transform (det M < 0) flips every triangle's winding back, so
front faces stay counter-clockwise seen from outside.

Each shape module tessellates its own shape (``preview``, in object space); this
module carries the triangles to the world. Planes are infinite in the tracer; the
preview draws a square of side ``2 · extent`` centred where ``center`` projects onto
the plane.
"""

from __future__ import annotations

import numpy as np

from tracer import shapes
from tracer.scene import Scene, SceneObject

MeshArrays = tuple[np.ndarray, np.ndarray, np.ndarray]  # positions, normals, indices


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(length > 0.0, length, 1.0)


def _pack(positions, normals, indices) -> MeshArrays:
    return (np.ascontiguousarray(positions, dtype=np.float32),
            np.ascontiguousarray(_unit(np.asarray(normals, np.float64)), dtype=np.float32),
            np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3))


def transform_mesh(mesh: MeshArrays, matrix) -> MeshArrays:
    """p' = M p (affine), n' = (M⁻¹)ᵀ n renormalised; winding reversed if det M < 0."""
    positions, normals, indices = mesh
    m = np.asarray(matrix, np.float64)
    linear = m[:3, :3]
    p = positions.astype(np.float64) @ linear.T + m[:3, 3]
    n = normals.astype(np.float64) @ np.linalg.inv(linear)   # row-vector form of (M⁻¹)ᵀ n
    if np.linalg.det(linear) < 0.0:
        indices = indices[:, [0, 2, 1]]
    return _pack(p, n, indices)


def object_mesh(obj: SceneObject, extent: float, center) -> MeshArrays:
    """World-space (positions (N,3) f4, normals (N,3) f4 unit, indices (M,3) u4) of ``obj``.

    Each shape module tessellates itself in object space (its ``preview``); ``extent``
    and ``center`` only matter for infinite shapes (a plane is drawn as a square of side
    2·extent around the foot of ``center``); a smooth mesh gets its vertex normals.
    """
    shape = obj.shape
    matrix = obj.transform.array if obj.transform is not None else None
    if matrix is not None:                             # the centre, as the shape sees it
        center = np.linalg.solve(matrix, np.append(np.asarray(center, np.float64), 1.0))[:3]
    module = shapes.of(shape)
    mesh = module.preview(shape, center, extent)
    mesh = _pack(*mesh)
    return transform_mesh(mesh, matrix) if matrix is not None else mesh


def scene_extent(scene: Scene, lights: bool = True) -> tuple[np.ndarray, float]:
    """(center (3,), radius) of a sphere around the finite objects, the lights, the
    VRP, the eye and the view window: what the observer camera has to see.

    Planes are left out (they are infinite); the radius is at least 1e-3.
    ``lights=False`` leaves the lights out (they can sit far above a small scene).
    """
    camera = scene.camera
    parts = [np.asarray(camera.vrp, np.float64)[None], camera.eye_world[None], camera.window_corners_world()]
    if lights:
        parts += [np.asarray(light.position, np.float64)[None] for light in scene.lights]
    parts += [p for p in (o.world_bounds() for o in scene.objects) if p is not None]
    points = np.concatenate(parts)
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = 0.5 * (lo + hi)
    return center, max(float(np.linalg.norm(hi - lo)) * 0.5, 1e-3)
