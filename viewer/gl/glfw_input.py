"""GLFW input fed to ImGui's io: mouse, wheel, keys with modifiers, text, focus.

A small port of the callbacks of Dear ImGui's ``imgui_impl_glfw.cpp`` (imgui-bundle's
Python GLFW backend imports PyOpenGL, so its key map is not reused).  The app
reads input only through ImGui (``imgui.is_key_pressed(imgui.Key.right_arrow)``,
``io.want_capture_mouse``), the same way in a window and offscreen.
"""

from __future__ import annotations

import glfw
from imgui_bundle import imgui

from .keys import KeyQueue


def _build_key_map() -> dict[int, imgui.Key]:
    """GLFW key code -> ImGui key."""
    K = imgui.Key
    keys = {glfw.KEY_A + i: getattr(K, chr(ord("a") + i)) for i in range(26)}
    keys |= {glfw.KEY_0 + i: getattr(K, f"_{i}") for i in range(10)}
    keys |= {glfw.KEY_KP_0 + i: getattr(K, f"keypad{i}") for i in range(10)}
    keys |= {glfw.KEY_F1 + i: getattr(K, f"f{i + 1}") for i in range(12)}
    named = {
        "TAB": K.tab, "BACKSPACE": K.backspace, "ENTER": K.enter, "ESCAPE": K.escape,
        "INSERT": K.insert, "DELETE": K.delete, "SPACE": K.space,
        "LEFT": K.left_arrow, "RIGHT": K.right_arrow, "UP": K.up_arrow, "DOWN": K.down_arrow,
        "PAGE_UP": K.page_up, "PAGE_DOWN": K.page_down, "HOME": K.home, "END": K.end,
        "KP_ENTER": K.keypad_enter, "KP_DECIMAL": K.keypad_decimal,
        "KP_DIVIDE": K.keypad_divide, "KP_MULTIPLY": K.keypad_multiply,
        "KP_SUBTRACT": K.keypad_subtract, "KP_ADD": K.keypad_add, "KP_EQUAL": K.keypad_equal,
        "LEFT_CONTROL": K.left_ctrl, "RIGHT_CONTROL": K.right_ctrl,
        "LEFT_SHIFT": K.left_shift, "RIGHT_SHIFT": K.right_shift,
        "LEFT_ALT": K.left_alt, "RIGHT_ALT": K.right_alt,
        "LEFT_SUPER": K.left_super, "RIGHT_SUPER": K.right_super,
        "APOSTROPHE": K.apostrophe, "COMMA": K.comma, "MINUS": K.minus, "PERIOD": K.period,
        "SLASH": K.slash, "SEMICOLON": K.semicolon, "EQUAL": K.equal,
        "LEFT_BRACKET": K.left_bracket, "BACKSLASH": K.backslash,
        "RIGHT_BRACKET": K.right_bracket, "GRAVE_ACCENT": K.grave_accent,
        "CAPS_LOCK": K.caps_lock, "SCROLL_LOCK": K.scroll_lock, "NUM_LOCK": K.num_lock,
        "PRINT_SCREEN": K.print_screen, "PAUSE": K.pause, "MENU": K.menu,
    }
    keys |= {getattr(glfw, f"KEY_{name}"): key for name, key in named.items()}
    return keys


KEY_MAP = _build_key_map()

# ImGui modifier key -> the two GLFW keys that hold it down.
_MODIFIERS = {
    imgui.Key.mod_ctrl: (glfw.KEY_LEFT_CONTROL, glfw.KEY_RIGHT_CONTROL),
    imgui.Key.mod_shift: (glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT),
    imgui.Key.mod_alt: (glfw.KEY_LEFT_ALT, glfw.KEY_RIGHT_ALT),
    imgui.Key.mod_super: (glfw.KEY_LEFT_SUPER, glfw.KEY_RIGHT_SUPER),
}


class GlfwInput:
    """Installs GLFW callbacks on ``window`` that forward events to ``imgui.get_io()``.

    The callbacks act on whichever ImGui context is current, so the owner makes
    its context current before ``glfw.poll_events()``.
    """

    def __init__(self, window):
        self.window = window
        glfw.set_key_callback(window, self.on_key)
        glfw.set_char_callback(window, self.on_char)
        glfw.set_cursor_pos_callback(window, self.on_cursor_pos)
        glfw.set_cursor_enter_callback(window, self.on_cursor_enter)
        glfw.set_mouse_button_callback(window, self.on_mouse_button)
        glfw.set_scroll_callback(window, self.on_scroll)
        glfw.set_window_focus_callback(window, self.on_focus)
        self._mod_down = {mod: False for mod in _MODIFIERS}
        self._pending_releases: set = set()
        self.keys = KeyQueue()          # key events wait here for the frame: see viewer.gl.keys

    def update_modifiers(self) -> None:
        """Ctrl/Shift/Alt/Super from the key state (X11's ``mods`` lag on the modifier itself).

        A release is held back until the frame has been drawn (:meth:`flush_releases`): a fast
        chord (Ctrl down, Q down, Ctrl up in one poll) would otherwise reach ImGui with
        Ctrl already up when it sees the Q.
        """
        io = imgui.get_io()
        for mod, (left, right) in _MODIFIERS.items():
            down = glfw.get_key(self.window, left) == glfw.PRESS or \
                glfw.get_key(self.window, right) == glfw.PRESS
            if down:
                self._pending_releases.discard(mod)
                if not self._mod_down[mod]:
                    io.add_key_event(mod, True)
                    self._mod_down[mod] = True
            elif self._mod_down[mod]:
                self._pending_releases.add(mod)

    def flush_releases(self) -> None:
        """Send the modifier releases held back (called after each frame consumed its input)."""
        io = imgui.get_io()
        for mod in self._pending_releases:
            io.add_key_event(mod, False)
            self._mod_down[mod] = False
        self._pending_releases.clear()

    def flush_keys(self) -> None:
        """Hand this frame's key events to ImGui, a burst of presses of one key as one
        (every event while a text field has the keyboard); call after polling."""
        io = imgui.get_io()
        self.keys.flush(io.add_key_event, typing=io.want_text_input)

    def on_key(self, _window, key, _scancode, action, _mods) -> None:
        if action == glfw.REPEAT:
            return  # ImGui makes its own key repeat from down/up events
        self.update_modifiers()
        imgui_key = KEY_MAP.get(key)
        if imgui_key is not None:
            self.keys.add(imgui_key, action == glfw.PRESS)

    def on_char(self, _window, codepoint) -> None:
        imgui.get_io().add_input_character(codepoint)

    def on_cursor_pos(self, _window, x, y) -> None:
        imgui.get_io().add_mouse_pos_event(float(x), float(y))

    def on_cursor_enter(self, _window, entered) -> None:
        if not entered:  # ImGui's "no mouse" position
            imgui.get_io().add_mouse_pos_event(-imgui.FLT_MAX, -imgui.FLT_MAX)

    def on_mouse_button(self, _window, button, action, _mods) -> None:
        self.update_modifiers()
        if 0 <= button < imgui.MouseButton_.count:
            imgui.get_io().add_mouse_button_event(button, action == glfw.PRESS)

    def on_scroll(self, _window, dx, dy) -> None:
        imgui.get_io().add_mouse_wheel_event(float(dx), float(dy))

    def on_focus(self, _window, focused) -> None:
        imgui.get_io().add_focus_event(bool(focused))
