"""Sessions: the scene as edited, the selected pixel and the view, as one JSON file.

The scene is stored as the same tables a scene file has (:func:`tracer.writer.scene_to_dict`), so
opening a session goes through the loader's checks like any scene file.
"""

from __future__ import annotations

import json
from pathlib import Path

from tracer.loader import parse_scene
from tracer.scene import Scene
from tracer.writer import scene_to_dict

VERSION = 1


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
