"""Triangle meshes of the scene's objects for the 3D pane: numpy only, no GL.

The tracer intersects rays with exact shapes; the preview needs triangles. Each
object is tessellated in *object space* and carried to world space by its
transform (slide 14), with normals by the inverse transpose::

    p_world = M · [p_object, 1]
    n_world = (M₃ₓ₃⁻¹)ᵀ · n_object,   renormalised

so a scaled sphere (an ellipsoid) keeps normals perpendicular to its surface.
A mirroring transform (det M < 0) flips every triangle's winding back, so
front faces stay counter-clockwise seen from outside.

Planes are infinite in the tracer; the preview draws a square of side
``2 · extent`` centred where ``center`` projects onto the plane.
"""

from __future__ import annotations

import numpy as np

from tracer.scene import Box, Mesh, Plane, Scene, SceneObject, Sphere, Triangle

#: UV-sphere resolution: slices around the axis, stacks from pole to pole.
SPHERE_SLICES, SPHERE_STACKS = 48, 24

MeshArrays = tuple[np.ndarray, np.ndarray, np.ndarray]  # positions, normals, indices


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(length > 0.0, length, 1.0)


def _pack(positions, normals, indices) -> MeshArrays:
    return (np.ascontiguousarray(positions, dtype=np.float32),
            np.ascontiguousarray(_unit(np.asarray(normals, np.float64)), dtype=np.float32),
            np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3))


def sphere_mesh(center, radius: float, slices: int = SPHERE_SLICES, stacks: int = SPHERE_STACKS) -> MeshArrays:
    """UV sphere: p = c + r (sin φ cos θ, cos φ, sin φ sin θ), n = (p − c)/r; CCW from outside."""
    phi = np.linspace(0.0, np.pi, stacks + 1)                 # from the +y pole down
    theta = np.linspace(0.0, 2.0 * np.pi, slices + 1)         # seam duplicated, as a UV grid
    phi, theta = np.meshgrid(phi, theta, indexing="ij")
    n = np.stack([np.sin(phi) * np.cos(theta), np.cos(phi), np.sin(phi) * np.sin(theta)], -1).reshape(-1, 3)
    positions = np.asarray(center, np.float64) + radius * n
    row = slices + 1
    i, j = np.meshgrid(np.arange(stacks), np.arange(slices), indexing="ij")
    a, b = (i * row + j).ravel(), (i * row + j + 1).ravel()
    c, d = a + row, b + row
    # a → b → c is counter-clockwise seen from outside; the degenerate pole triangles are dropped.
    indices = np.concatenate([np.stack([a, b, c], -1)[(i.ravel() > 0)],
                              np.stack([b, d, c], -1)[(i.ravel() < stacks - 1)]])
    return _pack(positions, n, indices)


def box_mesh(lo, hi) -> MeshArrays:
    """Axis-aligned box: 6 faces × 4 corners (24 vertices) so each face has its flat normal."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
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
    return _pack(np.concatenate(positions), np.concatenate(normals), indices)


def triangles_mesh(vertices, faces, smooth: bool = False) -> MeshArrays:
    """Triangles with flat normals n = (b − a) × (c − a) (three vertices per face), or,
    with ``smooth``, shared vertices with area-weighted averaged normals."""
    vertices = np.asarray(vertices, np.float64).reshape(-1, 3)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)                   # length = twice the area
    if smooth:
        normals = np.zeros_like(vertices)
        for k in range(3):
            np.add.at(normals, faces[:, k], face_normals)
        return _pack(vertices, normals, faces)
    positions = np.stack([a, b, c], axis=1).reshape(-1, 3)
    normals = np.repeat(face_normals, 3, axis=0)
    return _pack(positions, normals, np.arange(len(positions)).reshape(-1, 3))


def plane_quad(point, normal, center, extent: float) -> MeshArrays:
    """Square of side 2·extent on the plane (p − point)·n = 0, centred at the projection
    c − ((c − point)·n) n of ``center``; CCW seen from the side n points to."""
    n = _unit(np.asarray(normal, np.float64))
    c = np.asarray(center, np.float64)
    foot = c - np.dot(c - np.asarray(point, np.float64), n) * n
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = _unit(np.cross(n, helper))                          # s, t, n right-handed
    t = np.cross(n, s)
    corners = foot + extent * np.array([-s - t, s - t, s + t, -s + t])
    return _pack(corners, np.tile(n, (4, 1)), [[0, 1, 2], [0, 2, 3]])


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


def object_mesh(obj: SceneObject, extent: float, center, smooth: bool = False) -> MeshArrays:
    """World-space (positions (N,3) f4, normals (N,3) f4 unit, indices (M,3) u4) of ``obj``.

    ``extent`` and ``center`` only matter for planes (see :func:`plane_quad`);
    ``smooth`` only for meshes (averaged instead of flat normals).
    """
    shape = obj.shape
    matrix = obj.transform.array if obj.transform is not None else None
    if isinstance(shape, Plane):
        point, normal = np.asarray(shape.point, np.float64), np.asarray(shape.normal, np.float64)
        if matrix is not None:                             # the plane itself goes to world space
            point = matrix[:3, :3] @ point + matrix[:3, 3]
            normal = np.linalg.inv(matrix[:3, :3]).T @ normal
        return plane_quad(point, normal, center, extent)
    if isinstance(shape, Sphere):
        mesh = sphere_mesh(shape.center, shape.radius)
    elif isinstance(shape, Box):
        mesh = box_mesh(shape.min, shape.max)
    elif isinstance(shape, Triangle):
        mesh = triangles_mesh(shape.vertices, [[0, 1, 2]])
    elif isinstance(shape, Mesh):
        mesh = triangles_mesh(shape.vertices, shape.faces, smooth=smooth)
    else:
        raise TypeError(f"no mesh for shape {type(shape).__name__}")
    return transform_mesh(mesh, matrix) if matrix is not None else mesh


def _finite_points(obj: SceneObject) -> np.ndarray:
    """Points whose bounding box bounds the (finite) object in world space."""
    shape = obj.shape
    if isinstance(shape, Sphere):                          # the 8 corners of its object-space cube
        c, r = np.asarray(shape.center, np.float64), shape.radius
        points = c + r * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        if obj.transform is not None:
            m = obj.transform.array
            points = points @ m[:3, :3].T + m[:3, 3]
        return points
    return object_mesh(obj, 1.0, (0.0, 0.0, 0.0))[0].astype(np.float64)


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
    parts += [_finite_points(obj) for obj in scene.objects if not isinstance(obj.shape, Plane)]
    points = np.concatenate(parts)
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = 0.5 * (lo + hi)
    return center, max(float(np.linalg.norm(hi - lo)) * 0.5, 1e-3)
