"""Edits of a scene, as functions ``scene -> new scene`` for :meth:`ViewerState.edit`.

Each builds new frozen dataclasses and keeps the parts it does not touch (so identity
tells the viewer what to rebuild), and each new part is checked as on loading a file:
a camera with up ∥ n raises CameraError, a bad setting SceneError.
"""

from __future__ import annotations

import dataclasses

from tracer import Scene


def with_camera(scene: Scene, **changes) -> Scene:
    """Camera keys: ``vrp``, ``vpn``, ``up``, ``window`` (wl, wr, wb, wt), ``eye`` (in the VCS)."""
    return dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, **changes))


def with_light(scene: Scene, k: int, **changes) -> Scene:
    """Light keys: ``position``, ``intensity``."""
    lights = list(scene.lights)
    lights[k] = dataclasses.replace(lights[k], **changes)
    return dataclasses.replace(scene, lights=tuple(lights))


def with_material(scene: Scene, name: str, **changes) -> Scene:
    """Material keys: ``color`` (Od), ``ka kd ks``, ``shininess``, ``kr kt``, ``ior``..."""
    if name not in scene.materials:
        raise ValueError(f"no material '{name}'; the scene has {', '.join(sorted(scene.materials)) or 'none'}")
    materials = dict(scene.materials)
    materials[name] = dataclasses.replace(materials[name], **changes)
    return dataclasses.replace(scene, materials=materials)
