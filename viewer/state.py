"""The viewer's state, with no GL and no GUI: the scene and its edits, undo, the selected
pixel and its ray tree, what is shown, the observer's camera, sessions, messages.

The frame (:mod:`viewer.app`) reads it and draws; the panels and the keys change it only
through its public methods; a scripted lesson drives it the same way, and never draws::

    state = ViewerState(tracer.load_scene())
    state.select_pixel((100, 150))       # returns at once: the tree is traced off the frame
    state.wait_idle(10)                  # ... a script waits for it; a frame polls instead
    state.tree.color, state.rays[0].kind
    state.set_camera(vrp=(0.0, 1.5, 3.0))
    state.undo()
    state.close()

What the drawing must rebuild is told by revision counters: ``geometry_revision`` (the
meshes: objects, materials, lights), ``frame_revision`` (the lecture's frame, the eye and
light markers), ``lines_revision`` (the ray segments); the image by
``progressive.version``. Each goes up when, and only when, what it names changed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

import tracer
from tracer import compile_apart
from tracer.progressive import ProgressiveRenderer
from viewer.arrangement import Panes
from viewer.edits import checked, with_camera, with_light, with_material, with_settings
from viewer.files import FileJobs
from viewer.geometry import scene_extent
from viewer.history import History
from viewer.jobs import Primaries, TracedTree, primaries_key
from viewer.lines import SOLID, LineSet
from viewer.options import FONT_SCALES, KINDS, LINE_MODES, THEMES
from viewer.orbit import OrbitCamera, view_from_eye
from viewer.overlay import tree_segments
from viewer.picking import step_pixel
from viewer.requests import RayRequests
from viewer.state_files import FileMethods
from viewer.style import RAY_COLOURS
from viewer.watch import FileWatch

TEXT_STEP = 1.15                             # Ctrl+= / Ctrl+- scale the text by this
PROJECTOR_TEXT, PROJECTOR_LINES = 1.5, 2.0    # projector mode: text scale at least, line width times
# The observer starts behind and to the left of the lecture's eye, above it (slide 1's view).
DEFAULT_YAW, DEFAULT_PITCH = 215.0, 22.0


def _choice(what: str, value, choices) -> None:
    if value not in choices:
        raise ValueError(f"{what} must be one of {', '.join(map(repr, choices))}, got {value!r}")


class ViewerState(FileMethods):
    """One viewer session's state; see the module docstring. Not thread-safe: use it from
    one thread (the UI's, or a script's); the background work reports through :meth:`poll`.
    Its files (scene file, sessions, pictures) are :class:`viewer.state_files.FileMethods`."""

    def __init__(self, scene: tracer.Scene, theme: str = "dark"):
        _choice("theme", theme, THEMES)
        self.theme = theme
        self.font_scale = 1.0
        self.line_scale = 1.0                    # ray and frame lines, thicker on a projector
        self.projector = False
        self.scene_only = False                  # the 3D pane fills the window
        self.panes = Panes()                     # how the panes are arranged (viewer.arrangement)
        self._before_projector = (theme, 1.0)
        self.scene: tracer.Scene | None = None
        self.initial_scene = scene               # what "Reset all" returns to
        self.history = History()
        self.pixel: tuple[int, int] | None = None
        self.traced: TracedTree | None = None    # the newest tree that arrived, with its scene
        self.primaries: Primaries | None = None  # the row / column rays that arrived last
        self.selected_ray: int | None = None     # indices into ``rays``
        self.hovered_ray: int | None = None
        self.visible = set(KINDS)
        self.min_weight = 0.0
        self.line_mode = "pixel"
        self.show_help = self.blackout = self.open_dialog = False
        self.dialog_path = str(scene.source) if scene.source else ""
        self.frame_shot: Path | None = None      # a frame PNG asked for; the window loop saves it
        self.message = ""                        # why the last change was not taken
        self._status = ("", 0.0)                 # what the last file operation did, and when
        self._angles = ((0.0, 0.0), None)        # (φ, θ) as entered, and the vpn they made
        self.geometry_revision = self.frame_revision = self.lines_revision = 0
        self.center, self.radius = np.zeros(3), 1.0    # the scene's bounding sphere, set by _take
        self.progressive = ProgressiveRenderer()
        self.orbit = OrbitCamera((0, 0, 0), 10, DEFAULT_YAW, DEFAULT_PITCH)
        self._requests = RayRequests(warm_up_after=self._ray_tree_kernel_may_load)
        self._files = FileJobs()
        self._watch = FileWatch()
        self._take(scene, remember=False, refit=True)

    def _ray_tree_kernel_may_load(self) -> bool:
        """The first image is up (its kernel loaded), or none is on its way (the worker asks
        from its own thread, maybe before the first image's job has been started), or a
        child process compiles the image kernel (tracer.compile_apart): this process's
        numba is free meanwhile, so the ray-tree kernel compiles beside it, on the other core."""
        p = self.progressive
        progress = p.progress
        return (p.image_generation > 0 or (progress.generation > 0 and progress.state not in ("starting", "running"))
                or compile_apart.compiling_apart())

    # ---- the scene and its edits --------------------------------------------------------

    def set_scene(self, scene: tracer.Scene, refit: bool = False) -> bool:
        """Show another scene (one undo step), checked as a scene file is (a refused one
        keeps the scene on show and says why in ``message``); ``refit`` also resets the
        observer's view. Returns whether it was taken."""
        try:
            checked(scene)
        except ValueError as error:
            self.message = str(error)
            return False
        self.message = ""
        self._take(scene, remember=True, refit=refit)
        return True

    def edit(self, make, gesture: str | None = None) -> bool:
        """Apply ``make(scene) -> scene`` (the functions of :mod:`viewer.edits`, which check
        the edited scene as the loader checks a file). A refused edit (SceneError,
        CameraError or another ValueError) keeps the last valid scene and leaves the
        loader's reason in ``message``.

        Edits with the same ``gesture`` (a slider's name) less than
        ``viewer.history.MERGE_SECONDS`` apart are one undo step: a dragged slider.
        Returns whether the edit was taken.
        """
        try:
            scene = make(self.scene)
        except ValueError as error:              # SceneError and CameraError are ValueErrors
            self.message = str(error)
            return False
        self.message = ""
        self._take(scene, remember=True, gesture=gesture)
        return True

    def set_camera(self, gesture: str | None = None, **changes) -> bool:
        """``vrp``, ``vpn``, ``up``, ``window``, ``eye``: up ∥ n is refused (slide 4)."""
        return self.edit(lambda s: with_camera(s, **changes), gesture)

    @property
    def angles(self) -> tuple[float, float]:
        """(φ, θ) of n in degrees, n = (sin φ cos θ, sin φ sin θ, cos φ) (slide 3): as they
        were entered while n is the one they made (θ = 240 stays 240), else from n with
        φ in [0, 180] and θ in [0, 360)."""
        entered, vpn = self._angles
        if vpn == self.scene.camera.vpn:
            return entered
        n = self.scene.camera.n
        return math.degrees(math.acos(max(-1.0, min(1.0, n[2])))), math.degrees(math.atan2(n[1], n[0])) % 360.0

    def set_angles(self, phi: float, theta: float, gesture: str | None = None) -> bool:
        """n from the angles φ, θ (degrees), checked as a file's ``angles = [φ, θ]`` is."""
        taken = self.set_camera(gesture, angles=(float(phi), float(theta)))
        if taken:
            self._angles = ((float(phi), float(theta)), self.scene.camera.vpn)
        return taken

    def set_light(self, k: int, gesture: str | None = None, **changes) -> bool:
        """``position``, ``intensity`` of light ``k``."""
        return self.edit(lambda s: with_light(s, k, **changes), gesture)

    def set_material(self, name: str, gesture: str | None = None, **changes) -> bool:
        """``color``, ``ka kd ks``, ``shininess``, ``kr kt``, ``ior`` of material ``name``."""
        return self.edit(lambda s: with_material(s, name, **changes), gesture)

    def set_render(self, gesture: str | None = None, **changes) -> bool:
        """``width``, ``height``, ``max_depth``, ``min_contribution``, ``samples_per_pixel``, ``sampler``..."""
        return self.edit(lambda s: with_settings(s, **changes), gesture)

    @property
    def can_undo(self) -> bool:
        return bool(self.history.undo_stack)

    @property
    def can_redo(self) -> bool:
        return bool(self.history.redo_stack)

    def undo(self) -> None:
        """Back one edit; a refusal's message goes (the fields show the scene on show)."""
        self.message = ""
        scene = self.history.undo(self.scene)
        if scene is not None:
            self._take(scene, remember=False)

    def redo(self) -> None:
        scene = self.history.redo(self.scene)
        if scene is not None:
            self.message = ""
            self._take(scene, remember=False)

    def reset_all(self) -> None:
        """Back to the scene as opened, the view reset, nothing selected, no message
        (one undo step)."""
        self.message = ""
        self._take(self.initial_scene, remember=True, refit=True)
        self.select_pixel(None)

    def _take(self, scene: tracer.Scene, remember: bool, refit: bool = False, gesture: str | None = None) -> None:
        previous = self.scene
        if remember and previous is not None:
            self.history.remember(previous, gesture)
        self.scene = scene
        # Edits keep the parts they do not touch (dataclasses.replace), so identity says
        # what changed: a render setting rebuilds no mesh, a camera edit only the frame.
        geometry = previous is None or any(
            getattr(previous, part) is not getattr(scene, part) for part in ("objects", "materials", "lights"))
        frame = geometry or previous.camera is not scene.camera or previous.image != scene.image
        if geometry:
            self.geometry_revision += 1
        if frame:
            self.frame_revision += 1
            radius = self.radius
            center, extent = scene_extent(scene)
            if np.isfinite(center).all() and np.isfinite(extent):   # else: too large to bound in floats
                self.center, self.radius = center, extent
            if radius != self.radius and self.traced is not None:
                self.lines_revision += 1                         # sky rays are drawn radius long
        if refit or previous is None or not self.orbit.near(self.center, self.radius):
            self.reset_view()                    # an undo that shrank the scene: show it whole again
        if self.pixel is not None:
            w, h = scene.image.width, scene.image.height
            self.pixel = (min(self.pixel[0], w - 1), min(self.pixel[1], h - 1))
        self.progressive.start(scene)
        self._ask_for_rays()
        if previous is None or scene.source != previous.source:
            self._watch.watch(scene.source)

    # ---- the selection ------------------------------------------------------------------

    @property
    def tree(self):
        """The ray tree on show (:class:`tracer.PixelTree`), or None; while ``tracing``, the
        previous one (``tree.pixel`` says whose)."""
        return self.traced.tree if self.traced is not None else None

    @property
    def rays(self) -> list:
        """The tree's rays in tree order: a ray's index is its tag everywhere."""
        return self.traced.rays if self.traced is not None else []

    @property
    def tree_scene(self) -> tracer.Scene | None:
        """The scene the tree on show was traced in (the formulas are filled in from it)."""
        return self.traced.scene if self.traced is not None else None

    @property
    def tracing(self) -> bool:
        """A tree or row of rays has been asked for and has not arrived yet."""
        return self._requests.pending

    def select_pixel(self, pixel: tuple[int, int] | None) -> None:
        """Select pixel (i, j) (column i, row j from the top), or none; its tree is traced
        on the worker and shows once a :meth:`poll` (each frame) or :meth:`wait_idle` takes it."""
        if pixel is not None:
            pixel = (int(pixel[0]), int(pixel[1]))
            w, h = self.scene.image.width, self.scene.image.height
            if not (0 <= pixel[0] < w and 0 <= pixel[1] < h):
                raise ValueError(f"pixel ({pixel[0]}, {pixel[1]}) is outside the {w}x{h} image")
        self._set_rays(None, None)
        if pixel == self.pixel:
            return
        self.pixel = pixel
        self._ask_for_rays()

    def step_pixel(self, direction: str) -> None:
        """Move the selection one pixel "left", "right", "up" or "down" (the arrow keys)."""
        if self.pixel is not None:
            self.select_pixel(step_pixel(*self.pixel, direction, self.scene.image.width, self.scene.image.height))

    def select_ray(self, index: int | None) -> None:
        """Pick ray ``index`` of ``rays`` (drawn thicker), or none."""
        self._set_rays(self._ray_index(index), self.hovered_ray)

    def hover_ray(self, index: int | None) -> None:
        """The ray under the mouse (drawn thicker than the selected one while hovered)."""
        self._set_rays(self.selected_ray, self._ray_index(index))

    def _ray_index(self, index):
        if index is not None and not 0 <= index < len(self.rays):
            raise ValueError(f"ray {index} is not in the tree: it has rays 0..{len(self.rays) - 1}")
        return index

    def _set_rays(self, selected, hovered) -> None:
        highlight = self.hovered_ray if self.hovered_ray is not None else self.selected_ray
        self.selected_ray, self.hovered_ray = selected, hovered
        if (hovered if hovered is not None else selected) != highlight:
            self.lines_revision += 1

    # ---- what is shown ------------------------------------------------------------------

    def set_visible(self, kind: str, on: bool) -> None:
        """Show or hide one kind of segment: primary, reflected, transmitted, shadow, normal."""
        _choice("kind", kind, KINDS)
        if (kind in self.visible) != bool(on):
            (self.visible.add if on else self.visible.discard)(kind)
            self.lines_revision += 1

    def set_min_weight(self, weight: float) -> bool:
        """Prune rays (with their subtrees) whose weight is below ``weight`` (a finite
        number >= 0; anything else is refused in ``message``)."""
        weight = float(weight)
        if not 0.0 <= weight < math.inf:
            self.message = f"min weight must be a finite number >= 0, got {weight}"
            return False
        if weight != self.min_weight:
            self.min_weight = weight
            self.lines_revision += 1
        return True

    def set_line_mode(self, mode: str) -> None:
        """Whose primary rays the 3D pane draws: the "pixel"'s, its "row"'s or its "column"'s."""
        _choice("line mode", mode, LINE_MODES)
        if mode != self.line_mode:
            self.line_mode = mode
            self.lines_revision += 1
            self._ask_for_primaries()

    def set_theme(self, theme: str) -> None:
        """"dark" or "light" (for a projector): every colour of the frame and the rays changes."""
        _choice("theme", theme, THEMES)
        if theme != self.theme:
            self.theme = theme
            self.frame_revision += 1
            self.lines_revision += 1

    def larger_text(self) -> None:
        self.font_scale = min(FONT_SCALES[1], self.font_scale * TEXT_STEP)

    def smaller_text(self) -> None:
        self.font_scale = max(FONT_SCALES[0], self.font_scale / TEXT_STEP)

    def set_projector(self, on: bool) -> None:
        """Projector mode, one switch for a lecture hall: the light theme, text 1.5 times as
        large and lines twice as thick; off gives back the theme and text size it found."""
        if on == self.projector:
            return
        if on:
            self._before_projector = (self.theme, self.font_scale)
            self.set_theme("light")
            self.font_scale = max(self.font_scale, PROJECTOR_TEXT)
        else:
            theme, self.font_scale = self._before_projector
            self.set_theme(theme)
        self.projector, self.line_scale = on, PROJECTOR_LINES if on else 1.0
        self.frame_revision += 1
        self.lines_revision += 1

    def toggle_scene_only(self) -> None:
        """The 3D pane alone, filling the window (the other panes come back with the same key)."""
        self.scene_only = not self.scene_only

    def toggle_help(self) -> None:
        self.show_help = not self.show_help

    def toggle_blackout(self) -> None:
        """Blank the whole frame (the class looks at the board)."""
        self.blackout = not self.blackout

    def escape(self) -> None:
        """Esc: close the help if it is open, else clear the selection."""
        if self.show_help:
            self.show_help = False
        else:
            self.select_pixel(None)

    def ray_lines(self) -> LineSet:
        """The segments of the tree on show, and of the row or column of primary rays."""
        parts = []
        if self.traced is not None:
            highlight = self.hovered_ray if self.hovered_ray is not None else self.selected_ray
            if self.traced.segments.extent != self.radius:     # the scene's bounds moved since it was traced
                self.traced = dataclasses.replace(
                    self.traced, segments=tree_segments(self.traced.tree, self.traced.scene, self.radius))
            parts.append(self.traced.segments.lines(self.theme, frozenset(self.visible), self.min_weight, highlight))
        p = self.primaries
        if self.pixel is not None and p is not None and p.key[0] == self.line_mode:
            colour = RAY_COLOURS[self.theme]["primary"]
            parts.append(LineSet.of(p.starts, p.ends, (*colour[:3], 0.6), "primary-row", SOLID, 1.0))
        return LineSet.join(parts)

    # ---- the observer's camera (the 3D pane) --------------------------------------------

    def reset_view(self) -> None:
        """The starting view (R): from behind the eye and above, framing the objects, the
        eye and the window (the lights may lie outside: their markers and shadow rays lead
        to them)."""
        center, radius = scene_extent(self.scene, lights=False)
        if not (np.isfinite(center).all() and np.isfinite(radius)):
            center, radius = self.center, self.radius            # too large to bound in floats
        self.orbit = OrbitCamera(center, 1.0, DEFAULT_YAW, DEFAULT_PITCH, up=(0.0, 1.0, 0.0))
        self.orbit.fit(center, 0.8 * radius)

    def view_from_eye(self) -> None:
        """Put the observer at the lecture's eye, looking through the window's centre."""
        self.orbit = view_from_eye(self.scene.camera)
        self._keep_view()

    def rotate_view(self, dx: float, dy: float) -> None:
        """Orbit as a mouse drag by (dx, dy) pixels would."""
        self.orbit.rotate(dx, dy)
        self._keep_view()

    def pan_view(self, dx: float, dy: float, pane_height: float) -> None:
        self.orbit.pan(dx, dy, pane_height)
        self._keep_view()

    def zoom_view(self, steps: float) -> None:
        """Scroll ``steps`` notches in (> 0) or out, within the bounds that keep the scene in view."""
        self.orbit.zoom(steps)
        self._keep_view()

    def _keep_view(self) -> None:
        """Bounded navigation (viewer.orbit.OrbitCamera.keep_near); a camera gone
        non-finite is reset."""
        if not self.orbit.keep_near(self.center, self.radius):
            self.reset_view()

    # ---- background work ----------------------------------------------------------------

    def _ask_for_rays(self) -> None:
        """Ask the worker for the selected pixel's tree (a newer request replaces an older)."""
        if self.pixel is None:
            self._requests.forget("tree")
            self._requests.forget("primaries")
            if self.traced is not None:
                self.traced = None
                self.lines_revision += 1
            return
        self._requests.ask_tree(self.scene, self.pixel, self.radius)
        self._ask_for_primaries()

    def _ask_for_primaries(self) -> None:
        if self.pixel is None or self.line_mode == "pixel":
            self._requests.forget("primaries")
            return
        key = primaries_key(self.pixel, self.line_mode)
        p = self.primaries
        if p is not None and p.scene is self.scene and p.key == key:
            self._requests.forget("primaries")       # what is on show is what is wanted
        else:
            self._requests.ask_primaries(self.scene, self.pixel, self.line_mode, self.radius, key)

    @property
    def dropped(self) -> int:
        """Answers of the worker thrown away because a newer request superseded them."""
        return self._requests.dropped

    def poll(self) -> None:
        """Take what the background finished (trees, rays, files opened or saved) and look
        at the scene file; the frame calls this first, and it never waits."""
        self._apply_results()
        if self._watch.due() and self._watch.changed():
            self.ask_open(self._watch.path)          # read on the file worker: a big scene too

    def _apply_results(self) -> None:
        for result in self._files.take():
            self._apply_file(result)
        for result in self._requests.take():
            if result.error is not None:
                self.message = f"tracing failed: {result.error}"
            elif result.kind == "tree":
                self.traced = result.value
                n = len(self.traced.rays)
                keep = [k if k is not None and k < n else None for k in (self.selected_ray, self.hovered_ray)]
                self.selected_ray, self.hovered_ray = keep
                self.lines_revision += 1
            else:
                self.primaries = result.value
                self.lines_revision += 1

    @property
    def busy(self) -> bool:
        """Something asked for is still on its way: a tree, rays, a file."""
        return self.tracing or self._files.pending

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until the trees, rays and files asked for have arrived and are applied
        (for scripts, tests and snapshots); False if ``timeout`` seconds ran out first."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            done = self._files.wait_idle(left) and self._requests.wait_idle(left)
            self._apply_results()                    # an opened session asks for its pixel's tree
            if not self.busy or not done:
                return done and not self.busy

    def wait_image(self, timeout: float | None = None) -> bool:
        """Block until the image is fully traced; False if ``timeout`` ran out first."""
        return self.progressive.wait(timeout)

    def close(self) -> None:
        """Stop the background threads; safe to call twice."""
        self._files.close()
        self._requests.close()
        self.progressive.close()

    def show_open_dialog(self, on: bool = True) -> None:
        self.open_dialog = on

    def set_dialog_path(self, text: str) -> None:
        self.dialog_path = text
