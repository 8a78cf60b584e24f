"""The viewer's frame: the 3D scene pane beside the progressively filling image, and the
ray tree of the selected pixel (in 3D, as the lecture's tree diagram, number by number).

A :class:`Viewer` draws what a :class:`viewer.state.ViewerState` holds, one whole frame
per :meth:`Viewer.frame`, into any framebuffer: the GLFW window (``raytree view``) or an
EGL one (``raytree snapshot``). It changes nothing but what it has drawn: the panels and
the keys change the state through its public methods. What the 3D pane shows is computed
by :mod:`viewer.scene_pane`, with no GL, so a snapshot can record it as numbers.

For snapshots it can leave out what depends on the clock (``timing=False``), draw one
pane alone over the whole frame (``pane``), and show one ray of the inspector open (``expand``).
"""

from __future__ import annotations

import dataclasses

import moderngl
from imgui_bundle import imgui

from tracer.output import to_8bit
from viewer import lesson_panel, menus, panels, tree_panels
from viewer.gl.scene_renderer import SceneRenderer
from viewer.picking import fit_image, pane_to_pixel, pixel_to_pane
from viewer.scene_pane import frame_layer, marker_layer, matrices, shown_labels
from viewer.state import ViewerState
from viewer.style import BACKGROUND

MENU_HEIGHT = 22.0   # points
ARROWS = ((imgui.Key.left_arrow, "left"), (imgui.Key.right_arrow, "right"),
          (imgui.Key.up_arrow, "up"), (imgui.Key.down_arrow, "down"))
ANY_POPUP = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
#: The panes one can draw alone over the whole frame (``raytree snapshot --pane``).
PANES = ("scene", "image", "tree", "inspector", "lesson")


@dataclasses.dataclass
class Layout:
    """Pane rectangles in points: (x, y, width, height), y down from the top."""
    scene: tuple
    image: tuple
    controls: tuple
    inspector: tuple
    diagram: tuple


def layout_for(width: float, height: float, text_scale: float = 1.0, scene_only: bool = False) -> Layout:
    """3D pane and image pane side by side on top, panels below and on the right; the
    panels on the right widen with the text (up to 45% of the window), so larger text is
    not cut off. ``scene_only``: the 3D pane fills the window under the menu bar."""
    top = MENU_HEIGHT * text_scale
    if scene_only:
        gone = (width, top, 0.0, 0.0)
        return Layout(scene=(0, top, width, height - top), image=gone, controls=gone, inspector=gone, diagram=gone)
    side = min(max(300.0, 0.25 * width) * text_scale, 0.45 * width)
    main = width - side
    upper = max(200.0, 0.62 * (height - top))
    lower = height - top - upper
    half = main / 2
    return Layout(scene=(0, top, half, upper), image=(half, top, main - half, upper),
                  controls=(main, top, side, height - top),
                  inspector=(0, top + upper, half, lower), diagram=(half, top + upper, main - half, lower))


def pane_layout(pane: str, width: float, height: float) -> Layout:
    """One pane over the whole frame, no menu bar; the others get no room (the lesson
    panel takes the controls' place)."""
    field = {"scene": "scene", "image": "image", "tree": "diagram", "inspector": "inspector", "lesson": "controls"}
    rects = dict.fromkeys(("scene", "image", "controls", "inspector", "diagram"), (0, 0, 0, 0))
    rects[field[pane]] = (0, 0, width, height)
    return Layout(**rects)


class Viewer:
    """Draws ``state``: owns the GL side (a :class:`SceneRenderer` per GL context) and
    remembers which revision of each part of the state it last drew."""

    def __init__(self, state: ViewerState, lesson=None, *, timing: bool = True, pane: str | None = None,
                 expand: int | None = None):
        if pane is not None and (pane not in PANES or (pane == "lesson" and lesson is None)):
            shown = PANES if lesson is not None else PANES[:-1]
            raise ValueError(f"pane must be one of {', '.join(shown)}, got {pane!r}")
        self.state = state
        self.lesson = lesson                     # lessons: a lessons.runner.LessonRun, or None
        self.timing = timing                     # False (snapshots): no rays per second, no seconds left
        self.pane = pane                         # None: the whole frame; else that pane alone
        self.expand = expand                     # snapshots: this ray of the inspector is shown open
        self.markdown = lesson_panel.Markdown() if lesson is not None else None
        self._ctx = None
        self.renderer: SceneRenderer | None = None
        self._drawn: dict[str, object] = {}      # part -> the state's revision drawn last
        self.frame_labels, self.marker_labels = [], []
        self.menu_was_open = False               # a menu or dialog was open as this frame began
        self.shot_due = False                    # this frame is the one "Save frame as PNG" asked for

    def frame_interval(self) -> float:
        """Seconds until the next frame is worth drawing unprompted: 20 frames/s while the
        image fills in or a tree is being traced, 4 frames/s when nothing moves; input wakes
        the loop at once. On a CPU-rendered display the frames share the cores with the
        tracer, so drawing more would only slow it."""
        job = self.state.progressive
        busy = not job.progress.done or job.version != self._drawn.get("image") or self.state.busy
        if self.lesson is not None and self.lesson.animating:       # lessons: animate at frame rate
            return 1 / 30
        return 1 / 20 if busy else 0.25

    def close(self) -> None:
        """Release the GL objects (the state is its owner's to close)."""
        if self.markdown is not None:                # lessons: rich_md's textures, while GL lives
            self.markdown.close()
        if self.renderer is not None:
            self.renderer.release()
            self.renderer, self._ctx = None, None

    # ---- the frame -----------------------------------------------------------------------

    def frame(self, ctx: moderngl.Context, fbo: moderngl.Framebuffer, width: int, height: int):
        """Draw one whole frame: the 3D pane with GL, then every ImGui panel on top.
        Returns "quit" or "fullscreen" when a key asked for it. ``shot_due`` says whether
        the window loop should read this frame for "Save frame as PNG": the first frame
        after the request that began with no menu open (so no menu is in the picture)."""
        state = self.state
        self.menu_was_open = imgui.is_popup_open("", ANY_POPUP)
        self.shot_due = state.frame_shot is not None and not self.menu_was_open
        if ctx is not self._ctx:                     # a new context: everything is drawn anew
            self._ctx, self.renderer, self._drawn = ctx, SceneRenderer(ctx), {}
        state.poll()                                 # trees traced meanwhile, a changed file
        if self.lesson is not None:                  # lessons: animation, ray highlight, live task check
            self.lesson.advance(imgui.get_io().delta_time)
        if self._drawn.get("theme") != state.theme:
            (imgui.style_colors_light if state.theme == "light" else imgui.style_colors_dark)()
            self._drawn["theme"] = state.theme
        io = imgui.get_io()
        scale = io.display_framebuffer_scale.x or 1.0
        imgui.get_style().font_scale_main = state.font_scale
        fbo.clear(*BACKGROUND[state.theme])
        if state.blackout:
            return self._keys()
        size = io.display_size.x, io.display_size.y
        self.layout = (layout_for(*size, state.font_scale, state.scene_only) if self.pane is None
                       else pane_layout(self.pane, *size))
        if self.pane is not None:
            shows = {self.pane}
        else:                                        # key 3: the 3D pane alone
            shows = {"scene"} if state.scene_only else {"scene", "image", "tree", "inspector"}
        self._upload_image()
        if "scene" in shows:
            self._draw_scene(height, scale)
        if self.pane is None:
            menus.menu_bar(state)
        if "scene" in shows:
            self._scene_pane()
        if self.pane is None and state.scene_only:
            menus.open_dialog(state)
            return self._keys()
        if "image" in shows:
            self._image_pane()
        controls = self.layout.controls
        if self.pane == "lesson":
            lesson_panel.panel(self.lesson, controls, self.markdown)
        elif self.pane is None:
            if self.lesson is not None:              # lessons: the lesson panel above the controls
                lesson_rect, controls = lesson_panel.split(controls)
                lesson_panel.panel(self.lesson, lesson_rect, self.markdown)
            panels.controls(state, controls)
        if "inspector" in shows:
            tree_panels.inspector(state, self.layout.inspector, self.expand)
        if "tree" in shows:
            tree_panels.diagram(state, self.layout.diagram)
        if state.show_help:
            menus.help_window()
        menus.open_dialog(state)
        return self._keys()

    def _changed(self, part: str, revision) -> bool:
        """Whether ``part`` is at another revision than drawn last (and remember it is drawn)."""
        if self._drawn.get(part) == revision:
            return False
        self._drawn[part] = revision
        return True

    def _upload_image(self) -> None:
        job = self.state.progressive
        image = job.image
        if image.size == 0 or not self._changed("image", job.version):    # nothing traced yet, or shown
            return
        scene = self.state.scene
        self.renderer.set_window_image(to_8bit(image, scene.render.gamma), scene.camera.window_corners_world())

    def _draw_scene(self, height: int, scale: float) -> None:
        state, renderer = self.state, self.renderer
        if self._changed("geometry", state.geometry_revision):
            renderer.set_scene(state.scene)
        lesson = self.lesson
        if self._changed("frame", (state.frame_revision, lesson.revision if lesson else 0)):
            frame, self.frame_labels = frame_layer(state, lesson)   # lessons: less what a step hides
            renderer.set_lines("frame", frame.scaled(state.line_scale))
            positions, colors, self.marker_labels = marker_layer(state)
            renderer.set_points("markers", positions, colors, 10.0)
        if self._changed("lines", state.lines_revision):
            renderer.set_lines("rays", state.ray_lines().scaled(state.line_scale), see_through=True)
        if lesson is not None and self._changed("lesson", (lesson.revision, id(state.traced), state.theme)):
            renderer.set_lines("lesson", lesson_panel.lines(lesson, state.theme), see_through=True)   # lessons
        x, y, w, h = self.layout.scene
        viewport = (int(x * scale), int(height - (y + h) * scale), int(w * scale), int(h * scale))
        self.view, self.proj = matrices(state, self.layout.scene)
        # Line widths are in points, as ImGui's are: a HiDPI (or --scale) frame draws them thicker.
        renderer.draw(viewport, self.view, self.proj, BACKGROUND[state.theme], width_scale=scale)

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
                self.state.rotate_view(dx, dy)
            elif imgui.is_mouse_down(imgui.MouseButton_.right):
                self.state.pan_view(dx, dy, max(h, 1))
        if imgui.is_item_hovered() and io.mouse_wheel:
            self.state.zoom_view(io.mouse_wheel)
        labels = shown_labels(self.frame_labels + self.marker_labels, self.lesson)   # a lesson may hide them
        tree_panels.scene_labels(self.state, labels, self.view, self.proj, (x, y, w, h))
        if self.lesson is not None:                  # lessons: the step's labels and pointers
            lesson_panel.annotations(self.lesson, self.view, self.proj, (x, y, w, h))
        if self.pane is None:                        # alone (a slide), the pane needs no how-to
            imgui.set_cursor_pos((8, 6))
            imgui.push_text_wrap_pos(w - 8)          # wraps in a narrow pane or with large text
            imgui.text_disabled("3D scene: drag to orbit, right-drag to pan, wheel to zoom; V: view from the eye")
            imgui.pop_text_wrap_pos()
        imgui.end()

    def _image_pane(self) -> None:
        state = self.state
        x, y, w, h = self.layout.image
        imgui.set_next_window_pos((x, y))
        imgui.set_next_window_size((w, h))
        imgui.begin("Image (slides 11-13)", None, imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize
                    | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_scrollbar)
        avail = imgui.get_content_region_avail()
        # room under the image: the progress bar and two lines (the pixel's line may wrap)
        bar = imgui.get_frame_height() + 2.2 * imgui.get_text_line_height_with_spacing()
        origin = imgui.get_cursor_screen_pos()
        pane = (avail.x, max(avail.y - bar, 1))
        W, H = state.scene.image.width, state.scene.image.height
        x0, y0, s = fit_image(pane[0], pane[1], W, H)
        texture = self.renderer.window_texture
        if texture is not None:
            imgui.set_cursor_screen_pos((origin.x + x0, origin.y + y0))
            imgui.image(imgui.ImTextureRef(texture.glo), (W * s, H * s))   # row 0 at the top
            if imgui.is_item_hovered():
                mouse = imgui.get_mouse_pos()
                hit = pane_to_pixel(mouse.x, mouse.y, (origin.x, origin.y), pane, (W, H))
                if hit is not None:
                    imgui.set_tooltip(f"pixel ({hit[0]}, {hit[1]}): click to inspect its ray tree")
                    if imgui.is_mouse_clicked(imgui.MouseButton_.left):
                        state.select_pixel(hit)
        if state.pixel is not None:
            cx, cy = pixel_to_pane(*state.pixel, (origin.x, origin.y), pane, (W, H))
            half = max(s / 2, 3.0)
            imgui.get_window_draw_list().add_rect((cx - half, cy - half), (cx + half, cy + half),
                                                  imgui.color_convert_float4_to_u32(imgui.ImVec4(1, 0.2, 0.6, 1)), 0.0, 2.0)
        imgui.set_cursor_screen_pos((origin.x, origin.y + pane[1] + 4))
        panels.progress_line(state, self.timing)
        imgui.end()

    def _keys(self):
        """Keyboard: classroom shortcuts (see the help window, '?')."""
        io = imgui.get_io()
        if io.want_text_input:
            return None
        state, ctrl, pressed = self.state, io.key_ctrl, imgui.is_key_pressed
        if self.lesson is not None and not ctrl and lesson_panel.keys(self.lesson):   # lessons: → ← Space PgUp PgDn
            return None
        if ctrl and pressed(imgui.Key.z):
            state.undo()
        elif ctrl and pressed(imgui.Key.y):
            state.redo()
        elif ctrl and (pressed(imgui.Key.equal) or pressed(imgui.Key.keypad_add)):
            state.larger_text()
        elif ctrl and (pressed(imgui.Key.minus) or pressed(imgui.Key.keypad_subtract)):
            state.smaller_text()
        elif ctrl and pressed(imgui.Key.s):
            state.ask_save_session()
        elif ctrl and pressed(imgui.Key.o):
            state.show_open_dialog()
        elif ctrl and pressed(imgui.Key.q):
            return "quit"
        elif not ctrl and not self.menu_was_open:   # Esc or a key that closed a menu is the menu's
            if pressed(imgui.Key.b):
                state.toggle_blackout()
            elif pressed(imgui.Key.p):
                state.set_projector(not state.projector)
            elif pressed(imgui.Key._3):
                state.toggle_scene_only()
            elif pressed(imgui.Key.slash) and io.key_shift or pressed(imgui.Key.f1):
                state.toggle_help()
            elif pressed(imgui.Key.v):
                state.view_from_eye()
            elif pressed(imgui.Key.r):
                state.reset_view()
            elif pressed(imgui.Key.f):
                return "fullscreen"
            elif pressed(imgui.Key.escape):
                state.escape()
            else:
                for key, direction in ARROWS:
                    if pressed(key):
                        state.step_pixel(direction)   # only the newest pixel is traced: see viewer.worker
        return None
