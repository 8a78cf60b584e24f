"""Warnings for scenes that are legal but surprising: a teacher would want them pointed out."""

from __future__ import annotations

import numpy as np

from tracer import shapes
from tracer.scene import Scene, SceneObject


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
    return warnings + _bright_colours(scene) + _coplanar(scene.objects)


#: A light this bright in some channel was most likely written on a 0–255 scale.
LIGHT_LIKELY_BYTES = 10.0


def _bright_colours(scene: Scene) -> list[str]:
    """Colours are linear values in 0..1: a component above 1 (say 217, written as a byte)
    clamps the picture to flat white."""
    colours = [("[render] background", scene.render.background), ("[render] ambient", scene.render.ambient)]
    for name, m in scene.materials.items():
        colours += [(f"material '{name}': color", m.color), (f"material '{name}': specular_color", m.specular_color)]
        if m.checker is not None:
            colours.append((f"material '{name}': checker color2", m.checker.color2))
    warnings = [f"{where} = {list(c)} has a component above 1: colours are linear values from 0 to 1 "
                f"(for a byte value b write b/255)" for where, c in colours if max(c) > 1]
    warnings += [f"light {k}: intensity = {list(light.intensity)} looks like a 0-255 value: intensities are "
                 "linear, 1 is a full-strength light" for k, light in enumerate(scene.lights)
                 if max(light.intensity) > LIGHT_LIKELY_BYTES]
    return warnings


# Relative distance below which two plane equations count as the same plane.
COPLANAR_TOLERANCE = 1e-9


def _coplanar(objects) -> list[str]:
    """An infinite plane and another flat face with one plane equation n·p = h (untransformed
    objects): the surfaces coincide, and which one a ray sees is decided by object order
    alone (hard case 12)."""
    surfaces = []   # (object, what, unit n, h, size of the numbers that made h)
    for k, obj in enumerate(objects):
        if obj.transform is None:
            surfaces += [(k, *face) for face in shapes.of(obj.shape).flat_faces(obj.shape)]
    infinite = [shapes.of(obj.shape).bounds(obj.shape) is None for obj in objects]
    warnings = []
    for a, (k, what, n, h, size) in enumerate(surfaces):
        if not infinite[k]:
            continue
        for m, what2, n2, h2, size2 in surfaces[:a] + surfaces[a + 1:]:
            if m == k or (infinite[m] and m < k):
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
    return shapes.of(obj.shape).contains(obj.shape, p)
