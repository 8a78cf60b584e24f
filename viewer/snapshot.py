"""Snapshots: one viewer frame set up for a slide or a test, drawn offscreen (EGL), and the
numbers it shows recorded, so a test can compare the logic without comparing pixels.

:class:`Options` says what a frame shows (size, scale, theme, pixel, view, expanded ray,
one pane alone). Every frame is deterministic: the shipped fonts, a fixed ImGui time step,
the image fully traced and the tree arrived before the first frame, and no figure that
the clock decides (``Viewer(timing=False)``)::

    shots = snap_scene(tracer.load_scene(), Options(size=(800, 450), pixel=(100, 150)))
    shots.rgb          # (450, 800, 3) uint8, top row first; None with draw=False
    shots.data         # name -> numpy array: what :func:`record` lists

:func:`record` is GL-free: with ``draw=False`` the same state is set up and recorded
without a GL context, on any machine.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Iterator

import numpy as np

from tracer.output import to_8bit
from viewer.diagram import layout as tree_layout
from viewer.explain import formula_lines
from viewer.lines import LineSet
from viewer.orbit import project
from viewer.scene_pane import frame_layer, marker_layer, matrices, shown_labels

WAIT = 600.0                 # seconds: the first run on a machine compiles the tracer
FRAMES = 3                   # ImGui settles its layout, rich_md loads its fonts


@dataclasses.dataclass(frozen=True)
class Options:
    """What one snapshot shows. ``scale``: pixels per point, so text, panels and lines are
    ``scale`` times bigger in a frame of the same ``size`` (the layout is that of a
    ``size / scale`` frame). ``view``: None (the starting view), "eye" (the lecture's
    eye), or (yaw, pitch) or (yaw, pitch, distance) in degrees and scene units.
    ``expand``: a ray of the tree (its index, or a path like ("primary", "reflected"))
    shown open in the inspector and highlighted. ``pane``: one of
    :data:`viewer.app.PANES` alone over the whole frame."""

    size: tuple[int, int] = (1600, 900)
    scale: float = 1.0
    theme: str = "dark"
    pixel: tuple[int, int] | None = None
    view: str | tuple[float, ...] | None = None
    expand: int | tuple[str, ...] | None = None
    pane: str | None = None

    @property
    def points(self) -> tuple[float, float]:
        """The frame's size in points, as ImGui lays it out."""
        return self.size[0] / self.scale, self.size[1] / self.scale


@dataclasses.dataclass
class Shot:
    rgb: np.ndarray | None           # the frame, or None when not drawn
    data: dict[str, np.ndarray]      # record()
    renderer: str | None = None      # GL_RENDERER of the context that drew it
    tree: object = None              # the PixelTree on show, if any


# ---- setting a state up ---------------------------------------------------------------------

def apply_view(state, view) -> None:
    """``Options.view`` on the state's observer."""
    if view is None:
        return
    if view == "eye":
        state.view_from_eye()
        return
    state.reset_view()
    state.orbit.yaw, state.orbit.pitch = float(view[0]), float(view[1])
    if len(view) > 2:
        state.orbit.distance = float(view[2])


def expand_index(state, expand) -> int | None:
    """The index (in ``state.rays``) of ``Options.expand``; ValueError says why there is none."""
    if expand is None:
        return None
    if state.tree is None:
        raise ValueError("--expand needs a pixel whose ray tree is shown (--pixel I J)")
    rays = state.rays
    if isinstance(expand, int):
        if not 0 <= expand < len(rays):
            raise ValueError(f"--expand {expand}: the tree of pixel {state.tree.pixel} has rays 0..{len(rays) - 1}")
        return expand
    from lessons.quantities import Unavailable, find_ray  # noqa: PLC0415

    try:
        ray = find_ray(state.tree, tuple(expand))
    except Unavailable as why:
        raise ValueError(f"--expand {'/'.join(expand)}: {why}") from None
    return next(k for k, r in enumerate(rays) if r is ray)


def settle(state, timeout: float = WAIT) -> None:
    if not (state.wait_image(timeout) and state.wait_idle(timeout)):
        raise TimeoutError(f"the image or the ray tree was not traced within {timeout:.0f} s")


def set_up(state, options: Options) -> int | None:
    """Theme, pixel, view; wait for the image and the tree; returns the expanded ray's index
    (that ray is selected, so it is drawn thicker)."""
    state.set_theme(options.theme)
    if options.pixel is not None:
        state.select_pixel(options.pixel)
    apply_view(state, options.view)
    settle(state)
    index = expand_index(state, options.expand)
    if index is not None:
        state.select_ray(index)
    return index


def frame_layout(options: Options, lesson: bool = False):
    """The panes' rectangles, computed with no GL: where the frame draws them."""
    from viewer.app import layout_for, pane_layout  # noqa: PLC0415

    if options.pane is not None:
        return pane_layout(options.pane, *options.points)
    return layout_for(*options.points, lesson=lesson)


# ---- drawing ---------------------------------------------------------------------------------

class _Drawer:
    """An EGL framebuffer and a Viewer on it, or nothing at all (``draw=False``)."""

    def __init__(self, state, lesson, options: Options, draw: bool):
        self.target = self.viewer = None
        if not draw:
            return
        from viewer.app import Viewer  # noqa: PLC0415
        from viewer.gl.context import Offscreen  # noqa: PLC0415

        self.target = Offscreen(options.size, scale=options.scale)
        try:
            self.viewer = Viewer(state, lesson, timing=False, pane=options.pane)
        except BaseException:
            self.target.close()
            raise

    def frame(self, expand: int | None) -> tuple[np.ndarray | None, str | None]:
        if self.target is None:
            return None, None
        self.viewer.expand = expand
        for _ in range(FRAMES):
            self.target.draw_frame(self.viewer.frame)
        return self.target.read_rgb(), self.target.ctx.info["GL_RENDERER"]

    def close(self) -> None:
        if self.viewer is not None:
            self.viewer.close()
        if self.target is not None:
            self.target.close()


def snap_scene(scene, options: Options = Options(), draw: bool = True) -> Shot:
    """The viewer frame for ``scene`` as ``options`` say (see the module docstring)."""
    from viewer.state import ViewerState  # noqa: PLC0415

    state = ViewerState(scene, options.theme)
    try:
        drawer = _Drawer(state, None, options, draw)
        try:
            index = set_up(state, options)
            rgb, renderer = drawer.frame(index)
            return Shot(rgb, record(state, None, frame_layout(options), index), renderer, state.tree)
        finally:
            drawer.close()
    finally:
        state.close()


def snap_lesson(lesson, options: Options = Options(), steps=None, draw: bool = True,
                tasks: bool = True) -> Iterator[tuple[int, Shot]]:
    """(step number, Shot) for each step (``steps``: some of them, in that order), in one GL
    context and one state as ``raytree snapshot LESSON`` takes them; each animation at its
    end. A step sets its own pixel, view and rays: ``options`` gives the size, scale, theme
    and pane."""
    from lessons.runner import LessonRun  # noqa: PLC0415
    from viewer.lesson_cli import settle as settle_step  # noqa: PLC0415
    from viewer.state import ViewerState  # noqa: PLC0415

    state = ViewerState(lesson.scene_at(0), options.theme)
    try:
        run = LessonRun(lesson, state, tasks)
        drawer = _Drawer(state, run, options, draw)
        try:
            for number in steps or range(1, len(lesson.steps) + 1):
                run.go(number, animate=False)
                settle_step(state, run)
                rgb, renderer = drawer.frame(None)
                yield number, Shot(rgb, record(state, run, frame_layout(options, lesson=True)), renderer, state.tree)
        finally:
            drawer.close()
    finally:
        state.close()


# ---- what a frame shows, as numbers --------------------------------------------------------

def record(state, lesson, layout, expand: int | None = None) -> dict[str, np.ndarray]:
    """Everything the frame shows that is not a matter of drawing, as arrays (for ``.npz``):

    - ``frame.*``, ``rays.*``, ``lesson.*``: the 3D pane's segments (starts, ends, colors,
      dash, width, kinds, tags; tag -1: none), as uploaded to GL;
    - ``markers.*``: the lights and the eye; ``labels.*``: every label's text, world point
      and anchor in the scene pane (points) with whether it is in view;
    - ``view``, ``proj``, ``layout``: the observer's matrices and the pane rectangles;
    - ``image.u8`` (the image as drawn, 8 bit) and ``image.rows``, ``image.cols`` (sums of
      the linear values along each row and column: a change anywhere moves them);
    - ``tree.*``: the pixel's rays (kind, depth, weight, colour), its colour, the tree
      diagram's nodes, edges and leaves; ``inspector.formula``: the expanded ray's lines;
    - ``text.lesson``: the step's title, watch values, task verdict, expanded formulas.
    """
    data: dict[str, np.ndarray] = {}
    frame, frame_labels = frame_layer(state, lesson)
    _put_lines(data, "frame", frame)
    _put_lines(data, "rays", state.ray_lines())
    positions, colors, marker_labels = marker_layer(state)
    data["markers.positions"], data["markers.colors"] = positions, colors
    labels = [(lb.text, lb.position) for lb in shown_labels(frame_labels + marker_labels, lesson)]
    if lesson is not None:
        from viewer.lesson_panel import lines as lesson_lines  # noqa: PLC0415

        _put_lines(data, "lesson", lesson_lines(lesson, state.theme))
        labels += [(text, point) for text, point, _ in lesson.labels()]
    data["layout"] = np.array([layout.scene, layout.image, layout.controls, layout.inspector, layout.diagram,
                               layout.lesson], float)
    _, _, w, h = layout.scene
    if w > 0 and h > 0:                        # the scene pane is drawn
        data["view"], data["proj"] = matrices(state, layout.scene)
        world = np.array([p for _, p in labels], np.float64).reshape(-1, 3)
        xy, _, visible = project(world, data["view"], data["proj"], layout.scene)
        data["labels.screen"], data["labels.visible"] = xy, visible
    data["labels.text"] = np.array([t for t, _ in labels], dtype=str)
    data["labels.world"] = np.array([p for _, p in labels], np.float64).reshape(-1, 3)
    _put_image(data, state)
    _put_tree(data, state, expand)
    if lesson is not None:
        data["text.lesson"] = np.array(_lesson_text(lesson), dtype=str)
    return data


def _put_lines(data, name: str, lines: LineSet) -> None:
    data[f"{name}.starts"], data[f"{name}.ends"] = lines.starts, lines.ends
    data[f"{name}.colors"], data[f"{name}.dash"], data[f"{name}.width"] = lines.colors, lines.dash, lines.width
    data[f"{name}.kinds"] = np.array(lines.kinds, dtype=str)
    data[f"{name}.tags"] = np.array([-1 if t is None else t for t in lines.tags], np.int64)


def _put_image(data, state) -> None:
    image = np.asarray(state.progressive.image, np.float64)
    data["image.u8"] = to_8bit(image, state.scene.render.gamma)
    data["image.rows"], data["image.cols"] = image.sum(axis=1), image.sum(axis=0)


def _put_tree(data, state, expand) -> None:
    tree = state.tree
    if tree is None:
        return
    rays = state.rays
    data["tree.pixel"] = np.array(tree.pixel, np.int64)
    data["tree.color"] = np.array(tree.color, np.float64)
    data["tree.kind"] = np.array([r.kind for r in rays], dtype=str)
    data["tree.depth"] = np.array([r.depth for r in rays], np.int64)
    data["tree.weight"] = np.array([r.weight for r in rays], np.float64)
    data["tree.ray_color"] = np.array([r.color for r in rays], np.float64).reshape(-1, 3)
    try:
        d = tree_layout(tree.samples[0], rays)
        data["tree.nodes"] = np.array([f"{n.tag} {n.level} {n.kind} {n.label}" for n in d.nodes.values()], dtype=str)
        data["tree.edges"] = np.array([f"{a} {b} {label}" for a, b, label in d.edges], dtype=str)
        data["tree.leaves"] = np.array([f"{f.parent} {f.label} {'blocked' if f.blocked else 'lit'}"
                                        for f in d.leaves], dtype=str)
    except ValueError as why:                  # deeper than the diagram draws: it says so
        data["tree.nodes"] = np.array([str(why)], dtype=str)
    if expand is not None:
        data["inspector.formula"] = np.array(formula_lines(rays[expand], state.tree_scene), dtype=str)


def _lesson_text(run) -> list[str]:
    step = run.step
    lines = [f"step {step.number}: {step.title}", f"problem: {run.problem}", f"result: {run.result.message}"]
    lines += [f"watch {w.label} = {run.value(w.quantity)}" for w in step.watch]
    expanded = run.expanded()
    if expanded is not None:
        lines += formula_lines(*expanded)
    return lines


def parse_view(text: str):
    """``eye`` or ``YAW,PITCH[,DISTANCE]`` (degrees, scene units) → ``Options.view``."""
    if text.strip().lower() == "eye":
        return "eye"
    try:
        numbers = tuple(float(x) for x in text.split(","))
    except ValueError:
        numbers = ()
    if len(numbers) not in (2, 3) or not all(math.isfinite(x) for x in numbers) \
            or (len(numbers) == 3 and numbers[2] <= 0):
        raise ValueError(f"--view must be 'eye' or YAW,PITCH[,DISTANCE] in degrees (distance > 0), got '{text}'")
    return numbers


def parse_expand(text: str):
    """A ray index (``0``) or a path of ray kinds (``primary/reflected``) → ``Options.expand``."""
    if text.strip().isdigit():
        return int(text)
    parts = tuple(text.strip().split("/"))
    kinds = ("primary", "reflected", "transmitted")
    if parts[0] != "primary" or any(p not in kinds for p in parts):
        raise ValueError(f"--expand must be a ray number (0, 1, ...) or a path from the primary ray like "
                         f"primary/reflected/transmitted, got '{text}'")
    return parts
