"""A lesson being played on a :class:`viewer.state.ViewerState`: GL-free and imgui-free.

A step changes the state through its public methods and never draws. The state at step K
is always the same, however the student got there: the lesson's scene with the ``set`` of
steps 1..K applied (earlier animations at their end), the pixel, the rays shown and the
view the last steps chose. What the student changed is set back when they change step.
What only a lesson shows (labels, pointers, the expanded node, the highlighted ray, which
parts of the frame are hidden, the task and its answer) lives here, for the panel to draw::

    run = LessonRun(load_lesson("lessons/07-shadows.toml"), state)
    run.go(1)                      # step 1 (animations play from their start)
    run.advance(1 / 30)            # each frame: animation, ray highlight, live task check
    run.next(); run.submit("0.43") # → / Space / PageDown; a number answer
    run.check().message            # "right: ..." or "not yet: ..."
"""

from __future__ import annotations

import time

import numpy as np

from lessons import params
from lessons.format import ELEMENTS, Lesson
from lessons.quantities import (Model, Pending, TreeCache, Unavailable, evaluate, find_ray, fmt, object_anchor,
                                object_index, object_space_ray)
from lessons.tasks import Check, check_choice, check_goal, check_number

RAY_ELEMENTS = ("primary", "reflected", "transmitted", "shadow", "normal")   # the state's own switches
FRAME_ELEMENTS = tuple(e for e in ELEMENTS if e not in RAY_ELEMENTS)
#: Which segments of ``viewer.overlay.frame_lines`` and which labels belong to which element.
FRAME_KINDS = {"axes": ("wcs-x", "wcs-y", "wcs-z"), "frame": ("vcs-u", "vcs-v", "vcs-n"), "window": ("window",),
               "pixel-grid": ("pixel-grid",), "frustum": ("frustum",)}
FRAME_LABELS = {"axes": ("X", "Y", "Z"), "frame": ("u", "v", "n", "VRP"), "window": ("window",),
                "frustum": ("eye",)}
CHECK_EVERY = 0.2          # seconds between two live checks of a goal while the scene keeps changing


class LessonRun:
    """One lesson played on one viewer state; see the module docstring."""

    def __init__(self, lesson: Lesson, state, tasks: bool = True):
        self.lesson, self.state = lesson, state
        self.tasks_on = tasks
        self.number = 0                  # the step on show, 1-based (0: not started)
        self.revision = 0                # goes up when what the 3D pane draws for the lesson changes
        self.hidden: frozenset[str] = frozenset()
        self.problem = ""                # a lesson step that could not be shown as written
        self.trees = TreeCache()
        self._built = None               # (raw, scene) built last: unchanged parts are kept
        self._view = None
        self._clear_step()

    def _clear_step(self) -> None:
        self.answer, self.choice, self.result = "", None, Check(None, "")
        self._playing = None             # (animation, seconds elapsed, raw at the step)
        self._want_ray = None
        self._reference = self._reference_scene = None
        self._checked, self._checked_at = None, -1e9
        self._values = {}

    # ---- moving between steps ------------------------------------------------------------

    @property
    def step(self):
        return self.lesson.steps[self.number - 1] if self.number else None

    @property
    def count(self) -> int:
        return len(self.lesson.steps)

    def go(self, number: int, animate: bool = True) -> None:
        """Show step ``number`` (clamped to 1..count); its animation plays from its start,
        or, with ``animate=False`` (snapshots), shows at its end at once."""
        number = max(1, min(self.count, int(number)))
        lesson, state = self.lesson, self.state
        self.number = number
        step = lesson.steps[number - 1]
        self._clear_step()
        self.problem = ""
        playing = step.animate is not None and animate
        scene = self._scene(lesson.raw_at(number, "start" if playing else "end"))
        if scene is not state.scene:
            state.set_scene(scene)
        if playing:
            self._playing = [step.animate, 0.0, lesson.raw_at(number, "end"), lesson.raw_at(number, "start")]
        shown = lesson.shown_at(number)
        for kind in RAY_ELEMENTS:
            state.set_visible(kind, kind in shown)
        self.hidden = frozenset(e for e in FRAME_ELEMENTS if e not in shown)
        self.revision += 1
        pixel = lesson.pixel_at(number)
        state.select_pixel(pixel or None)
        state.set_line_mode(lesson.lines_at(number))
        view = lesson.view_at(number)
        if view != self._view or step.view is not None:
            self._apply_view(view)
        self._want_ray = step.ray
        if not playing:
            self._reference_scene = state.scene

    def next(self) -> None:
        """→, Space, PageDown: finish a running animation first, then go on."""
        if self.animating:
            self.skip()
        elif self.number < self.count:
            self.go(self.number + 1)

    def previous(self) -> None:
        """←, PageUp."""
        if self.number > 1:
            self.go(self.number - 1)

    def restart(self) -> None:
        """The step on show from its start (its animation again), or step 1 before any."""
        self.go(self.number or 1)

    def set_tasks(self, on: bool) -> None:
        """Tasks off: a demonstration, nothing asked or checked."""
        self.tasks_on = bool(on)
        self._checked = None

    def _scene(self, raw: dict):
        where = f"{self.lesson.path}: step {self.number}"
        scene = params.build(raw, self.lesson.scene_source, where, self._built)
        self._built = (raw, scene)
        return scene

    def _apply_view(self, view) -> None:
        state = self.state
        if view == "eye":
            state.view_from_eye()
        else:
            state.reset_view()
            if isinstance(view, dict):
                state.orbit.yaw, state.orbit.pitch = view["yaw"], view["pitch"]
                state.orbit.distance *= view["zoom"]
        self._view = view

    # ---- each frame ----------------------------------------------------------------------

    @property
    def animating(self) -> bool:
        return self._playing is not None

    def skip(self) -> None:
        """The running animation jumps to its end value."""
        if self._playing is not None:
            animation, _, raw, _ = self._playing
            self._playing = None
            self.state.edit(lambda s: self._scene(raw), gesture="lesson animation")
            self._reference_scene = self.state.scene

    def advance(self, dt: float, now: float | None = None) -> None:
        """One frame's worth: the animation moves on by ``dt`` seconds, a highlighted ray is
        picked once its tree has arrived, and a goal is checked again if the scene changed."""
        if self._playing is not None:
            animation, elapsed, _, start = self._playing
            elapsed += max(0.0, float(dt))
            if elapsed >= animation.seconds:
                self.skip()
            else:
                self._playing[1] = elapsed
                value = animation.value(elapsed / animation.seconds)
                where = f"{self.lesson.path}: step {self.number}: animate"
                at = params.merge(start, params.nest(animation.param, value, where), where)
                self.state.edit(lambda s: self._scene(at), gesture="lesson animation")
        self._pick_ray()
        self._take_reference()
        now = time.monotonic() if now is None else now
        step = self.step
        if self.tasks_on and step is not None and step.task is not None and step.task.kind == "goal":
            key = self._key()
            if key != self._checked and now - self._checked_at >= CHECK_EVERY:
                self.check()
                self._checked, self._checked_at = key, now

    def _key(self):
        state = self.state
        return (id(state.scene), state.pixel, state.progressive.version, self._reference is not None)

    def _pick_ray(self) -> None:
        if self._want_ray is None:
            return
        ray = self._tree_ray(self._want_ray)
        if ray is None:
            return
        self._want_ray = None
        if isinstance(ray, str):
            self.problem = ray
        else:
            index = next(k for k, r in enumerate(self.state.rays) if r is ray)
            self.state.select_ray(index)

    def _tree_ray(self, path):
        """The ray at ``path`` in the tree on show, once the tree of this scene has arrived
        (None before; a message if the tree has no such ray)."""
        state = self.state
        traced = state.traced
        if traced is None or traced.scene is not state.scene or traced.tree.pixel != state.pixel:
            return None
        try:
            return find_ray(traced.tree, path)
        except Unavailable as why:
            return f"step {self.number}: {why}"

    def _take_reference(self) -> None:
        state = self.state
        if self._reference is None and state.scene is self._reference_scene:
            image = self._finished_image()
            if image is not None:
                self._reference = image

    def _finished_image(self):
        job = self.state.progressive
        p = job.progress
        if p.done and job.image_generation == p.generation and self.state.scene.image.height == job.image.shape[0]:
            return job.image
        return None

    # ---- what the panel and the 3D pane show ----------------------------------------------

    def model(self) -> Model:
        """The scene as it is now, for quantities; the viewer's own tree and image are reused."""
        state = self.state
        traced = state.traced
        if traced is not None and traced.scene is state.scene:
            self.trees.put(state.scene, traced.tree.pixel, traced.tree)
        image = self._finished_image()
        rays = state.progressive.progress.rays.as_dict() if image is not None else None
        return Model(state.scene, state.pixel, self.trees, image, rays, self._reference, render_ok=image is not None)

    def value(self, quantity) -> str:
        """A quantity as text, for labels and the watch list (cached while nothing changed)."""
        key = (quantity, self._key())
        if key not in self._values:
            try:
                text = fmt(evaluate(quantity, self.model()))
            except Pending as why:
                text = f"… ({why})"
            except Unavailable as why:
                text = f"— ({why})"
            if len(self._values) > 64:
                self._values.clear()
            self._values[key] = text
        return self._values[key]

    def expanded(self):
        """The step's expanded ray (with the scene it was traced in), or None."""
        step = self.step
        if step is None or step.expand is None:
            return None
        ray = self._tree_ray(step.expand)
        return None if ray is None or isinstance(ray, str) else (ray, self.state.traced.scene)

    def labels(self) -> list[tuple[str, np.ndarray, bool]]:
        """(text, world point, arrow) of the step's labels; a ray's label sits at its middle."""
        step, scene = self.step, self.state.scene
        out = []
        for label in (step.labels if step else ()):
            text = label.text + (f" {self.value(label.value)}" if label.value is not None else "")
            if label.target == "object":
                try:
                    point = object_anchor(scene, label.where)
                except Unavailable:
                    continue
            elif label.target == "light":
                if label.where >= len(scene.lights):
                    continue
                point = np.array(scene.lights[label.where].position, np.float64)
            elif label.target == "point":
                point = np.array(label.where, np.float64)
            elif label.target == "ray":
                ray = self._tree_ray(label.where)
                if ray is None or isinstance(ray, str):
                    continue
                end = np.array(ray.hit.point) if ray.hit else np.add(ray.origin, np.multiply(ray.direction, 2.0))
                point = 0.5 * (np.array(ray.origin) + end)
            elif label.where == "pixel":             # the selected pixel's window point (u_i, v_j, 0)
                if self.state.pixel is None:
                    continue
                cam, (w, h) = scene.camera, (scene.image.width, scene.image.height)
                point = cam.to_wcs(cam.pixel_point(*self.state.pixel, w, h))
            else:
                cam = scene.camera
                point = {"eye": cam.eye_world, "vrp": np.array(cam.vrp, np.float64),
                         "window": cam.window_corners_world()[2]}[label.where]
            out.append((text, point, label.arrow))
        found = self._object_space()
        if found is not None:
            out += [("o′ (object space)", found[0], False), ("p′ on the untransformed shape", found[1], True)]
        return out

    def _object_space(self):
        """(o′, p′, the object) of the step's ray in the step's object_space object, or None."""
        step = self.step
        if step is None or step.object_space is None:
            return None
        ray = self._tree_ray(step.ray or ("primary",))
        if ray is None or isinstance(ray, str) or ray.hit is None:
            return None
        scene = self.state.traced.scene
        try:
            k = object_index(scene, step.object_space)
        except Unavailable:
            return None
        if ray.hit.object != k:
            return None
        o, _, p = object_space_ray(ray, scene)
        return o, p, scene.objects[k]

    def segments(self) -> list[tuple[np.ndarray, np.ndarray, str]]:
        """(start, end, kind) of the lesson's own lines: with ``object_space``, the ray in the
        object's own space ("object-ray") and the untransformed shape ("object-shape")."""
        found = self._object_space()
        if found is None:
            return []
        o, p, obj = found
        out = [(o, p, "object-ray")]
        shape = obj.shape
        if shape.kind == "sphere":            # three great circles of the untransformed sphere
            c, r = np.asarray(shape.center, np.float64), shape.radius
            a = np.linspace(0, 2 * np.pi, 49)
            for u, v in ((0, 1), (1, 2), (0, 2)):
                ring = np.zeros((49, 3))
                ring[:, u], ring[:, v] = r * np.cos(a), r * np.sin(a)
                ring += c
                out += [(ring[k], ring[k + 1], "object-shape") for k in range(48)]
        elif shape.kind == "box":
            lo, hi = np.asarray(shape.min, np.float64), np.asarray(shape.max, np.float64)
            corners = [np.where([i & 1, i & 2, i & 4], hi, lo) for i in range(8)]
            out += [(corners[i], corners[i ^ bit], "object-shape") for i in range(8) for bit in (1, 2, 4) if i < i ^ bit]
        return out

    def filter_frame(self, lines, labels):
        """The frame's segments and labels (``viewer.overlay.frame_lines``) less what is hidden."""
        if not self.hidden:
            return lines, labels
        kinds = {k for e in self.hidden for k in FRAME_KINDS.get(e, ())}
        texts = {t for e in self.hidden for t in FRAME_LABELS.get(e, ())}
        keep = [kind not in kinds for kind in lines.kinds]
        labels = [] if "labels" in self.hidden else [lb for lb in labels if lb.text not in texts]
        return lines.select(keep), labels

    # ---- the task ------------------------------------------------------------------------

    def check(self) -> Check:
        """Judge the step's task now (goals on the scene as it is; answers as given)."""
        task = self.step.task if self.step else None
        if task is None or not self.tasks_on:
            self.result = Check(None, "")
        elif task.kind == "number":
            self.result = check_number(task, self.answer, self.model())
        elif task.kind == "choice":
            self.result = check_choice(task, self.choice, self.model())
        else:
            self.result = check_goal(task, self.model())
        return self.result

    def submit(self, text: str) -> Check:
        self.answer = text
        return self.check()

    def choose(self, choice: str) -> Check:
        self.choice = choice
        return self.check()

    def show_answer(self) -> Check:
        """The teacher's "Show me": the tracer's number, the right choice, or the goal's solution."""
        task = self.step.task
        try:
            if task.kind == "number":
                self.answer = fmt(evaluate(task.answer, self.model()))
            elif task.kind == "choice":
                self.choice = str(evaluate(task.answer, self.model()))
                self.choice = {"True": "yes", "False": "no"}.get(self.choice, self.choice)
            else:
                self.try_state(task.solution)
        except Unavailable as why:
            return Check(None, f"cannot show it now: {why}")
        return self.check()

    def try_state(self, changes: dict) -> bool:
        """Apply scene parameters on top of this step's own scene (a solution, a near miss)."""
        where = f"{self.lesson.path}: step {self.number}: task"
        raw = params.merge(self.lesson.raw_at(self.number), changes, where)
        self._playing = None
        return self.state.edit(lambda s: self._scene(raw), gesture="lesson task")
