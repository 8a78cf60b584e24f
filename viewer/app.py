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
from imgui_bundle import imgui, implot

from tracer.output import to_8bit
from viewer import lesson_panel, menus, panels, tree_panels
from viewer.arrangement import Arrangement, bar_height, completed, default
from viewer.docking import Docking, rects
from viewer.gl.scene_renderer import SceneRenderer
from viewer.picking import fit_image, pane_to_pixel, pixel_to_pane
from viewer.scene_pane import frame_layer, marker_layer, matrices, shown_labels
from viewer.state import ViewerState
from viewer.style import BACKGROUND

ARROWS = ((imgui.Key.left_arrow, "left"), (imgui.Key.right_arrow, "right"),
          (imgui.Key.up_arrow, "up"), (imgui.Key.down_arrow, "down"))
ANY_POPUP = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
#: The panes one can draw alone over the whole frame (``raytree snapshot --pane``).
PANES = ("scene", "image", "tree", "inspector", "lesson")
SCENE_FLAGS = (imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse
               | imgui.WindowFlags_.no_background)       # the 3D view covers it: no fill under it
#: The 3D pane's how-to, on a strip of one line above the view (so no 3D label lands on
#: it): the longest that fits the pane's width; none in projector mode or a pane alone.
SCENE_HINTS = ("3D scene: drag to orbit, right-drag to pan, wheel to zoom; V: view from the eye",
               "drag: orbit, right-drag: pan, wheel: zoom, V: the eye's view",
               "drag: orbit, right-drag: pan, wheel: zoom", "drag to orbit")
MIN_AREA = (160.0, 100.0)  # points under the menu bar below which no pane is drawn (ImGui needs room)
TARGET_STEP = 64           # pixels: the 3D view's framebuffer is a whole number of these


def pane_fill(theme: str) -> tuple[float, float, float, float]:
    """The colour a pane's window background leaves over the theme's background: the
    frame is cleared to it, and docked panes draw no fill of their own (panels.is_docked)."""
    bg = imgui.get_style().color_(imgui.Col_.window_bg)
    under = BACKGROUND[theme]
    return (*(c * bg.w + u * (1.0 - bg.w) for c, u in zip((bg.x, bg.y, bg.z), under)), 1.0)


@dataclasses.dataclass
class Layout:
    """Pane rectangles in points: (x, y, width, height), y down from the top. ``scene`` is
    the 3D view itself (under the pane's tab); a pane not shown has no room."""
    scene: tuple
    image: tuple
    controls: tuple
    inspector: tuple
    diagram: tuple
    lesson: tuple = (0, 0, 0, 0)


NONE = (0, 0, 0, 0)


def layout_for(width: float, height: float, text_scale: float = 1.0, scene_only: bool = False,
               lesson: bool = False, arrangement: Arrangement | None = None, hidden=(), hint: bool = True) -> Layout:
    """Where the panes are, under the menu bar: as ``arrangement`` (default:
    :func:`viewer.arrangement.default`, the right-hand column widening with the text) puts
    them, or, ``scene_only``, the 3D view alone over the whole window under the menu bar.
    ``hint``: the 3D view begins under the how-to strip (not in projector mode)."""
    top = bar_height(text_scale)
    if scene_only:
        strip = hint_strip(text_scale, hint)
        return Layout(scene=(0, top + strip, width, max(height - top - strip, 0.0)), image=NONE, controls=NONE,
                      inspector=NONE, diagram=NONE)
    shown = tuple(p for p in panes_of(lesson) if p not in hidden)
    arrangement = completed(arrangement or default(width, height, text_scale, lesson), shown, (),
                            width, height, text_scale)
    return _layout_of(arrangement, (0.0, top, float(width), height - top), text_scale, hint)


def hint_strip(text_scale: float, hint: bool = True) -> float:
    """The how-to strip's height above the 3D view: a line of text, as tall as a tab bar."""
    return bar_height(text_scale) if hint else 0.0


def _layout_of(arrangement: Arrangement, area, text_scale: float, hint: bool = True) -> Layout:
    """The panes' rectangles where ``arrangement`` (every pane in it shown) puts them in
    ``area``; the 3D view is its pane's rectangle under the tab and the how-to strip."""
    at = rects(arrangement, area)
    x, y, w, h = at.get("scene", NONE)
    top = bar_height(text_scale) + hint_strip(text_scale, hint)
    scene = (x, y + top, w, max(h - top, 0.0)) if w > 0 else NONE
    return Layout(scene=scene, image=at.get("image", NONE), controls=at.get("controls", NONE),
                  inspector=at.get("inspector", NONE), diagram=at.get("tree", NONE), lesson=at.get("lesson", NONE))


def panes_of(lesson: bool) -> tuple[str, ...]:
    """The panes the full frame shows: the lesson's too while one plays."""
    return ("scene", "image", "controls", "inspector", "tree") + (("lesson",) if lesson else ())


def pane_layout(pane: str, width: float, height: float) -> Layout:
    """One pane over the whole frame, no menu bar; the others get no room."""
    field = {"scene": "scene", "image": "image", "tree": "diagram", "inspector": "inspector", "lesson": "lesson"}
    rects = dict.fromkeys(("scene", "image", "controls", "inspector", "diagram", "lesson"), NONE)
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
        self._ctx = self._fbo = self._scene_due = None
        self.scale = 1.0                         # framebuffer pixels per point
        self.docking = Docking()
        self.renderer: SceneRenderer | None = None
        self._drawn: dict[str, object] = {}      # part -> the state's revision drawn last
        self.frame_labels, self.marker_labels = [], []
        self.menu_was_open = False               # a menu or dialog was open as this frame began
        self.shot_due = False                    # this frame is the one "Save frame as PNG" asked for

    def frame_interval(self) -> float:
        """Seconds until the next frame is worth drawing unprompted: 30 frames/s while a
        pixel's tree is being traced, 5 while the image fills in, 4 when nothing moves; input
        wakes the loop at once, and so does a new image's first and last pass (the tracer's
        ``wake``). On a CPU-rendered display the frames share the cores with the tracer:
        drawing more only slows it (the full 640x480 pass with the UI drawing took 195-212 ms
        here at 5 frames/s, 231-234 at 10, twice as long at 20)."""
        job = self.state.progressive
        if self.lesson is not None and self.lesson.animating:       # lessons: animate at frame rate
            return 1 / 30
        if self.state.busy:                  # a clicked pixel's tree is on its way (tens of ms)
            return 1 / 30
        busy = not job.progress.done or job.version != self._drawn.get("image")
        return 1 / 5 if busy else 0.25

    def close(self) -> None:
        """Release the GL objects (the state is its owner's to close)."""
        if self.markdown is not None:                # lessons: rich_md's textures, while GL lives
            self.markdown.close()
        if self.renderer is not None:
            self._release_scene_target()
            self.renderer.release()
            self.renderer, self._ctx = None, None

    # ---- the frame -----------------------------------------------------------------------

    def frame(self, ctx: moderngl.Context, fbo: moderngl.Framebuffer, width: int, height: int):
        """Draw one whole frame: every pane an ImGui window, docked as the arrangement has
        them, the 3D pane's view drawn with GL under the UI (into a texture it shows, when
        that pane floats over others). Returns "quit" or
        "fullscreen" when a key asked for it. ``shot_due`` says whether the window loop
        should read this frame for "Save frame as PNG": the first frame after the request
        that began with no menu open (so no menu is in the picture)."""
        state = self.state
        self.menu_was_open = imgui.is_popup_open("", ANY_POPUP)
        self.shot_due = state.frame_shot is not None and not self.menu_was_open
        if ctx is not self._ctx:                     # a new context: everything is drawn anew
            self._release_scene_target()
            self._ctx, self.renderer, self._drawn = ctx, SceneRenderer(ctx), {}
            self.renderer.draft_when_moving = self.timing    # a window, not a snapshot: lighter lines while moving
        self._fbo = fbo
        state.poll()                                 # trees traced meanwhile, a changed file
        if self.lesson is not None:                  # lessons: animation, ray highlight, live task check
            self.lesson.advance(imgui.get_io().delta_time)
        if self._drawn.get("theme") != state.theme:
            (imgui.style_colors_light if state.theme == "light" else imgui.style_colors_dark)()
            (implot.style_colors_light if state.theme == "light" else implot.style_colors_dark)()
            self._drawn["theme"] = state.theme
        io = imgui.get_io()
        self.scale = io.display_framebuffer_scale.x or 1.0
        imgui.get_style().font_scale_main = state.font_scale
        if state.blackout:
            fbo.clear(*BACKGROUND[state.theme])
            return self._keys()
        fbo.clear(*pane_fill(state.theme))
        size = io.display_size.x, io.display_size.y
        self._upload_image()
        self._scene_due = None
        if self.pane is not None:                    # one pane alone (a slide), no menu bar
            self.layout = pane_layout(self.pane, *size)
            self._draw_pane(self.pane, getattr(self.layout, "diagram" if self.pane == "tree" else self.pane))
            self._draw_scene_under(height)
            return self._keys()
        menus.menu_bar(state, self.lesson is not None)
        if state.scene_only:                         # key 3: the 3D pane alone
            self.layout = layout_for(*size, state.font_scale, scene_only=True, hint=not state.projector)
            top = bar_height(state.font_scale)
            self._draw_pane("scene", (0.0, top, size[0], size[1] - top))   # its window: the how-to strip, the view
        else:
            self._docked(size)
        self._draw_scene_under(height)
        if state.show_help:
            menus.help_window()
        menus.open_dialog(state)
        return self._keys()

    def _docked(self, size) -> None:
        """The panes in the dock space, as the state's arrangement (or the default) has them;
        what the teacher changes by dragging goes back into the state. A hidden pane is left
        out of the build (ImGui would drop its empty place), so its neighbours take its room."""
        state, lesson = self.state, self.lesson is not None
        top = bar_height(state.font_scale)
        if size[0] < MIN_AREA[0] or size[1] - top < MIN_AREA[1]:   # minimised, or too small for any pane
            self.layout = layout_for(0.0, top, state.font_scale, scene_only=True)
            return
        chosen = state.panes.arrangement
        shown = tuple(p for p in panes_of(lesson) if p not in state.panes.hidden)
        arrangement = completed(chosen or default(*size, state.font_scale, lesson), shown, (), *size, state.font_scale)
        area = (0.0, top, size[0], size[1] - top)
        # The default follows the window and the text; the teacher's is built once and then ImGui's.
        key = (state.panes.revision, shown, arrangement if chosen is None else None)
        self.docking.dock_space(arrangement, area, key)
        self.layout = _layout_of(arrangement, area, state.font_scale, hint=not state.projector)
        for pane in shown:
            self.docking.place(pane)                 # a floating pane: its rectangle, after a build
            self._draw_pane(pane, None)
        self.docking.select_fronts()
        now = self.docking.read(shown)
        if now is not None:
            state.panes.arranged(now)

    def _draw_pane(self, pane: str, rect) -> None:
        """``pane``'s window, docked (``rect`` None) or at ``rect``."""
        state = self.state
        if pane == "scene":
            self._scene_pane(rect)
        elif pane == "image":
            self._image_pane(rect)
        elif pane == "controls":
            panels.controls(state, rect)
        elif pane == "lesson":
            lesson_panel.panel(self.lesson, rect, self.markdown)
        elif pane == "inspector":
            tree_panels.inspector(state, rect, self.expand)
        elif pane == "tree":
            tree_panels.diagram(state, rect)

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

    def _scene_layers(self) -> None:
        """Upload what changed of the 3D pane's geometry, frame, rays and lesson lines."""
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

    def _draw_scene_under(self, height: int) -> None:
        """The 3D view straight into the frame at its pane, under the UI (which ImGui draws
        after this frame's panes): the pane has no background, so the view shows through."""
        if self._scene_due is None:
            return
        x, y, w, h = self._scene_due
        s = self.scale
        viewport = (int(x * s), int(height - (y + h) * s), int(w * s), int(h * s))
        # Line widths are in points, as ImGui's are: a HiDPI (or --scale) frame draws them thicker.
        self.renderer.draw(viewport, self.view, self.proj, BACKGROUND[self.state.theme], width_scale=s)

    def _draw_scene_texture(self, rect):
        """The 3D view of ``rect`` (points) drawn into a texture of its size in pixels, for a
        floating 3D pane (another pane may lie under it); returns it and its uv corners."""
        scale = self.scale
        pixels = (max(int(round(rect[2] * scale)), 1), max(int(round(rect[3] * scale)), 1))
        target = self._scene_target(pixels)
        target.use()
        self.renderer.draw((0, 0, *pixels), self.view, self.proj, BACKGROUND[self.state.theme], width_scale=scale)
        target.color_mask = (False, False, False, True)   # opaque where ImGui shows it (blending lowered alpha)
        target.clear(0.0, 0.0, 0.0, 1.0, viewport=(0, 0, *pixels))
        target.color_mask = (True, True, True, True)
        self._fbo.use()
        W, H = target.size
        return target.color_attachments[0], (0.0, pixels[1] / H), (pixels[0] / W, 0.0)   # GL's row 0 is the bottom

    def _scene_target(self, pixels) -> moderngl.Framebuffer:
        """The 3D view's framebuffer (RGBA8), a little larger than the view (which uses its
        lower-left corner), so that dragging a pane's edge does not make a new one every
        frame; made anew when too small or much too large (llvmpipe's cost follows the
        framebuffer's size, not the part drawn)."""
        target = self._drawn.get("scene target")
        if target is not None:
            (w, h), (pw, ph) = target.size, pixels
            if w >= pw and h >= ph and w * h <= 1.5 * pw * ph:
                return target
        size = tuple(-(-p // TARGET_STEP) * TARGET_STEP for p in pixels)
        self._release_scene_target()
        ctx = self._ctx
        colour = ctx.texture(size, 4)
        colour.filter = moderngl.NEAREST, moderngl.NEAREST
        target = ctx.framebuffer(color_attachments=[colour], depth_attachment=ctx.depth_renderbuffer(size))
        self._drawn["scene target"] = target
        return target

    def _release_scene_target(self) -> None:
        target = self._drawn.pop("scene target", None) if self._drawn else None
        if target is not None:
            for attachment in (*target.color_attachments, target.depth_attachment):
                attachment.release()
            target.release()

    def _scene_pane(self, rect) -> None:
        imgui.push_style_var(imgui.StyleVar_.window_padding, (0.0, 0.0))
        flags = SCENE_FLAGS
        if rect is not None:                         # alone or fixed: the view is the whole window
            flags |= imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_bring_to_front_on_focus
        panels.begin_panel(self.state, "scene", rect, flags=flags)
        imgui.pop_style_var()
        if self.pane is None and not self.state.projector:   # alone (a slide) or projected: no how-to
            self._scene_hint()
        origin, avail = imgui.get_cursor_screen_pos(), imgui.get_content_region_avail()
        x, y, w, h = origin.x, origin.y, max(avail.x, 1.0), max(avail.y, 1.0)
        self.layout.scene = (x, y, w, h)             # the view as drawn (the arrangement's, docked)
        self._scene_layers()
        self.view, self.proj = matrices(self.state, self.layout.scene)
        if rect is None and not imgui.is_window_docked():    # floating: drawn in a texture it shows
            texture, uv0, uv1 = self._draw_scene_texture(self.layout.scene)
            imgui.get_window_draw_list().add_image(imgui.ImTextureRef(texture.glo), (x, y), (x + w, y + h), uv0, uv1)
        else:                                        # docked or fixed: nothing lies under it
            self._scene_due = self.layout.scene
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
        imgui.end()

    def _scene_hint(self) -> None:
        """The how-to strip above the 3D view: the longest of SCENE_HINTS that fits on its
        one line (none in a very narrow pane); the view begins under it, where
        :func:`layout_for` puts it."""
        top, width = imgui.get_cursor_pos().y, imgui.get_content_region_avail().x
        strip = hint_strip(self.state.font_scale)
        text = next((t for t in SCENE_HINTS if imgui.calc_text_size(t).x <= width - 16), None)
        if text is not None:
            imgui.set_cursor_pos((8.0, top + (strip - imgui.get_text_line_height()) / 2))
            imgui.text_disabled(text)
        imgui.set_cursor_pos((0.0, top + strip))

    def _image_pane(self, rect) -> None:
        state = self.state
        panels.begin_panel(state, "image", rect, flags=imgui.WindowFlags_.no_scrollbar)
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
