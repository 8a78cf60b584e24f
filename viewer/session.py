"""Sessions: the scene as edited, the selected pixel and the view, as one JSON file.

The scene is stored as the same tables a scene file has (``scene_to_dict``), so
opening a session goes through the loader's checks like any scene file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tracer.loader import parse_scene
from tracer.scene import Box, Mesh, Plane, Scene, Sphere, Triangle

VERSION = 1


def _f(v):
    return [float(x) for x in v]


def scene_to_dict(scene: Scene) -> dict:
    """The scene as scene-file tables (``parse_scene`` reads it back to an equal scene)."""
    cam, r = scene.camera, scene.render
    data = {
        "camera": {"vrp": _f(cam.vrp), "vpn": _f(cam.vpn), "up": _f(cam.up),
                   "window": _f(cam.window), "eye": _f(cam.eye)},
        "image": {"width": scene.image.width, "height": scene.image.height},
        "render": {"max_depth": r.max_depth, "min_contribution": r.min_contribution,
                   "samples_per_pixel": r.samples_per_pixel, "sampler": r.sampler, "seed": r.seed,
                   "background": _f(r.background), "ambient": _f(r.ambient)},
        "light": [{"position": _f(l.position), "intensity": _f(l.intensity)} for l in scene.lights],
        "material": {},
        "object": [],
    }
    if r.gamma is not None:
        data["render"]["gamma"] = r.gamma
    for name, m in scene.materials.items():
        table = {"color": _f(m.color), "specular_color": _f(m.specular_color), "ka": m.ka, "kd": m.kd,
                 "ks": m.ks, "shininess": m.shininess, "kr": m.kr, "kt": m.kt, "ior": m.ior}
        if m.checker is not None:
            table["checker"] = {"color2": _f(m.checker.color2), "size": m.checker.size}
        data["material"][name] = table
    for obj in scene.objects:
        table = {"shape": obj.kind}
        if obj.material in scene.materials:
            table["material"] = obj.material
        if obj.name:
            table["name"] = obj.name
        shape = obj.shape
        if isinstance(shape, Sphere):
            table.update(center=_f(shape.center), radius=shape.radius)
        elif isinstance(shape, Plane):
            table.update(point=_f(shape.point), normal=_f(shape.normal))
        elif isinstance(shape, Box):
            table.update(min=_f(shape.min), max=_f(shape.max))
        elif isinstance(shape, Triangle):
            table.update(vertices=[_f(v) for v in shape.vertices])
        elif isinstance(shape, Mesh):
            table.update(vertices=np.asarray(shape.vertices, float).tolist(),
                         faces=np.asarray(shape.faces, int).tolist())
        if obj.transform is not None:
            table["transform"] = {"matrix": [list(row) for row in obj.transform.matrix]}
        data["object"].append(table)
    return data


def save_session(path: str | Path, scene: Scene, pixel=None, view: dict | None = None,
                 lesson: str | None = None, step: int | None = None) -> Path:
    path = Path(path)
    body = {"raytree_session": VERSION, "scene_file": str(scene.source) if scene.source else None,
            "scene": scene_to_dict(scene), "pixel": list(pixel) if pixel is not None else None,
            "view": view or {}, "lesson": lesson, "step": step}
    path.write_text(json.dumps(body, indent=2))
    return path


def load_session(path: str | Path) -> dict:
    """Read a session: {'scene': Scene, 'pixel': (i, j) | None, 'view': dict, ...}."""
    path = Path(path)
    try:
        body = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not a raytree session: {error}") from None
    if not isinstance(body, dict) or body.get("raytree_session") != VERSION:
        raise ValueError(f"{path}: not a raytree session of version {VERSION}")
    scene = parse_scene(body["scene"], f"{path.name} (session)")
    source = body.get("scene_file")
    if source:
        scene = Scene(**{**scene.__dict__, "source": Path(source)})
    pixel = tuple(body["pixel"]) if body.get("pixel") else None
    return {"scene": scene, "pixel": pixel, "view": body.get("view") or {},
            "lesson": body.get("lesson"), "step": body.get("step")}
