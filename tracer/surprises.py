"""Warnings for scenes that are legal but surprising: a teacher would want them pointed out."""

from __future__ import annotations

import numpy as np

from tracer.scene import Box, Plane, Scene, SceneObject, Sphere


def surprises(scene: Scene) -> list[str]:
    """Warnings for legal scenes that a teacher would want pointed out."""
    warnings = []
    used = {obj.material for obj in scene.objects}
    for name, m in scene.materials.items():
        total = m.ka + m.kd + m.ks + m.kr + m.kt
        if name in used and total > 1 + 1e-9:
            warnings.append(f"material '{name}': ka + kd + ks + kr + kt = {total:.3g} > 1, so the surface gives back more light than it receives")
    for k, light in enumerate(scene.lights):
        for m, obj in enumerate(scene.objects):
            if scene.material_of(obj).kt == 0 and _inside(obj, np.array(light.position)):
                warnings.append(f"light {k} at {list(light.position)} is inside opaque object {m} ({obj.label(m)}): it lights nothing outside")
    return warnings + _coplanar(scene.objects)


# Relative distance below which two plane equations count as the same plane.
COPLANAR_TOLERANCE = 1e-9


def _coplanar(objects) -> list[str]:
    """Planes with one plane equation n·p = h, or a plane lying on a face of a box
    (untransformed objects): the surfaces coincide, and which one a ray sees is decided
    by object order alone (hard case 12)."""
    surfaces = []   # (object, what, unit n, h, size of the numbers that made h)
    for k, obj in enumerate(objects):
        if obj.transform is not None:
            continue
        shape = obj.shape
        if isinstance(shape, Plane):
            n, q = np.array(shape.normal), np.array(shape.point)
            surfaces.append((k, "", n, float(n @ q), float(np.abs(q).max())))
        elif isinstance(shape, Box):
            for axis, name in enumerate("xyz"):
                for side, value in (("min", shape.min[axis]), ("max", shape.max[axis])):
                    n = np.eye(3)[axis]
                    surfaces.append((k, f"'s face {name} = {side}", n, value, abs(value)))
    warnings = []
    for a, (k, what, n, h, size) in enumerate(surfaces):
        if not isinstance(objects[k].shape, Plane):
            continue
        for m, what2, n2, h2, size2 in surfaces[:a] + surfaces[a + 1:]:
            if m == k or (isinstance(objects[m].shape, Plane) and m < k):
                continue
            for sign in (1.0, -1.0):
                if (np.abs(n - sign * n2).max() <= COPLANAR_TOLERANCE
                        and abs(h - sign * h2) <= COPLANAR_TOLERANCE * max(size, size2)):
                    first, second = sorted((k, m))
                    warnings.append(
                        f"object {k} ({objects[k].label(k)}) lies in the plane of object {m} "
                        f"({objects[m].label(m)}{what2}): where the two overlap a ray meets both at "
                        f"the same t, and the tie goes to the earlier object, {first}, not {second}")
                    break
    return warnings


def _inside(obj: SceneObject, p: np.ndarray) -> bool:
    if obj.transform is not None:
        p = (np.linalg.inv(obj.transform.array) @ np.append(p, 1.0))[:3]
    shape = obj.shape
    if isinstance(shape, Sphere):
        return float(np.linalg.norm(p - np.array(shape.center))) < shape.radius
    if isinstance(shape, Box):
        return bool(np.all(p > shape.min) and np.all(p < shape.max))
    return False
