"""Lesson files (TOML) → frozen :class:`Lesson` data, refusing what cannot be played.

A lesson is data, never code: a title, the scene it starts from (a file in
``assets/scenes/`` or inline tables) and numbered ``[[step]]`` tables. Every key is
checked at load; a refusal is one :class:`~lessons.params.LessonError` naming the file,
the step, the key and the valid choices, as scene files do::

    lessons/07-shadows.toml: step 3: animate: unknown key 'form' (did you mean 'from'?); valid keys: ...

The format, key by key, is docs/lessons.md.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from lessons import params
from lessons.fields import LessonTable, pixel, ray_path
from lessons.params import LessonError
from lessons.quantities import Quantity
from lessons.slides import SLIDES
from lessons.task_format import QUANTITY_KEYS, TASK_KEYS, Task, check_against, parse_quantity, parse_task
from tracer.loader import ASSETS
from tracer.table import did_you_mean, show

SCENES = ASSETS / "scenes"
LESSON_KEYS = ("title", "summary", "scene", "step")
STEP_KEYS = ("slide", "title", "text", "set", "animate", "view", "pixel", "ray", "expand", "lines",
             "show", "hide", "label", "watch", "object_space", "task")
#: What a step can show or hide in the 3D pane: the lecture's frame, then each kind of ray.
ELEMENTS = ("axes", "frame", "window", "pixel-grid", "frustum", "labels",
            "primary", "reflected", "transmitted", "shadow", "normal")
LINE_MODES = ("pixel", "row", "column")
VIEWS = ("eye", "reset")
LABEL_TARGETS = ("object", "light", "point", "ray", "at")
ANCHORS = ("eye", "vrp", "window", "pixel")


@dataclass(frozen=True)
class Animation:
    """One parameter from ``start`` to ``end`` over ``seconds`` (whole numbers stay whole)."""
    param: str
    start: object
    end: object
    seconds: float

    def value(self, fraction: float):
        f = min(max(fraction, 0.0), 1.0)
        if isinstance(self.start, list):
            return [a + f * (b - a) for a, b in zip(self.start, self.end)]
        x = self.start + f * (self.end - self.start)
        return round(x) if isinstance(self.start, int) and isinstance(self.end, int) else x


@dataclass(frozen=True)
class Label:
    """Text at an object, a light, a world point, a ray or the eye / VRP / window; with
    ``arrow`` it points there from the side. ``value``: a quantity shown live after the text."""
    text: str
    target: str                 # one of LABEL_TARGETS
    where: object               # the object's name, light number, [x, y, z], ray path or anchor
    arrow: bool = False
    value: Quantity | None = None


@dataclass(frozen=True)
class Watch:
    """A quantity the panel shows live, under the step's text."""
    label: str
    quantity: Quantity


@dataclass(frozen=True)
class Step:
    number: int
    slides: tuple[int, ...]
    title: str
    text: str = ""
    set: dict | None = None
    animate: Animation | None = None
    view: object = None          # "eye", "reset", {yaw, pitch, zoom} or None (keep)
    pixel: object = None         # (i, j), False (none) or None (keep)
    ray: tuple[str, ...] | None = None
    expand: tuple[str, ...] | None = None
    lines: str | None = None
    show: tuple[str, ...] = ()
    hide: tuple[str, ...] = ()
    labels: tuple[Label, ...] = ()
    watch: tuple[Watch, ...] = ()
    object_space: str | None = None    # draw the ray (``ray``, or the primary) in this object's own space
    task: Task | None = None


@dataclass(frozen=True)
class Lesson:
    name: str
    title: str
    summary: str
    path: Path
    scene_source: Path | None    # the scene file it starts from, or None (inline)
    base: dict                   # the scene's tables before step 1
    steps: tuple[Step, ...]

    def raw_at(self, number: int, animation: str = "end") -> dict:
        """The scene tables at step ``number`` (0: before step 1): every ``set`` of steps 1..number
        merged in order, each animation at its end, step ``number``'s at its "start" or "end"."""
        raw = self.base
        for step in self.steps[:number]:
            where = f"{self.path}: step {step.number}"
            if step.set:
                raw = params.merge(raw, step.set, f"{where}: set")
            if step.animate:
                a = step.animate
                value = a.start if step.number == number and animation == "start" else a.end
                raw = params.merge(raw, params.nest(a.param, value, f"{where}: animate"), f"{where}: animate")
        return raw

    def scene_at(self, number: int, animation: str = "end", previous=None):
        return params.build(self.raw_at(number, animation), self.scene_source,
                            f"{self.path}: step {number}", previous)

    def pixel_at(self, number: int):
        """The pixel selected at step ``number``: the last one a step chose (False: none)."""
        return next((s.pixel for s in reversed(self.steps[:number]) if s.pixel is not None), False)

    def shown_at(self, number: int) -> frozenset[str]:
        """The elements shown at step ``number``: all, less what steps 1..number hid since."""
        shown = set(ELEMENTS)
        for step in self.steps[:number]:
            shown |= set(step.show)
            shown -= set(step.hide)
        return frozenset(shown)

    def lines_at(self, number: int) -> str:
        return next((s.lines for s in reversed(self.steps[:number]) if s.lines), "pixel")

    def view_at(self, number: int):
        return next((s.view for s in reversed(self.steps[:number]) if s.view is not None), "reset")

    @property
    def task_count(self) -> int:
        return sum(step.task is not None for step in self.steps)


# ---- loading ----------------------------------------------------------------------------------

def load_lesson(path: str | Path) -> Lesson:
    """Read and check a lesson file; every step's scene is built once to check it."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LessonError(f"{path}: no such lesson file") from None
    except tomllib.TOMLDecodeError as error:
        raise LessonError(f"{path}: TOML syntax error: {error}") from None
    top = LessonTable(str(path), "lesson", data, LESSON_KEYS)
    for key in ("title", "scene", "step"):
        if not top.has(key):
            top.fail("is missing: a lesson needs title, scene and [[step]] tables", key)
    source, base = _scene(top, path)
    steps = data["step"]
    if not isinstance(steps, list) or not steps:
        top.fail("must be one or more [[step]] tables", "step")
    lesson = Lesson(name=path.stem, title=top.string("title", ""), summary=top.string("summary", ""),
                    path=path, scene_source=source, base=base, steps=())
    built = []
    for number, table in enumerate(steps, 1):
        step = _step(LessonTable(str(path), f"step {number}", table, STEP_KEYS), number)
        built.append(step)
        lesson = Lesson(**{**lesson.__dict__, "steps": tuple(built)})
        scene = _check_scenes(lesson, step, f"{path}: step {number}")
        check_against(step, scene, lesson, f"{path}: step {number}")
    return lesson


def _check_scenes(lesson: Lesson, step: Step, where: str):
    """Build the step's scene: after its ``set``, then at its animation's start and end, so a
    refusal says which of them is wrong. Returns the scene at the end."""
    raw = lesson.raw_at(step.number - 1)
    if step.set:
        raw = params.merge(raw, step.set, f"{where}: set")
    scene = params.build(raw, lesson.scene_source, f"{where}: set")
    if step.animate:
        for key, value in (("from", step.animate.start), ("to", step.animate.end)):
            at = params.merge(raw, params.nest(step.animate.param, value, f"{where}: animate"), f"{where}: animate")
            scene = params.build(at, lesson.scene_source, f"{where}: animate: {key}")
    return scene


def _scene(top: LessonTable, path: Path) -> tuple[Path | None, dict]:
    value = top.data["scene"]
    if isinstance(value, dict):
        return None, value
    if not isinstance(value, str):
        top.fail(f"must be a scene file name (in assets/scenes/) or inline scene tables, got {show(value)}", "scene")
    for candidate in (path.parent / value, SCENES / value, SCENES / f"{value}.toml"):
        if candidate.is_file():
            try:
                return candidate, tomllib.loads(candidate.read_text(encoding="utf-8"))
            except tomllib.TOMLDecodeError as error:
                top.fail(f"'{value}': TOML syntax error: {error}", "scene")
    names = sorted(p.name for p in SCENES.glob("*.toml"))
    top.fail(f"names no scene file '{value}'{did_you_mean(value, names)}; in assets/scenes/: {', '.join(names)}",
             "scene")


def _step(t: LessonTable, number: int) -> Step:
    if not t.has("slide"):
        t.fail("is missing: name the lecture slide(s) this step belongs to (1-31)", "slide")
    raw = t.data["slide"]
    slides = raw if isinstance(raw, list) else [raw]
    if not slides or any(isinstance(s, bool) or not isinstance(s, int) or s not in SLIDES for s in slides):
        t.fail(f"must be a slide number 1-{max(SLIDES)} or a list of them, got {show(raw)}", "slide")
    title = t.string("title", None) or SLIDES[slides[0]]
    changes = t.data.get("set")
    if changes is not None and not isinstance(changes, dict):
        t.fail(f"must be a table of scene parameters (camera.eye = ..., render.max_depth = ...), got {show(changes)}",
               "set")
    return Step(
        number=number, slides=tuple(slides), title=title, text=t.string("text", ""), set=changes,
        animate=_animation(t) if t.has("animate") else None, view=_view(t), pixel=pixel(t),
        ray=ray_path(t, "ray"), expand=ray_path(t, "expand"), lines=t.string("lines", None, LINE_MODES),
        show=_elements(t, "show"), hide=_elements(t, "hide"),
        labels=tuple(_label(LessonTable(t.file, f"{t.name}: label {k}", d, ("text", "arrow", "value") + LABEL_TARGETS))
                     for k, d in enumerate(_tables(t, "label"))),
        watch=tuple(_watch(LessonTable(t.file, f"{t.name}: watch {k}", d, ("label",) + QUANTITY_KEYS))
                    for k, d in enumerate(_tables(t, "watch"))),
        object_space=t.string("object_space", None),
        task=parse_task(LessonTable(t.file, f"{t.name}: task", t.data["task"], TASK_KEYS)) if t.has("task") else None,
    )


def _tables(t: LessonTable, key: str) -> list:
    value = t.data.get(key, [])
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(d, dict) for d in value):
        t.fail(f"must be a table or an array of tables ([[step.{key}]]), got {show(value)}", key)
    return value


def _animation(t: LessonTable) -> Animation:
    a = LessonTable(t.file, f"{t.name}: animate", t.data["animate"], ("param", "from", "to", "seconds"))
    for key in ("param", "from", "to"):
        if not a.has(key):
            a.fail("is missing: an animation needs param, from and to (and seconds, default 3)", key)
    param = a.string("param", None)
    if param == "render.samples_per_pixel":
        a.fail("cannot animate samples_per_pixel: only 1 or k*k is valid in between; set it in a step instead",
               "param")
    start, end = a.data["from"], a.data["to"]
    for key, value in (("from", start), ("to", end)):
        if isinstance(value, list):
            if not value or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
                a.fail(f"must be a number or a list of numbers, got {show(value)}", key)
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            a.fail(f"must be a number or a list of numbers, got {show(value)}", key)
    if isinstance(start, list) != isinstance(end, list) or (isinstance(start, list) and len(start) != len(end)):
        a.fail(f"and from must have the same shape, got from = {show(start)}, to = {show(end)}", "to")
    return Animation(param, start, end, a.number("seconds", 3.0, above=0))


def _view(t: LessonTable):
    if not t.has("view"):
        return None
    value = t.data["view"]
    if isinstance(value, str):
        return t.string("view", None, VIEWS)
    v = LessonTable(t.file, f"{t.name}: view", value, ("yaw", "pitch", "zoom"))
    return {"yaw": v.number("yaw", 215.0), "pitch": v.number("pitch", 22.0), "zoom": v.number("zoom", 1.0, above=0)}


def _elements(t: LessonTable, key: str) -> tuple[str, ...]:
    value = t.data.get(key, [])
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        t.fail(f"must be a list of names from {', '.join(ELEMENTS)}, got {show(value)}", key)
    for name in value:
        if name not in ELEMENTS:
            t.fail(f"names '{name}'{did_you_mean(name, ELEMENTS)}, which is not one of {', '.join(ELEMENTS)}", key)
    return tuple(value)


def _label(t: LessonTable) -> Label:
    targets = [k for k in LABEL_TARGETS if t.has(k)]
    if len(targets) != 1:
        t.fail(f"must name exactly one place to label: one of {', '.join(LABEL_TARGETS)} (got {targets or 'none'})")
    target = targets[0]
    if target == "point":
        where = t.vector("point", None)
    elif target == "light":
        where = t.integer("light", 0, minimum=0)
    elif target == "ray":
        where = ray_path(t, "ray")
    else:
        where = t.string(target, None, ANCHORS if target == "at" else None)
    value = t.data.get("value")
    if value is not None and not isinstance(value, dict):
        t.fail(f"must be a quantity table like {{ of = \"vcs\", object = \"ball\" }}, got {show(value)}", "value")
    quantity = parse_quantity(LessonTable(t.file, f"{t.name}: value", value, QUANTITY_KEYS)) if value is not None else None
    arrow = t.data.get("arrow", False)
    if not isinstance(arrow, bool):
        t.fail(f"must be true or false, got {show(arrow)}", "arrow")
    return Label(t.string("text", ""), target, where, arrow, quantity)


def _watch(t: LessonTable) -> Watch:
    quantity = parse_quantity(t, ("label",))
    return Watch(t.string("label", None) or quantity.describe(), quantity)


