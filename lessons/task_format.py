"""Tasks in lesson files: the quantities they ask about, numbers, choices and goals, and
the checks a step gets against its own scene when the lesson loads (docs/lessons.md)."""

from __future__ import annotations

from dataclasses import dataclass

from lessons import params
from lessons.fields import LessonTable, pixel, ray_path
from lessons.params import LessonError
from lessons.quantities import SPECS, TREE_KINDS, Quantity, Unavailable, object_index
from tracer.table import did_you_mean, show

COMPARISONS = ("below", "above", "at_most", "at_least", "equals")
TASK_KEYS = ("question", "answer", "tolerance", "choices", "goal", "smallest", "solution", "near_miss", "hint")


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


QUANTITY_KEYS = ("of", "component", "pixel", "ray", "sample", "light", "kind", "point", "object", "param")


def parse_quantity(t: LessonTable, extra: tuple[str, ...] = ()) -> Quantity:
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
    where = None
    if t.has("pixel"):
        where = pixel(t)
        if where is False:
            t.fail("must be [i, j] here", "pixel")
    return Quantity(
        of=of, pixel=where, ray=ray_path(t, "ray") or ("primary",), sample=t.integer("sample", 0, minimum=0),
        light=t.integer("light", None, minimum=0) if t.has("light") else None,
        kind=t.string("kind", None, TREE_KINDS), component=component,
        point=t.vector("point", None) if t.has("point") else None, object=t.string("object", None),
        param=t.string("param", None))


def parse_task(t: LessonTable) -> Task:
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
        conditions = tuple(_condition(LessonTable(t.file, f"{t.name}: goal {k}", g, QUANTITY_KEYS + COMPARISONS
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
    quantity = parse_quantity(LessonTable(t.file, f"{t.name}: answer", answer, QUANTITY_KEYS))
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


def _condition(t: LessonTable) -> Condition:
    compare = [k for k in COMPARISONS if t.has(k)]
    if len(compare) != 1:
        t.fail(f"needs exactly one comparison: one of {', '.join(COMPARISONS)} (got {compare or 'none'})")
    quantity = parse_quantity(t, COMPARISONS + ("tolerance",))
    value = t.data[compare[0]]
    kind = quantity.spec.kind
    if compare[0] != "equals" and (isinstance(value, bool) or not isinstance(value, (int, float))):
        t.fail(f"must be a number, got {show(value)}", compare[0])
    if kind == "vector" and quantity.component is None:
        t.fail(f"compares a vector: give its component ({', '.join(quantity.spec.components)})", compare[0])
    return Condition(quantity, compare[0], value, t.number("tolerance", 1e-9, minimum=0))


def _read(scene, path: str, where: str):
    try:
        return params.read(scene, path)
    except (KeyError, IndexError, ValueError, AttributeError):
        raise LessonError(f"{where}: '{path}' is not a parameter of this scene") from None


# ---- checks against the step's scene ----------------------------------------------------------

def check_against(step, scene, lesson, where: str) -> None:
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
            if task.smallest.split(".")[0] not in ("render", "image") or not isinstance(
                    _read(scene, task.smallest, f"{where}: task: smallest"), int):
                raise LessonError(f"{where}: task: smallest must name a whole-number setting, like "
                                  f"render.max_depth, got '{task.smallest}'")
        if task.kind == "goal":
            for key in ("solution", "near_miss"):
                params.build(params.merge(lesson.raw_at(step.number), getattr(task, key), f"{where}: task: {key}"),
                             lesson.scene_source, f"{where}: task: {key}")
    if step.object_space is not None:
        quantities.append((Quantity("vcs", object=step.object_space), "object_space"))
        if not pixel:
            raise LessonError(f"{where}: object_space needs a pixel: its ray is drawn in the object's space")
    for k, lb in enumerate(step.labels):
        if lb.target == "at" and lb.where == "pixel" and not pixel:
            raise LessonError(f"{where}: label {k}: at = \"pixel\" needs a pixel: give pixel = [i, j] in the step")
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
