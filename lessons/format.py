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
from lessons.params import LessonError
from lessons.quantities import RAY_KINDS, SPECS, TREE_KINDS, Quantity, Unavailable, object_index
from lessons.slides import SLIDES
from tracer.loader import ASSETS
from tracer.table import Table, did_you_mean, show

SCENES = ASSETS / "scenes"
LESSON_KEYS = ("title", "summary", "scene", "step")
STEP_KEYS = ("slide", "title", "text", "set", "animate", "view", "pixel", "ray", "expand", "lines",
             "show", "hide", "label", "watch", "object_space", "task")
#: What a step can show or hide in the 3D pane: the lecture's frame, then each kind of ray.
ELEMENTS = ("axes", "frame", "window", "pixel-grid", "frustum", "labels",
            "primary", "reflected", "transmitted", "shadow", "normal")
LINE_MODES = ("pixel", "row", "column")
VIEWS = ("eye", "reset")
COMPARISONS = ("below", "above", "at_most", "at_least", "equals")
TASK_KEYS = ("question", "answer", "tolerance", "choices", "goal", "smallest", "solution", "near_miss", "hint")
LABEL_TARGETS = ("object", "light", "point", "ray", "at")
ANCHORS = ("eye", "vrp", "window")


class _Table(Table):
    """A table of the lesson file: its refusals are LessonErrors."""

    def fail(self, message: str, key: str | None = None):
        raise LessonError(f"{self.file}: {self.name}: {f'{key} {message}' if key else message}")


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
class Condition:
    quantity: Quantity
    compare: str                # one of COMPARISONS
    value: object
    tolerance: float = 1e-9


@dataclass(frozen=True)
class Task:
    """A question (a number, or one of ``choices``) or a goal on the state, checked live."""
    question: str
    kind: str                   # number | choice | goal
    answer: Quantity | None = None
    tolerance: float = 0.01
    choices: tuple[str, ...] = ()
    goal: tuple[Condition, ...] = ()
    smallest: str | None = None
    solution: dict | None = None
    near_miss: dict | None = None
    hint: str = ""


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
    top = _Table(str(path), "lesson", data, LESSON_KEYS)
    for key in ("title", "scene", "step"):
        if not top.has(key):
            top.fail(f"is missing: a lesson needs title, scene and [[step]] tables", key)
    source, base = _scene(top, path)
    steps = data["step"]
    if not isinstance(steps, list) or not steps:
        top.fail("must be one or more [[step]] tables", "step")
    lesson = Lesson(name=path.stem, title=top.string("title", ""), summary=top.string("summary", ""),
                    path=path, scene_source=source, base=base, steps=())
    built, previous = [], None
    for number, table in enumerate(steps, 1):
        step = _step(_Table(str(path), f"step {number}", table, STEP_KEYS), number)
        built.append(step)
        lesson = Lesson(**{**lesson.__dict__, "steps": tuple(built)})
        raw = lesson.raw_at(number, "start")
        previous = (raw, lesson.scene_at(number, "start", previous))   # the animation's start is a scene too
        scene = lesson.scene_at(number, "end", previous)
        _check_against(step, scene, lesson, f"{path}: step {number}")
    return lesson


def _scene(top: _Table, path: Path) -> tuple[Path | None, dict]:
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


def _step(t: _Table, number: int) -> Step:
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
        animate=_animation(t) if t.has("animate") else None, view=_view(t), pixel=_pixel(t),
        ray=_path(t, "ray"), expand=_path(t, "expand"), lines=t.string("lines", None, LINE_MODES),
        show=_elements(t, "show"), hide=_elements(t, "hide"),
        labels=tuple(_label(_Table(t.file, f"{t.name}: label {k}", d, ("text", "arrow", "value") + LABEL_TARGETS))
                     for k, d in enumerate(_tables(t, "label"))),
        watch=tuple(_watch(_Table(t.file, f"{t.name}: watch {k}", d, ("label",) + QUANTITY_KEYS))
                    for k, d in enumerate(_tables(t, "watch"))),
        object_space=t.string("object_space", None),
        task=_task(_Table(t.file, f"{t.name}: task", t.data["task"], TASK_KEYS)) if t.has("task") else None,
    )


def _tables(t: _Table, key: str) -> list:
    value = t.data.get(key, [])
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(d, dict) for d in value):
        t.fail(f"must be a table or an array of tables ([[step.{key}]]), got {show(value)}", key)
    return value


def _animation(t: _Table) -> Animation:
    a = _Table(t.file, f"{t.name}: animate", t.data["animate"], ("param", "from", "to", "seconds"))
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


def _view(t: _Table):
    if not t.has("view"):
        return None
    value = t.data["view"]
    if isinstance(value, str):
        return t.string("view", None, VIEWS)
    v = _Table(t.file, f"{t.name}: view", value, ("yaw", "pitch", "zoom"))
    return {"yaw": v.number("yaw", 215.0), "pitch": v.number("pitch", 22.0), "zoom": v.number("zoom", 1.0, above=0)}


def _pixel(t: _Table):
    if not t.has("pixel"):
        return None
    value = t.data["pixel"]
    if value is False:
        return False
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(x, int) and not isinstance(x, bool)
                                                               and x >= 0 for x in value)):
        t.fail(f"must be [i, j] (column i, row j from the top) or false (none), got {show(value)}", "pixel")
    return tuple(value)


def _path(t: _Table, key: str, value=None) -> tuple[str, ...] | None:
    if value is None:
        if not t.has(key):
            return None
        value = t.data[key]
    if not isinstance(value, str):
        t.fail(f"must be a ray path like \"primary/reflected\", got {show(value)}", key)
    parts = tuple(value.split("/"))
    if parts[0] != "primary" or any(p not in RAY_KINDS for p in parts):
        bad = next((p for p in parts if p not in RAY_KINDS), parts[0])
        t.fail(f"must be a path of ray kinds from the primary ray, like \"primary/reflected/transmitted\"; "
               f"'{bad}'{did_you_mean(bad, RAY_KINDS)} is not one of {', '.join(RAY_KINDS)}"
               + ("" if parts[0] == "primary" else " (the path starts with primary)"), key)
    return parts


def _elements(t: _Table, key: str) -> tuple[str, ...]:
    value = t.data.get(key, [])
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        t.fail(f"must be a list of names from {', '.join(ELEMENTS)}, got {show(value)}", key)
    for name in value:
        if name not in ELEMENTS:
            t.fail(f"names '{name}'{did_you_mean(name, ELEMENTS)}, which is not one of {', '.join(ELEMENTS)}", key)
    return tuple(value)


def _label(t: _Table) -> Label:
    targets = [k for k in LABEL_TARGETS if t.has(k)]
    if len(targets) != 1:
        t.fail(f"must name exactly one place to label: one of {', '.join(LABEL_TARGETS)} (got {targets or 'none'})")
    target = targets[0]
    if target == "point":
        where = t.vector("point", None)
    elif target == "light":
        where = t.integer("light", 0, minimum=0)
    elif target == "ray":
        where = _path(t, "ray")
    else:
        where = t.string(target, None, ANCHORS if target == "at" else None)
    value = t.data.get("value")
    if value is not None and not isinstance(value, dict):
        t.fail(f"must be a quantity table like {{ of = \"vcs\", object = \"ball\" }}, got {show(value)}", "value")
    quantity = _quantity(_Table(t.file, f"{t.name}: value", value, QUANTITY_KEYS)) if value is not None else None
    arrow = t.data.get("arrow", False)
    if not isinstance(arrow, bool):
        t.fail(f"must be true or false, got {show(arrow)}", "arrow")
    return Label(t.string("text", ""), target, where, arrow, quantity)


def _watch(t: _Table) -> Watch:
    quantity = _quantity(t, ("label",))
    return Watch(t.string("label", None) or quantity.describe(), quantity)


QUANTITY_KEYS = ("of", "component", "pixel", "ray", "sample", "light", "kind", "point", "object", "param")


def _quantity(t: _Table, extra: tuple[str, ...] = ()) -> Quantity:
    of = t.string("of", None)
    if of is None:
        t.fail(f"is missing: say which number, one of {', '.join(SPECS)}", "of")
    if of not in SPECS:
        t.fail(f"must be one of {', '.join(SPECS)}, got '{of}'{did_you_mean(of, tuple(SPECS))}", "of")
    spec = SPECS[of]
    allowed = ("of", "component") + spec.needs + extra
    for key in t.data:
        if key not in allowed:
            t.fail(f"'{key}' does not apply to {of}; it takes {', '.join(allowed)}")
    for key in spec.required:
        if not t.has(key):
            t.fail(f"is missing: {of} needs it", key)
    if of == "vcs" and t.has("point") == t.has("object"):
        t.fail("needs exactly one of point = [x, y, z] or object = \"name\"")
    component = None
    if t.has("component"):
        names = spec.components or ()
        c = t.data["component"]
        if spec.kind not in ("vector", "value"):
            t.fail(f"does not apply: {of} is a {spec.kind}, not a vector", "component")
        if isinstance(c, int) and not isinstance(c, bool) and 0 <= c < 4:
            component = c
        elif c in names:
            component = names.index(c)
        else:
            t.fail(f"must be one of {', '.join(names)} (or 0, 1, 2), got {show(c)}", "component")
    pixel = None
    if t.has("pixel"):
        pixel = _pixel(t)
        if pixel is False:
            t.fail("must be [i, j] here", "pixel")
    return Quantity(
        of=of, pixel=pixel, ray=_path(t, "ray") or ("primary",), sample=t.integer("sample", 0, minimum=0),
        light=t.integer("light", None, minimum=0) if t.has("light") else None,
        kind=t.string("kind", None, TREE_KINDS), component=component,
        point=t.vector("point", None) if t.has("point") else None, object=t.string("object", None),
        param=t.string("param", None))


def _task(t: _Table) -> Task:
    if not t.has("question"):
        t.fail("is missing: what the student is asked, in Markdown", "question")
    if t.has("answer") == t.has("goal"):
        t.fail("needs exactly one of answer (a question answered with a number or a choice) "
               "or goal (a state the student reaches)")
    question, hint = t.string("question", ""), t.string("hint", "")
    if t.has("goal"):
        for key in ("tolerance", "choices"):
            if t.has(key):
                t.fail("applies to answer, not to goal (give a goal's tolerance inside its condition)", key)
        for key in ("solution", "near_miss"):
            if not t.has(key) or not isinstance(t.data[key], dict):
                t.fail("is missing: a goal needs solution and near_miss, scene parameters like set's, "
                       "that reach it and just miss it (the tests play both; Show me plays solution)", key)
        goal = t.data["goal"]
        goal = [goal] if isinstance(goal, dict) else goal
        if not isinstance(goal, list) or not goal or not all(isinstance(g, dict) for g in goal):
            t.fail(f"must be a condition table or a list of them, got {show(goal)}", "goal")
        conditions = tuple(_condition(_Table(t.file, f"{t.name}: goal {k}", g, QUANTITY_KEYS + COMPARISONS
                                              + ("tolerance",))) for k, g in enumerate(goal))
        return Task(question, "goal", goal=conditions, smallest=t.string("smallest", None),
                    solution=t.data["solution"], near_miss=t.data["near_miss"], hint=hint)
    for key in ("smallest", "solution", "near_miss"):
        if t.has(key):
            t.fail("applies to a goal, not to an answer", key)
    answer = t.data["answer"]
    if not isinstance(answer, dict):
        t.fail(f"must be a quantity table like {{ of = \"shadow.n_dot_l\", light = 0 }}, got {show(answer)}",
               "answer")
    quantity = _quantity(_Table(t.file, f"{t.name}: answer", answer, QUANTITY_KEYS))
    spec = quantity.spec
    if t.has("choices"):
        choices = t.data["choices"]
        if not isinstance(choices, list) or len(choices) < 2 or not all(isinstance(c, str) for c in choices):
            t.fail(f"must be a list of two or more names, got {show(choices)}", "choices")
        if spec.kind not in ("text", "bool"):
            t.fail(f"apply to a name or yes/no answer; {quantity.of} is a {spec.kind}: drop choices", "choices")
        return Task(question, "choice", answer=quantity, choices=tuple(choices), hint=hint)
    if spec.kind in ("text", "bool") or (spec.kind == "vector" and quantity.component is None):
        t.fail(f"{quantity.of} is a {spec.kind}: give choices, or a component of the vector", "answer")
    return Task(question, "number", answer=quantity, tolerance=t.number("tolerance", 0.01, above=0), hint=hint)


def _condition(t: _Table) -> Condition:
    compare = [k for k in COMPARISONS if t.has(k)]
    if len(compare) != 1:
        t.fail(f"needs exactly one comparison: one of {', '.join(COMPARISONS)} (got {compare or 'none'})")
    quantity = _quantity(t, COMPARISONS + ("tolerance",))
    value = t.data[compare[0]]
    kind = quantity.spec.kind
    if compare[0] != "equals" and (isinstance(value, bool) or not isinstance(value, (int, float))):
        t.fail(f"must be a number, got {show(value)}", compare[0])
    if kind == "vector" and quantity.component is None:
        t.fail(f"compares a vector: give its component ({', '.join(quantity.spec.components)})", compare[0])
    return Condition(quantity, compare[0], value, t.number("tolerance", 1e-9, minimum=0))


# ---- checks against the step's scene ----------------------------------------------------------

def _check_against(step: Step, scene, lesson: Lesson, where: str) -> None:
    """What can be checked without tracing: pixels inside the image, objects and lights that exist,
    parameters that can be read, and tasks' solutions that build."""
    w, h = scene.image.width, scene.image.height
    pixel = lesson.pixel_at(step.number)

    def inside(p, what):
        if p and not (0 <= p[0] < w and 0 <= p[1] < h):
            raise LessonError(f"{where}: {what} ({p[0]}, {p[1]}) is outside the {w}x{h} image "
                              f"(columns 0..{w - 1}, rows 0..{h - 1})")
    inside(step.pixel, "pixel")
    quantities = [(lb.value, f"label {k}") for k, lb in enumerate(step.labels) if lb.value] + \
                 [(wt.quantity, f"watch {k}") for k, wt in enumerate(step.watch)]
    task = step.task
    if task is not None:
        if task.answer is not None:
            quantities.append((task.answer, "task: answer"))
        quantities += [(c.quantity, f"task: goal {k}") for k, c in enumerate(task.goal)]
        if task.smallest is not None:
            quantities.append((Quantity("param", param=task.smallest), "task: smallest"))
        if task.kind == "goal":
            for key in ("solution", "near_miss"):
                params.build(params.merge(lesson.raw_at(step.number), getattr(task, key), f"{where}: task: {key}"),
                             lesson.scene_source, f"{where}: task: {key}")
    if step.object_space is not None:
        quantities.append((Quantity("vcs", object=step.object_space), "object_space"))
        if not pixel:
            raise LessonError(f"{where}: object_space needs a pixel: its ray is drawn in the object's space")
    for k, lb in enumerate(step.labels):
        if lb.target == "object":
            quantities.append((Quantity("vcs", object=lb.where), f"label {k}"))
        if lb.target == "light" and lb.where >= len(scene.lights):
            raise LessonError(f"{where}: label {k}: light {lb.where}: the scene has lights 0..{len(scene.lights) - 1}")
    for q, what in quantities:
        inside(q.pixel, f"{what}: pixel")
        if q.light is not None and q.light >= len(scene.lights):
            raise LessonError(f"{where}: {what}: light {q.light}: the scene has lights 0..{len(scene.lights) - 1}")
        if q.of.startswith(("pixel.", "tree.", "ray.", "shadow.")) and q.pixel is None and not pixel:
            raise LessonError(f"{where}: {what}: {q.of} needs a pixel: give pixel = [i, j] here or in the step")
        try:
            if q.object is not None:
                object_index(scene, q.object)
            if q.param is not None:
                params.read(scene, q.param)
        except Unavailable as error:
            raise LessonError(f"{where}: {what}: {error}") from None
        except (KeyError, IndexError, ValueError, AttributeError):
            raise LessonError(f"{where}: {what}: param '{q.param}' is not a parameter of this scene") from None
