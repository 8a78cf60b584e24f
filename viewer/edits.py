"""Edits of a scene, as functions ``scene -> new scene`` for :meth:`ViewerState.edit`.

An edit is a change to the scene's *tables*, the ones its file has
(:func:`tracer.writer.scene_to_dict`), read back by the scene-file loader
(:func:`tracer.parse_scene`). So a value a file may not hold (a NaN, wl ≥ wr, up ∥ n,
ior ≤ 0, an image too large to trace) is refused in a panel too, with the loader's own
message, and every way in (a file, a session, a panel, a lesson step) passes one set of
checks::

    edit: [camera]: window must have wl < wr and wb < wt, got [1.0, -1.0, -0.75, 0.75]

The new scene keeps the parts the edit did not touch (the same objects): identity tells
the viewer what to rebuild. An edit of the camera, the image, the render settings, a
light or a material leaves the objects out of the tables it reads back (they were checked
when they came in): a 96k-triangle mesh is not written out and read again for a slider.
Its ``warnings`` are the loader's for the edited scene.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tracer import Scene, parse_scene
from tracer.writer import scene_to_dict

#: What a refusal names as its file: ``edit: [camera]: ...``.
WHERE = "edit"
IMAGE_KEYS = ("width", "height")


def checked(scene: Scene, where: str = WHERE) -> Scene:
    """``scene`` as the loader reads it back from its tables: raises SceneError (a
    ValueError) with the loader's message where a scene file would be refused."""
    return parse_scene(scene_to_dict(scene), where)


def with_camera(scene: Scene, **changes) -> Scene:
    """Camera keys: ``vrp``, ``vpn`` or ``angles`` (φ, θ in degrees, slide 3), ``up``,
    ``window`` (wl, wr, wb, wt), ``eye`` (in the VCS)."""
    tables = scene_to_dict(scene, objects=False)
    if "angles" in changes:
        del tables["camera"]["vpn"]              # n from the angles instead
    tables["camera"].update(_plain(changes))
    loaded = parse_scene(tables, WHERE, scene.objects)
    return dataclasses.replace(scene, camera=loaded.camera, warnings=loaded.warnings)


def with_settings(scene: Scene, **changes) -> Scene:
    """Image keys ``width``, ``height`` and render keys (``max_depth``, ``min_contribution``,
    ``samples_per_pixel``, ``sampler``, ``seed``, ``background``, ``ambient``, ``gamma``)."""
    image = {k: v for k, v in changes.items() if k in IMAGE_KEYS}
    render = {k: v for k, v in changes.items() if k not in IMAGE_KEYS}
    tables = scene_to_dict(scene, objects=False)
    tables["image"].update(_plain(image))
    tables["render"].update(_plain(render))
    loaded = parse_scene(tables, WHERE, scene.objects)
    return dataclasses.replace(scene, image=loaded.image if image else scene.image,
                               render=loaded.render if render else scene.render, warnings=loaded.warnings)


def with_light(scene: Scene, k: int, **changes) -> Scene:
    """Light keys: ``position``, ``intensity``."""
    if not 0 <= k < len(scene.lights):
        raise ValueError(f"no light {k}; the scene has lights 0..{len(scene.lights) - 1}")
    tables = scene_to_dict(scene, objects=False)
    tables["light"][k].update(_plain(changes))
    loaded = parse_scene(tables, WHERE, scene.objects)
    return dataclasses.replace(scene, lights=loaded.lights, warnings=loaded.warnings)


def with_material(scene: Scene, name: str, **changes) -> Scene:
    """Material keys: ``color`` (Od), ``ka kd ks``, ``shininess``, ``kr kt``, ``ior``..."""
    if name not in scene.materials:
        raise ValueError(f"no material '{name}'; the scene has {', '.join(sorted(scene.materials)) or 'none'}")
    tables = scene_to_dict(scene, objects=False)
    tables["material"][name].update(_plain(changes))
    loaded = parse_scene(tables, WHERE, scene.objects)
    materials = dict(scene.materials)
    materials[name] = loaded.materials[name]
    return dataclasses.replace(scene, materials=materials, warnings=loaded.warnings)


def _plain(value):
    """What a TOML file would hold: lists for tuples and arrays, Python numbers for numpy's."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(x) for x in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
