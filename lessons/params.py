"""Scene parameters by path, as a lesson names them: ``camera.angles``, ``light.0.position``,
``material.glass.ior``, ``object.glass ball.center``, ``render.max_depth``.

A lesson changes the scene as data. Its ``set`` tables are merged into the scene file's own
tables (the dict ``tomllib`` parses), and :func:`tracer.parse_scene` checks and builds the
result, so every key, default and refusal is the scene format's (docs/scene-format.md).
Lights are named by their number, materials by their name, objects by their name or number.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np

import tracer
from tracer.table import SceneError, did_you_mean, show

TABLES = ("camera", "image", "render", "light", "material", "object")
LISTS = ("light", "object")                  # arrays of tables, by number (objects also by name)


class LessonError(SceneError):
    """A lesson file that cannot be played; the message names file, step, key and choices."""


def nest(path: str, value, where: str) -> dict:
    """``"material.glass.ior", 1.3`` → ``{"material": {"glass": {"ior": 1.3}}}``."""
    parts = path.split(".")
    if len(parts) < 2 or not all(parts):
        raise LessonError(f"{where}: '{path}' is not a parameter path like camera.eye, "
                          f"light.0.position or material.glass.ior; tables: {', '.join(TABLES)}")
    for part in reversed(parts):
        value = {part: value}
    return value


def merge(raw: dict, changes: dict, where: str) -> dict:
    """A copy of the scene tables ``raw`` with ``changes`` (a lesson's ``set``) merged in."""
    raw = copy.deepcopy(raw)
    for table, change in changes.items():
        if table not in TABLES:
            raise LessonError(f"{where}: unknown table '{table}'{did_you_mean(table, TABLES)}; "
                              f"valid tables: {', '.join(TABLES)}")
        if not isinstance(change, dict):
            raise LessonError(f"{where}: {table} must be a table of keys, got {show(change)}")
        if table in LISTS:
            _merge_list(raw.setdefault(table, []), change, table, f"{where}: {table}")
        elif table == "material":
            materials = raw.setdefault("material", {})
            for name, keys in change.items():
                if not isinstance(keys, dict):
                    raise LessonError(f"{where}: material.{name} must be a table of keys, got {show(keys)}")
                _merge_table(materials.setdefault(name, {}), keys)
        else:
            target = raw.setdefault(table, {})
            if table == "camera":           # the view-plane normal is given one way only (slide 3)
                for one, other in (("angles", "vpn"), ("vpn", "angles")):
                    if one in change:
                        target.pop(other, None)
            _merge_table(target, change)
    return raw


def _merge_list(items: list, change: dict, table: str, where: str) -> None:
    for key, keys in change.items():
        if not isinstance(keys, dict):
            raise LessonError(f"{where}.{key} must be a table of keys, got {show(keys)}")
        k = index_of(items, key, table, where, new_ok="shape" in keys or table == "light")
        if k == len(items):
            items.append({"name": key} if table == "object" and not key.isdigit() else {})
        if "shape" in keys and keys["shape"] != items[k].get("shape"):
            items[k] = {n: v for n, v in items[k].items() if n in ("name", "material")}   # a new shape: its own keys
        _merge_table(items[k], keys)


def index_of(items: list, key: str, table: str, where: str, new_ok: bool = False) -> int:
    """The number of light / object ``key`` (a number, or an object's name) in the tables."""
    names = [str(item.get("name")) for item in items if isinstance(item, dict) and item.get("name")]
    if key.isdigit():
        k = int(key)
        if k < len(items) or (new_ok and k == len(items)):
            return k
    else:
        for k, item in enumerate(items):
            if isinstance(item, dict) and item.get("name") == key:
                return k
        if new_ok and table == "object":
            return len(items)
    have = f"{table}s 0..{len(items) - 1}" if items else f"no {table}s"
    named = f" (named {', '.join(names)})" if names else ""
    adds = f"; {table}.{len(items)} adds one" if table == "light" else "; a new object needs shape = ..."
    raise LessonError(f"{where}: no {table} '{key}'{did_you_mean(key, names)}: the scene has {have}{named}{adds}")


def _merge_table(target: dict, change: dict) -> None:
    for key, value in change.items():
        old = target.get(key)
        if isinstance(value, dict) and isinstance(old, dict) and not _replaces(key, value, old):
            _merge_table(old, value)
        else:
            target[key] = copy.deepcopy(value)


def _replaces(key: str, new: dict, old: dict) -> bool:
    """A transform given as a matrix (or replacing one) is taken whole, never key by key."""
    return key == "transform" and ("matrix" in new or "matrix" in old)


# ---- building the scene -------------------------------------------------------------------

PARTS = (("camera", "camera"), ("image", "image"), ("render", "render"),
         ("light", "lights"), ("material", "materials"), ("object", "objects"))


def build(raw: dict, source: Path | None, where: str, previous=None) -> tracer.Scene:
    """Check and build the scene of ``raw`` (``source``: its file, for mesh paths).

    ``previous`` is a ``(raw, scene)`` built before: the parts whose tables did not change
    are taken from it as they are, so the viewer rebuilds only what changed (an animated
    camera rebuilds no mesh). A refusal names ``where``, not the scene file.
    """
    try:
        scene = tracer.parse_scene(copy.deepcopy(raw), source if source is not None else where)
    except SceneError as error:
        message = str(error)
        for prefix in (f"{source}: ", f"{where}: "):
            if message.startswith(prefix):
                message = message[len(prefix):]
        raise LessonError(f"{where}: {message}") from None
    if previous is not None:
        old_raw, old = previous
        same = {field: getattr(old, field) for table, field in PARTS if raw.get(table) == old_raw.get(table)}
        if same:
            scene = dataclasses.replace(scene, **same)
    return scene


# ---- reading a parameter back from a built scene --------------------------------------------

def read(scene: tracer.Scene, path: str):
    """The value at ``path`` in a built scene, as a scene file writes it (tuples as lists).

    ``camera.angles`` is read back from n: φ = acos(n_z), θ = atan2(n_y, n_x) in degrees
    (slide 3). Raises KeyError for a path it cannot read (an object's transform).
    """
    parts = path.split(".")
    table, rest = parts[0], parts[1:]
    if table == "camera" and rest == ["angles"]:
        n = scene.camera.n
        return [math.degrees(math.acos(max(-1.0, min(1.0, n[2])))), math.degrees(math.atan2(n[1], n[0]))]
    if table in ("camera", "image", "render") and len(rest) == 1:
        return _plain(getattr(getattr(scene, table), rest[0]))
    if table == "light" and len(rest) == 2:
        return _plain(getattr(scene.lights[int(rest[0])], rest[1]))
    if table == "material" and len(rest) in (2, 3):
        value = getattr(scene.materials[rest[0]], rest[1])
        return _plain(getattr(value, rest[2]) if len(rest) == 3 else value)
    if table == "object" and len(rest) == 2:
        names = [obj.name for obj in scene.objects]
        obj = scene.objects[int(rest[0]) if rest[0].isdigit() else names.index(rest[0])]
        if rest[1] in ("name", "material"):
            return getattr(obj, rest[1])
        if rest[1] in ("shape",):
            return obj.kind
        return _plain(getattr(obj.shape, rest[1]))
    raise KeyError(path)


def _plain(value):
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(x) for x in value]
    return value

