"""Checking a step's task against the model: "right", or "not yet, because ...".

Every answer is computed from the tracer at the moment of checking (:mod:`lessons.quantities`):
a number question compares the student's number with the tracer's within the task's
tolerance; a choice compares names; a goal evaluates its conditions on the scene as it is now
(after the student's edits). No lesson file holds an answer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lessons import params
from lessons.task_format import Condition, Task
from lessons.quantities import Model, Pending, Unavailable, evaluate, fmt

WORDS = {"below": "below", "above": "above", "at_most": "at most", "at_least": "at least", "equals": ""}


@dataclass(frozen=True)
class Check:
    """``right`` is True, False, or None while there is nothing to judge (no answer, pending)."""
    right: bool | None
    message: str


def check_number(task: Task, text: str, model: Model) -> Check:
    """A typed number against the tracer's, within ``task.tolerance``."""
    text = text.strip().replace(",", ".")
    if not text:
        return Check(None, "type a number and press Enter")
    try:
        given = float(text)
    except ValueError:
        return Check(False, f"not yet: '{text}' is not a number")
    try:
        value = float(evaluate(task.answer, model))
    except Pending as why:
        return Check(None, f"checking: {why}")
    except Unavailable as why:
        return Check(False, f"not yet: the tracer has no such number now: {why}")
    if abs(given - value) <= task.tolerance:
        return Check(True, f"right: {task.answer.describe(model.pixel)} is {fmt(value)}")
    side = "too high" if given > value else "too low"
    return Check(False, f"not yet: {fmt(given)} is {side} (an answer within ±{fmt(task.tolerance)} is right)")


def check_choice(task: Task, choice: str | None, model: Model) -> Check:
    if choice is None:
        return Check(None, "pick one")
    try:
        value = evaluate(task.answer, model)
    except Pending as why:
        return Check(None, f"checking: {why}")
    except Unavailable as why:
        return Check(False, f"not yet: {why}")
    value = fmt(value) if isinstance(value, bool) else str(value)
    if value not in task.choices:
        return Check(False, f"(the lesson's choices miss the tracer's answer, {value!r}: tell the teacher)")
    if choice == value:
        return Check(True, f"right: {task.answer.describe(model.pixel)} is {value}")
    return Check(False, f"not yet: {task.answer.describe(model.pixel)} is not {choice}")


def check_goal(task: Task, model: Model) -> Check:
    """All conditions hold now (and, with ``smallest``, not one step lower)."""
    for condition in task.goal:
        ok, message = holds(condition, model)
        if not ok:
            return Check(None if message.startswith("checking") else False, message)
    if task.smallest is not None:
        lower = _one_lower(model, task.smallest)
        if lower is not None:
            below = Model(lower, model.pixel, model.trees, reference=model.reference, render_ok=model.render_ok)
            if all(holds(c, below)[0] for c in task.goal):
                value = params.read(lower, task.smallest)
                name = task.smallest.split(".")[-1]
                return Check(False, f"not yet: it also holds with {name} = {value}: choose the smallest")
    parts = "; ".join(holds(c, model)[1] for c in task.goal)
    return Check(True, f"right: {parts}")


def holds(c: Condition, model: Model) -> tuple[bool, str]:
    name = c.quantity.describe(model.pixel)
    try:
        value = evaluate(c.quantity, model)
    except Pending as why:
        return False, f"checking: {why}"
    except Unavailable as why:
        return False, f"not yet: {why}"
    if c.compare == "equals":
        if isinstance(c.value, (int, float)) and not isinstance(c.value, bool):
            ok = isinstance(value, (int, float)) and abs(float(value) - c.value) <= c.tolerance
        else:
            ok = value == c.value
        want = f"it must be {fmt(c.value)}"
    else:
        x = float(value)
        ok = {"below": x < c.value - c.tolerance, "above": x > c.value + c.tolerance,
              "at_most": x <= c.value + c.tolerance, "at_least": x >= c.value - c.tolerance}[c.compare]
        ok = ok and not math.isnan(x)
        want = f"it must be {WORDS[c.compare]} {fmt(c.value)}"
    if ok:
        return True, f"{name} is {fmt(value)}"
    return False, f"not yet: {name} is {fmt(value)}; {want}"


def _one_lower(model: Model, path: str):
    """The scene with the integer parameter ``path`` one lower, or None if that is not valid."""
    try:
        value = params.read(model.scene, path)
        table, key = path.split(".")
        if table not in ("render", "image"):
            return None
        return model.scene.with_settings(**{key: value - 1})
    except (KeyError, ValueError, TypeError):
        return None
