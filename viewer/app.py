"""The viewer: the 3D scene pane beside the progressively filling image, and the ray tree
of the selected pixel (shown in 3D, as the lecture's tree diagram, and number by number).

One :class:`Viewer` draws a whole frame through :meth:`Viewer.frame` into any
framebuffer: the GLFW window (``raytree view``) or an EGL one (``raytree snapshot``).
The tracer does the work; this module only shows what it returns.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from pathlib import Path

import moderngl
from imgui_bundle import imgui

import tracer
from tracer.camera import CameraError
from tracer.loader import SceneError
from tracer.output import to_8bit
from viewer import panels
from viewer.geometry import scene_extent
from viewer.gl.scene_renderer import SceneRenderer
from viewer.lines import LineSet
from viewer.orbit import OrbitCamera, view_from_eye
from viewer.overlay import frame_lines, lights_and_eye, numbered, tree_lines
from viewer.picking import fit_image, pane_to_pixel, pixel_to_pane, step_pixel
from tracer.progressive import ProgressiveRenderer
from viewer.style import BACKGROUND

MENU_HEIGHT = 22.0   # points
# The observer starts behind and to the left of the lecture's eye, above it (slide 1's view).
DEFAULT_YAW, DEFAULT_PITCH = 215.0, 22.0
EDIT_MERGE_SECONDS = 0.4    # edits closer than this (a dragged slider) are one undo step
UNDO_LIMIT = 200


@dataclasses.dataclass
class Layout:
    """Pane rectangles in points: (x, y, width, height), y down from the top."""
    scene: tuple
    image: tuple
    controls: tuple
    inspector: tuple
    diagram: tuple


def layout_for(width: float, height: float) -> Layout:
    """3D pane and image pane side by side on top, panels below and on the right."""
    top = MENU_HEIGHT
    side = max(300.0, 0.25 * width)
    main = width - side
    upper = max(200.0, 0.62 * (height - top))
    lower = height - top - upper
    half = main / 2
    return Layout(scene=(0, top, half, upper), image=(half, top, main - half, upper),
                  controls=(main, top, side, height - top),
                  inspector=(0, top + upper, half, lower), diagram=(half, top + upper, main - half, lower))


def _load_ray_tree_kernel() -> None:
    tiny = tracer.parse_scene({"image": {"width": 2, "height": 2}}, "warm-up")
    tracer.trace_pixel(tiny, 0, 0)


class Viewer:
    """State of one viewer session and the frame function that draws it."""

    def __init__(self, scene: tracer.Scene, theme: str = "dark"):
        self.theme = theme
        self.font_scale = 1.0
        self.show = {"primary", "reflected", "transmitted", "shadow", "normal"}
        self.min_weight = 0.0
        self.pixel: tuple[int, int] | None = None
        self.tree = None
        self.rays: list = []
        self.hovered: int | None = None
        self.selected_ray: int | None = None
        self.line_mode = "pixel"            # "pixel" | "row" | "column": which primary rays to draw
        self.message = ""                    # why the last edit was not taken, shown in the panel
        self.status = ""
        self.show_help = False
        self.frame_shot: Path | None = None      # asked for by the menu; the window loop saves it
        self.open_dialog = False
        self.open_path = str(scene.source) if scene.source else ""
        self.blackout = False
        self.undo_stack: list[tracer.Scene] = []
        self.redo_stack: list[tracer.Scene] = []
        self._last_edit = -1e9
        self._row_rays = (None, None)            # (key, LineSet) of the row / column mode
        self.progressive = ProgressiveRenderer()
        self.orbit = OrbitCamera(target=(0, 0, 0), distance=10, yaw_deg=DEFAULT_YAW, pitch_deg=DEFAULT_PITCH)
        self._ctx = None
        self._image_version = -1
        self._geometry_dirty = self._frame_dirty = True
        self._watch = None
        self.scene = None
        self.initial_scene = scene                # what "Reset all" returns to
        self.set_scene(scene, remember=False, refit=True)
        # The first click would otherwise load (on a new machine: compile) the ray-tree kernel.
        # It is not a parallel kernel, so loading it beside the image worker is safe.
        threading.Thread(target=_load_ray_tree_kernel, name="raytree-warm-up", daemon=True).start()

    # ---- state changes -------------------------------------------------------------------

    def set_scene(self, scene: tracer.Scene, remember: bool = True, refit: bool = False) -> None:
        """Take a new scene (or an edit of this one): restart the image, retrace the pixel."""
        previous = self.scene
        if remember and previous is not None:
            self.undo_stack = self.undo_stack[-(UNDO_LIMIT - 1):] + [previous]
            self.redo_stack.clear()
        self.scene = scene
        # Edits keep the parts they do not touch (dataclasses.replace), so identity says
        # what changed: a render setting rebuilds no mesh, a camera edit only the frame.
        self._geometry_dirty |= previous is None or any(
            getattr(previous, part) is not getattr(scene, part) for part in ("objects", "materials", "lights"))
        self._frame_dirty |= self._geometry_dirty or previous.camera is not scene.camera \
            or previous.image != scene.image
        if self._frame_dirty:                   # bounding the objects builds their meshes
            self.center, self.radius = scene_extent(scene)
        if refit:
            self.reset_view()
        if self.pixel is not None:
            w, h = scene.image.width, scene.image.height
            self.pixel = (min(self.pixel[0], w - 1), min(self.pixel[1], h - 1))
        self.progressive.start(scene)
        self._image_version = -1
        self._retrace()
        self._watch_file()

    def edit(self, make) -> None:
        """Apply ``make(scene) -> scene``; a refused edit keeps the last valid scene and says why.

        Edits less than EDIT_MERGE_SECONDS apart (a slider being dragged) make one undo step.
        """
        try:
            scene = make(self.scene)
            now = time.monotonic()
            merge = now - self._last_edit < EDIT_MERGE_SECONDS and bool(self.undo_stack)
            self.set_scene(scene, remember=not merge)
            self._last_edit = now
            self.message = ""
        except (CameraError, SceneError, ValueError) as error:
            self.message = str(error)

    def undo(self) -> None:
        if self.undo_stack:
            self.redo_stack.append(self.scene)
            self.set_scene(self.undo_stack.pop(), remember=False)

    def redo(self) -> None:
        if self.redo_stack:
            self.undo_stack.append(self.scene)
            self.set_scene(self.redo_stack.pop(), remember=False)

    def select_pixel(self, pixel) -> None:
        self.pixel = pixel
        self.selected_ray = None
        self._retrace()

    def _retrace(self) -> None:
        if self.pixel is None:
            self.tree, self.rays = None, []
        else:
            self.tree = tracer.trace_pixel(self.scene, *self.pixel)
            self.rays = numbered(self.tree)
        self._lines_dirty = True

    def _watch_file(self) -> None:
        source = self.scene.source
        self._watch = (source, source.stat().st_mtime) if source and source.exists() else None
        self._watch_checked = time.monotonic()

    def reload_if_changed(self) -> None:
        """Reload the scene file when it changed on disk (checked twice a second)."""
        if self._watch is None or time.monotonic() - self._watch_checked < 0.5:
            return
        self._watch_checked = time.monotonic()
        source, mtime = self._watch
        try:
            if source.stat().st_mtime != mtime:
                self.open_scene(source)
        except OSError:
            pass

    def open_scene(self, path) -> None:
        try:
            self.initial_scene = tracer.load_scene(path)
            self.set_scene(self.initial_scene, refit=True)
            self.message = ""
            self.status = f"opened {path}"
        except SceneError as error:
            self.message = str(error)
            self._watch = (Path(path), Path(path).stat().st_mtime) if Path(path).exists() else None

    def reset_view(self) -> None:
        """The starting view: from behind the eye and above, framing the objects, the eye and
        the window (the lights may lie outside: their markers and shadow rays lead to them)."""
        center, radius = scene_extent(self.scene, lights=False)
        self.orbit = OrbitCamera(center, 1.0, DEFAULT_YAW, DEFAULT_PITCH, up=(0.0, 1.0, 0.0))
        self.orbit.fit(center, 0.8 * radius)

    def view_from_eye(self) -> None:
        """Put the observer at the lecture's eye, looking through the window's centre."""
        self.orbit = view_from_eye(self.scene.camera)

    def frame_interval(self) -> float:
        """Seconds until the next frame is worth drawing unprompted: 20 frames/s while the
        image fills in, 4 frames/s when nothing moves; input wakes the loop at once. On a
        CPU-rendered display the frames share the cores with the tracer, so drawing more
        would only slow it."""
        busy = not self.progressive.progress.done or self.progressive.version != self._image_version
        return 1 / 20 if busy else 0.25

    def close(self) -> None:
        self.progressive.close()
        if self._ctx is not None:
            self.renderer.release()
            self._ctx = None

    # ---- the frame -----------------------------------------------------------------------

    def frame(self, ctx: moderngl.Context, fbo: moderngl.Framebuffer, width: int, height: int):
        """Draw one whole frame: the 3D pane with GL, then every ImGui panel on top."""
        if ctx is not self._ctx:
            self._ctx = ctx
            self.renderer = SceneRenderer(ctx)
            self._geometry_dirty = self._frame_dirty = self._lines_dirty = True
        io = imgui.get_io()
        scale = io.display_framebuffer_scale.x or 1.0
        imgui.get_style().font_scale_main = self.font_scale
        self.reload_if_changed()
        fbo.clear(*BACKGROUND[self.theme])
        if self.blackout:
            return self._keys()
        self.layout = layout_for(io.display_size.x, io.display_size.y)
        self._upload_image()
        self._draw_scene(width, height, scale)
        panels.menu_bar(self)
        self._scene_pane()
        self._image_pane()
        panels.controls(self, self.layout.controls)
        panels.inspector(self, self.layout.inspector)
        panels.diagram(self, self.layout.diagram)
        if self.show_help:
            panels.help_window(self)
        panels.open_dialog(self)
        return self._keys()

    def _upload_image(self) -> None:
        version = self.progressive.version
        if version == self._image_version:
            return
        image = self.progressive.image
        if image.size == 0:              # nothing traced yet
            return
        self._image_version = version
        rgb = to_8bit(image, self.scene.render.gamma)
        self.renderer.set_window_image(rgb, self.scene.camera.window_corners_world())

    def _draw_scene(self, width: int, height: int, scale: float) -> None:
        if self._geometry_dirty:
            self.renderer.set_scene(self.scene)
            self._geometry_dirty = False
        if self._frame_dirty:
            frame, self.frame_labels = frame_lines(self.scene, self.radius, self.theme)
            self.renderer.set_lines("frame", frame)
            positions, colors, self.marker_labels = lights_and_eye(self.scene, self.theme)
            self.renderer.set_points("markers", positions, colors, 10.0)
            self._frame_dirty = False
        if self._lines_dirty:
            self.renderer.set_lines("rays", self.ray_lines(), see_through=True)
            self._lines_dirty = False
        x, y, w, h = self.layout.scene
        viewport = (int(x * scale), int(height - (y + h) * scale), int(w * scale), int(h * scale))
        self.view, self.proj = self.orbit.view_matrix(), self.orbit.projection_matrix(w / max(h, 1), 0.01 * self.radius, 50 * self.radius)
        self.renderer.draw(viewport, self.view, self.proj, BACKGROUND[self.theme])

    def ray_lines(self) -> LineSet:
        """The segments of the selected pixel's tree, or of a whole row or column of primary rays."""
        parts = []
        if self.tree is not None:
            parts.append(tree_lines(self.tree, self.scene, self.radius, self.theme, frozenset(self.show),
                                    self.min_weight, self.hovered if self.hovered is not None else self.selected_ray))
        if self.pixel is not None and self.line_mode != "pixel":
            key = (id(self.scene), self.pixel, self.line_mode, self.theme)
            if self._row_rays[0] != key:                 # hovering must not re-trace 64 pixels
                self._row_rays = (key, panels.row_or_column_rays(self))
            parts.append(self._row_rays[1])
        return LineSet.join(parts)

    def _scene_pane(self) -> None:
        x, y, w, h = self.layout.scene
        flags = (imgui.WindowFlags_.no_background | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_move
                 | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_bring_to_front_on_focus)
        imgui.set_next_window_pos((x, y))
        imgui.set_next_window_size((w, h))
        imgui.begin("3D scene", None, flags)
        imgui.set_cursor_pos((0, 0))
        imgui.invisible_button("orbit", (w, h), imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right)
        io = imgui.get_io()
        if imgui.is_item_active():
            dx, dy = io.mouse_delta.x, io.mouse_delta.y
            if imgui.is_mouse_down(imgui.MouseButton_.left):
                self.orbit.rotate(dx, dy)
            elif imgui.is_mouse_down(imgui.MouseButton_.right):
                self.orbit.pan(dx, dy, max(h, 1))
        if imgui.is_item_hovered() and io.mouse_wheel:
            self.orbit.zoom(io.mouse_wheel)
        panels.scene_labels(self, (x, y, w, h))
        imgui.set_cursor_pos((8, 6))
        imgui.text_disabled("3D scene: drag to orbit, right-drag to pan, wheel to zoom; V: view from the eye")
        imgui.end()

    def _image_pane(self) -> None:
        x, y, w, h = self.layout.image
        imgui.set_next_window_pos((x, y))
        imgui.set_next_window_size((w, h))
        imgui.begin("Image (slides 11-13)", None, imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize
                    | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_scrollbar)
        progress = self.progressive.progress
        avail = imgui.get_content_region_avail()
        bar = imgui.get_frame_height() * 2.2
        origin = imgui.get_cursor_screen_pos()
        pane = (avail.x, max(avail.y - bar, 1))
        W, H = self.scene.image.width, self.scene.image.height
        x0, y0, s = fit_image(pane[0], pane[1], W, H)
        texture = self.renderer.window_texture if self._ctx is not None else None
        if texture is not None:
            imgui.set_cursor_screen_pos((origin.x + x0, origin.y + y0))
            imgui.image(imgui.ImTextureRef(texture.glo), (W * s, H * s))   # row 0 at the top
            if imgui.is_item_hovered():
                mouse = imgui.get_mouse_pos()
                hit = pane_to_pixel(mouse.x, mouse.y, (origin.x, origin.y), pane, (W, H))
                if hit is not None:
                    imgui.set_tooltip(f"pixel ({hit[0]}, {hit[1]}): click to inspect its ray tree")
                    if imgui.is_mouse_clicked(imgui.MouseButton_.left):
                        self.select_pixel(hit)
        if self.pixel is not None:
            cx, cy = pixel_to_pane(*self.pixel, (origin.x, origin.y), pane, (W, H))
            half = max(s / 2, 3.0)
            imgui.get_window_draw_list().add_rect((cx - half, cy - half), (cx + half, cy + half),
                                                  imgui.color_convert_float4_to_u32(imgui.ImVec4(1, 0.2, 0.6, 1)), 0.0, 2.0)
        imgui.set_cursor_screen_pos((origin.x, origin.y + pane[1] + 4))
        panels.progress_line(self, progress)
        imgui.end()

    def _keys(self):
        """Keyboard: classroom shortcuts (see the help window, '?')."""
        io = imgui.get_io()
        if io.want_text_input:
            return None
        ctrl = io.key_ctrl
        pressed = imgui.is_key_pressed
        if ctrl and pressed(imgui.Key.z):
            self.undo()
        elif ctrl and pressed(imgui.Key.y):
            self.redo()
        elif ctrl and (pressed(imgui.Key.equal) or pressed(imgui.Key.keypad_add)):
            self.font_scale = min(3.0, self.font_scale * 1.15)
        elif ctrl and (pressed(imgui.Key.minus) or pressed(imgui.Key.keypad_subtract)):
            self.font_scale = max(0.6, self.font_scale / 1.15)
        elif ctrl and pressed(imgui.Key.s):
            panels.save_session_now(self)
        elif ctrl and pressed(imgui.Key.o):
            self.open_dialog = True
        elif ctrl and pressed(imgui.Key.q):
            return "quit"
        elif not ctrl:
            if pressed(imgui.Key.b):
                self.blackout = not self.blackout
            elif pressed(imgui.Key.slash) and io.key_shift or pressed(imgui.Key.f1):
                self.show_help = not self.show_help
            elif pressed(imgui.Key.v):
                self.view_from_eye()
            elif pressed(imgui.Key.r):
                self.reset_view()
            elif pressed(imgui.Key.f):
                return "fullscreen"
            elif pressed(imgui.Key.escape):
                if self.show_help:
                    self.show_help = False
                else:
                    self.select_pixel(None)
            elif self.pixel is not None:
                for key, name in ((imgui.Key.left_arrow, "left"), (imgui.Key.right_arrow, "right"),
                                  (imgui.Key.up_arrow, "up"), (imgui.Key.down_arrow, "down")):
                    if pressed(key):
                        self.select_pixel(step_pixel(*self.pixel, name, self.scene.image.width, self.scene.image.height))
        return None
