"""Sessions: what the viewer shows, as one JSON file, read with a schema.

The keys (all but the first may be left out; what is missing gets its default)::

    raytree_session  1                      the format's version (required)
    scene_file       "assets/scenes/x.toml" the scene file the scene came from, or null
    scene            {camera, image, ...}   the scene as edited, as a scene file's tables
                                            (default: scene_file, else the scene on show)
    pixel            [i, j] or null         the selected pixel (default: none)
    view             {yaw, pitch, target, distance}   the observer's camera (default: the
                                            starting view; yaw and pitch alone are kept)
    visible          ["primary", ...]       the ray kinds shown (default: all)
    min_weight       0.0                    rays lighter than this are pruned
    line_mode        "pixel"                whose primary rays are drawn: pixel, row, column
    layout           {theme, text_size,     "dark" or "light", the text scale (default dark, 1),
                      panes, floating,      how the panes are arranged and which are hidden
                      hidden}               (viewer.arrangement; default: the viewer's own)
    lesson, step     null                   the lesson and its step, for the lessons

The scene goes through the scene-file loader (its checks and its messages), everything
else through the same table checks; a refusal is one :class:`SessionError` naming the
file and the key, for example::

    s.json: session: pixel [1000, 1000] is outside the 320x240 image (columns 0..319, rows 0..239)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from tracer.loader import load_scene, parse_scene
from tracer.scene import Scene
from tracer.table import SceneError, Table, show
from tracer.writer import scene_to_dict
from viewer.arrangement import Arrangement, panes_data, read_panes
from viewer.options import FONT_SCALES, KINDS, LINE_MODES, THEMES

VERSION = 1
KEYS = ("raytree_session", "scene_file", "scene", "pixel", "view", "visible", "min_weight",
        "line_mode", "layout", "lesson", "step")
VIEW_KEYS = ("yaw", "pitch", "target", "distance")
LAYOUT_KEYS = ("theme", "text_size", "panes", "floating", "hidden")


class SessionError(SceneError):
    """A session file that cannot be opened; the message names the file and the key."""


@dataclass
class Session:
    """A session as read: every field checked, defaults filled in."""

    scene: Scene
    pixel: tuple[int, int] | None = None
    view: dict = field(default_factory=dict)          # the keys of VIEW_KEYS it gave
    visible: tuple[str, ...] = KINDS
    min_weight: float = 0.0
    line_mode: str = "pixel"
    theme: str = "dark"
    text_size: float = 1.0
    arrangement: Arrangement | None = None             # None: the viewer's default
    hidden: tuple[str, ...] = ()
    lesson: str | None = None
    step: int | None = None
    notes: list[str] = field(default_factory=list)     # what was filled in, for the status line


def save_session(path: str | Path, scene: Scene, pixel=None, view: dict | None = None,
                 visible=KINDS, min_weight: float = 0.0, line_mode: str = "pixel",
                 theme: str = "dark", text_size: float = 1.0,
                 lesson: str | None = None, step: int | None = None,
                 arrangement: Arrangement | None = None, hidden=()) -> Path:
    """Write a session; the file is replaced whole (written aside, then renamed), so a
    failed write never leaves half a session behind."""
    path = Path(path)
    body = {"raytree_session": VERSION, "scene_file": str(scene.source) if scene.source else None,
            "scene": scene_to_dict(scene), "pixel": [int(x) for x in pixel] if pixel is not None else None,
            "view": view or {}, "visible": [k for k in KINDS if k in visible], "min_weight": float(min_weight),
            "line_mode": line_mode,
            "layout": {"theme": theme, "text_size": float(text_size), **panes_data(arrangement, hidden)},
            "lesson": lesson, "step": step}
    aside = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        aside.write_text(json.dumps(body, indent=2))
        os.replace(aside, path)
    finally:
        aside.unlink(missing_ok=True)
    return path


def load_session(path: str | Path, current: Scene | None = None) -> Session:
    """Read and check a session; ``current`` is the scene on show, the default for a
    session that names no scene. Raises :class:`SessionError`."""
    path = Path(path)
    file = str(path)
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise SessionError(f"{file}: not a raytree session: {error}") from None
    if not isinstance(body, dict) or "raytree_session" not in body:
        raise SessionError(f"{file}: not a raytree session: it has no \"raytree_session\": {VERSION} key")
    try:
        return _read(file, path, body, current)
    except SessionError:
        raise
    except SceneError as error:
        raise SessionError(str(error)) from None


def _read(file: str, path: Path, body: dict, current: Scene | None) -> Session:
    t = Table(file, "session", body, KEYS)
    version = body["raytree_session"]
    if version != VERSION or isinstance(version, bool):
        t.fail(f"is version {show(version)}; this viewer reads version {VERSION}", "raytree_session")
    notes = []
    scene_file = _optional(t, "scene_file", str)
    tables = _optional(t, "scene", dict)
    if tables is not None:
        scene = parse_scene(tables, f"{file}: scene")
        if scene_file:
            scene = Scene(**{**scene.__dict__, "source": Path(scene_file)})
    elif scene_file:
        source = Path(scene_file)
        if not source.is_absolute() and not source.exists():
            source = path.parent / source
        scene = load_scene(source)
        notes.append(f"scene from {scene_file}")
    elif current is not None:
        scene = current
        notes.append("no scene in it: the scene on show is kept")
    else:
        t.fail("is missing, and so is scene_file: the session names no scene", "scene")
    session = Session(scene=scene, notes=notes)
    session.pixel = _pixel(t, scene)
    session.view = _view(Table(file, "view", _optional(t, "view", dict) or {}, VIEW_KEYS))
    if t.has("visible") and body["visible"] is not None:
        session.visible = _kinds(t, body["visible"])
    session.min_weight = t.number("min_weight", 0.0, minimum=0)
    session.line_mode = t.string("line_mode", "pixel", LINE_MODES)
    layout = Table(file, "layout", _optional(t, "layout", dict) or {}, LAYOUT_KEYS)
    session.theme = layout.string("theme", "dark", THEMES)
    session.text_size = layout.number("text_size", 1.0, minimum=FONT_SCALES[0])
    if session.text_size > FONT_SCALES[1]:
        layout.fail(f"must be <= {FONT_SCALES[1]}, got {session.text_size}", "text_size")
    session.arrangement, session.hidden = read_panes(file, layout)
    session.lesson = _optional(t, "lesson", str)
    session.step = t.integer("step", None, minimum=0) if body.get("step") is not None else None
    return session


def _optional(t: Table, key: str, kind: type):
    """The value at ``key`` if it is a ``kind`` or null/missing (None); else a refusal."""
    value = t.data.get(key)
    if value is not None and not isinstance(value, kind):
        t.fail(f"must be {'a string' if kind is str else 'a table {...}'} or null, got {show(value)}", key)
    return value


def _pixel(t: Table, scene: Scene) -> tuple[int, int] | None:
    value = t.data.get("pixel")
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 2
            and all(isinstance(x, int) and not isinstance(x, bool) for x in value)):
        t.fail(f"must be [i, j], two whole numbers, or null, got {show(value)}", "pixel")
    w, h = scene.image.width, scene.image.height
    if not (0 <= value[0] < w and 0 <= value[1] < h):
        t.fail(f"{value} is outside the {w}x{h} image (columns 0..{w - 1}, rows 0..{h - 1})", "pixel")
    return value[0], value[1]


def _view(v: Table) -> dict:
    view = {}
    for key in ("yaw", "pitch"):
        if v.has(key):
            view[key] = v.number(key, 0.0)
    if "pitch" in view and not -90.0 <= view["pitch"] <= 90.0:
        v.fail(f"must be between -90 and 90 degrees, got {view['pitch']}", "pitch")
    if v.has("target") != v.has("distance"):
        v.fail("needs target and distance together (or neither)")
    if v.has("target"):
        view["target"] = v.vector("target", None)
        view["distance"] = v.number("distance", 1.0, above=0)
    return view


def _kinds(t: Table, value) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(k, str) for k in value):
        t.fail(f"must be a list of ray kinds ({', '.join(KINDS)}), got {show(value)}", "visible")
    for k in value:
        if k not in KINDS:
            t.fail(f"must name ray kinds among {', '.join(KINDS)}, got '{k}'", "visible")
    return tuple(k for k in KINDS if k in value)

