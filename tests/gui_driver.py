"""A GUI test driver: the whole viewer drawn in an EGL framebuffer, worked by scripted
input as a user works it (mouse moves, clicks and drags, the wheel, keys, typed text),
fed through ImGui's io exactly as the window's callbacks feed it.

Widgets are found by the label the user reads: the driver wraps the ``imgui`` module of
the panels (``viewer.app``, ``menus``, ``panels``, ``tree_panels``) in a recorder that
notes each widget's rectangle as it is drawn. Labels inside a tree node are prefixed by
it: ``"glass/ior"``.

    with Driver.open(scene, (1600, 900)) as d:
        d.type_into("VRP r", "1e308", part=0)     # click the first box, select all, type, Enter
        d.click_image_pixel(100, 150)
        d.key("z", ctrl=True)

(imgui-bundle's ``imgui.test_engine`` would find widgets itself, but its test coroutine
needs the GIL while ``imgui.new_frame`` holds it: outside hello_imgui's runner it hangs.)
"""

from __future__ import annotations

import contextlib
import time

import numpy as np
from imgui_bundle import imgui

from viewer import app, menus, panels, tree_panels
from viewer.app import Viewer
from viewer.gl.context import Offscreen
from viewer.gl.keys import KeyQueue
from viewer.state import ViewerState

WIDGETS = {"input_float3": 3, "input_float4": 4, "input_int2": 2, "slider_float2": 2, "drag_float2": 2, "drag_float3": 3,
           "slider_float": 1, "slider_int": 1, "combo": 1, "checkbox": 1, "color_edit3": 1, "button": 1,
           "menu_item": 1, "begin_menu": 1, "collapsing_header": 1, "input_text": 1, "invisible_button": 1,
           "image": 1}
PANEL_MODULES = (app, menus, panels, tree_panels)


class Recorder:
    """Stands in for the ``imgui`` module: every call goes through; a widget's rectangle
    (and its width, for the boxes of a multi-box field) is noted under its label."""

    def __init__(self):
        self.items: dict[str, dict] = {}
        self._scope: list[str] = []

    def __getattr__(self, name):
        real = getattr(imgui, name)
        if name in ("tree_node", "tree_node_ex"):
            return self._tree_node(real)
        if name == "tree_pop":
            return self._tree_pop(real)
        if name not in WIDGETS:
            return real

        def widget(*args, **kwargs):
            width = imgui.calc_item_width()
            result = real(*args, **kwargs)
            label = str(args[0]).split("##")[0] if args and isinstance(args[0], str) else name
            lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            key = "/".join([*self._scope, label])
            self.items[key] = {"rect": (lo.x, lo.y, hi.x, hi.y), "width": width, "parts": WIDGETS[name],
                               "kind": name, "frame": imgui.get_frame_count()}
            return result
        return widget

    def _tree_node(self, real):
        def node(label, *args, **kwargs):
            opened = real(label, *args, **kwargs)
            lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            text = str(label).split("##")[0].strip()
            self.items["/".join([*self._scope, text])] = {"rect": (lo.x, lo.y, hi.x, hi.y), "width": hi.x - lo.x,
                                                         "parts": 1, "kind": "tree_node", "frame": imgui.get_frame_count()}
            if opened:
                self._scope.append(text)
            return opened
        return node

    def _tree_pop(self, real):
        def pop():
            real()
            if self._scope:
                self._scope.pop()
        return pop


class Driver:
    """A Viewer in an EGL framebuffer with a scripted user; see the module docstring."""

    def __init__(self, target: Offscreen, viewer: Viewer):
        self.target, self.viewer, self.state = target, viewer, viewer.state
        self.io = target.io
        self.keys = KeyQueue()                 # the window's coalescing, as in viewer.gl.glfw_input
        self.recorder = Recorder()
        self.frame_seconds: list[float] = []
        self.events = 0
        self.mouse = (0.0, 0.0)
        self._patches = contextlib.ExitStack()
        for module in PANEL_MODULES:
            self._patches.enter_context(_patched(module, "imgui", self.recorder))

    @classmethod
    @contextlib.contextmanager
    def open(cls, scene, size=(1600, 900), wait=True):
        """A driver on a new ViewerState of ``scene``; everything is closed after."""
        with Offscreen(size) as target:
            state = ViewerState(scene)
            viewer = Viewer(state)
            driver = cls(target, viewer)
            try:
                if wait:
                    assert state.wait_idle(120) and state.wait_image(120)
                driver.frame(3)
                yield driver
            finally:
                driver._patches.close()
                viewer.close()
                state.close()

    # ---- frames ----------------------------------------------------------------------

    def frame(self, n: int = 1):
        """Draw ``n`` frames (the keys queued so far go to ImGui first, as the window's do).
        Each is timed to the end of its rasterising (``ctx.finish``), as a window's buffer
        swap waits for it: else llvmpipe defers the work to a later frame's texture upload."""
        result = None
        for _ in range(n):
            self.keys.flush(self.io.add_key_event, typing=self.io.want_text_input)
            t0 = time.perf_counter()
            result = self.target.draw_frame(self.viewer.frame)
            self.target.ctx.finish()
            self.frame_seconds.append(time.perf_counter() - t0)
        return result

    def settle(self, timeout: float = 30.0, frames: int = 2) -> None:
        """Let the background finish what was asked (trees, files), then draw it."""
        assert self.state.wait_idle(timeout), "the background work did not finish"
        self.frame(frames)

    def rgb(self) -> np.ndarray:
        return self.target.read_rgb()

    def save_png(self, path) -> None:
        self.target.save_png(path)

    # ---- the mouse -------------------------------------------------------------------

    def move(self, x: float, y: float, frames: int = 1) -> None:
        self.io.add_mouse_pos_event(float(x), float(y))
        self.mouse = (float(x), float(y))
        self.events += 1
        self.frame(frames)

    def click(self, x: float, y: float, button: int = 0, ctrl: bool = False) -> None:
        """Move there, press and release (a frame each, as ImGui takes one change per frame);
        far enough apart in time that two clicks are never one double-click."""
        self.move(x, y)
        if ctrl:
            self.io.add_key_event(imgui.Key.mod_ctrl, True)
        self.io.add_mouse_button_event(button, True)
        self.frame()
        self.io.add_mouse_button_event(button, False)
        self.frame()
        if ctrl:
            self.io.add_key_event(imgui.Key.mod_ctrl, False)
            self.frame()
        self.events += 2
        self.frame(int(self.io.mouse_double_click_time / self.target.delta_time) + 1)

    def drag(self, x0, y0, x1, y1, button: int = 0, steps: int = 5) -> None:
        self.move(x0, y0)
        self.io.add_mouse_button_event(button, True)
        self.frame()
        for k in range(1, steps + 1):
            self.move(x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps)
        self.io.add_mouse_button_event(button, False)
        self.events += 2
        self.frame()

    def wheel(self, notches: float, frames: int = 1) -> None:
        self.io.add_mouse_wheel_event(0.0, float(notches))
        self.events += 1
        self.frame(frames)

    # ---- the keyboard ----------------------------------------------------------------

    def key(self, name: str, ctrl: bool = False, shift: bool = False, frames: int = 1) -> None:
        """Press and release a key (``"z"``, ``"up_arrow"``, ``"escape"``), through the queue."""
        key = _key(name)
        mods = [m for m, on in ((imgui.Key.mod_ctrl, ctrl), (imgui.Key.mod_shift, shift)) if on]
        for m in mods:
            self.io.add_key_event(m, True)
        self.keys.add(key, True)
        self.frame()
        self.keys.add(key, False)
        self.frame()
        for m in mods:
            self.io.add_key_event(m, False)
        self.events += 2
        self.frame(frames)

    def type(self, text: str) -> None:
        for c in text:
            self.io.add_input_character(ord(c))
        self.events += len(text)
        self.frame()

    # ---- widgets by label ------------------------------------------------------------

    def item(self, label: str) -> dict:
        """The widget drawn under ``label`` in the last frames (KeyError if none)."""
        try:
            return self.recorder.items[label]
        except KeyError:
            known = ", ".join(sorted(self.recorder.items))
            raise KeyError(f"no widget '{label}' was drawn; drawn: {known}") from None

    def where(self, label: str, part: int | None = None) -> tuple[float, float]:
        """The centre of widget ``label``, or of box ``part`` of a multi-box field."""
        item = self.item(label)
        x0, y0, x1, y1 = item["rect"]
        height = imgui.get_font_size() + 2 * imgui.get_style().frame_padding.y if item["parts"] > 1 else y1 - y0
        if part is None:
            return (x0 + min(x1 - x0, item["width"]) / 2, y0 + height / 2)
        n, gap = item["parts"], imgui.get_style().item_inner_spacing.x
        one = max(1.0, (item["width"] - gap * (n - 1)) / n)
        return (x0 + part * (one + gap) + one / 2, y0 + height / 2)

    def click_item(self, label: str, part: int | None = None, ctrl: bool = False) -> None:
        self.click(*self.where(label, part), ctrl=ctrl)

    def type_into(self, label: str, text: str, part: int | None = None, slider: bool = False) -> None:
        """Click the field (Ctrl+click for a slider), select all, type ``text``, Enter."""
        self.click_item(label, part, ctrl=slider)
        self.key("a", ctrl=True)
        self.type(text)
        self.key("enter")

    def menu(self, *path: str) -> None:
        """Open a menu of the menu bar and click an item: ``d.menu("Edit", "Undo")``."""
        for label in path:
            self.frame()
            self.click_item(label)

    def image_point(self, i: int, j: int) -> tuple[float, float]:
        """Where pixel (i, j) is drawn in the image pane (points)."""
        x0, y0, x1, y1 = self.item("image")["rect"]        # the image as drawn, W·s × H·s
        W, H = self.state.scene.image.width, self.state.scene.image.height
        return x0 + (i + 0.5) * (x1 - x0) / W, y0 + (j + 0.5) * (y1 - y0) / H


def _key(name: str):
    return getattr(imgui.Key, name)


@contextlib.contextmanager
def _patched(module, name, value):
    old = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, old)
