"""The viewer's menu bar, its open dialog and the help window (the keys).

Each function draws for a :class:`viewer.state.ViewerState` and changes it only through
its public methods.
"""

from __future__ import annotations

import time

from imgui_bundle import imgui

from tracer.loader import ASSETS
from viewer.arrangement import PANES, TITLES
from viewer.glyphs import shown
from viewer.state_files import SESSION_FILE

OPEN_DIALOG = "Open a scene or a session"
KEYS = [
    ("click", "inspect a pixel's ray tree"), ("arrows", "step the selected pixel"),
    ("drag / right-drag / wheel", "orbit / pan / zoom the 3D pane"), ("V", "view from the eye"),
    ("R", "reset the view"), ("F", "fullscreen"), ("B", "blackout"), ("P", "projector mode"),
    ("3", "the 3D pane alone"), ("Ctrl+= / Ctrl+-", "text size"),
    ("drag a tab / an edge", "move a pane (beside or into another) / resize it"),
    ("a tab's x, View menu", "hide a pane / show it again, reset the layout"),
    ("Ctrl+Z / Ctrl+Y", "undo / redo"), ("Ctrl+S", "save the session"), ("Ctrl+O", "open a scene or session"),
    ("Esc", "clear the selection"),
    ("Ctrl+Q", "quit"),
    ("?", "this help"),
]


def _escape_closes_it() -> None:
    """Esc closes the open menu (ImGui does so only with keyboard navigation on, which
    would take the arrow keys from the pixel); the frame then leaves that Esc alone."""
    if imgui.is_key_pressed(imgui.Key.escape):
        imgui.close_current_popup()


def menu_bar(state, lesson: bool = False) -> None:
    if not imgui.begin_main_menu_bar():
        return
    if imgui.begin_menu("Scene"):
        _scene_menu(state)
        _escape_closes_it()
        imgui.end_menu()
    if imgui.begin_menu("View"):
        if imgui.menu_item("View from the eye", "V", False)[0]:
            state.view_from_eye()
        if imgui.menu_item("Reset view", "R", False)[0]:
            state.reset_view()
        if imgui.menu_item("Projector mode (light, large, thick lines)", "P", state.projector)[0]:
            state.set_projector(not state.projector)
        if imgui.menu_item("3D pane only", "3", state.scene_only)[0]:
            state.toggle_scene_only()
        if imgui.menu_item("Light theme", "", state.theme == "light")[0]:
            state.set_theme("light" if state.theme == "dark" else "dark")
        if imgui.menu_item("Larger text", "Ctrl+=", False)[0]:
            state.larger_text()
        if imgui.menu_item("Smaller text", "Ctrl+-", False)[0]:
            state.smaller_text()
        if imgui.menu_item("Blackout", "B", state.blackout)[0]:
            state.toggle_blackout()
        imgui.separator()
        _panes_menu(state, lesson)
        _escape_closes_it()
        imgui.end_menu()
    if imgui.begin_menu("Edit"):
        if imgui.menu_item("Undo", "Ctrl+Z", False, state.can_undo)[0]:
            state.undo()
        if imgui.menu_item("Redo", "Ctrl+Y", False, state.can_redo)[0]:
            state.redo()
        if imgui.menu_item("Reset all", "", False)[0]:
            state.reset_all()
        _escape_closes_it()
        imgui.end_menu()
    if imgui.menu_item("Help (?)", "", state.show_help)[0]:
        state.toggle_help()
    name = state.scene.source.name if state.scene.source else "scene"
    imgui.text_disabled(shown(f"   {name}   {state.status}"))
    imgui.end_main_menu_bar()


def _panes_menu(state, lesson: bool) -> None:
    """Show or hide each pane; drag a pane's tab to move it, its edge to resize it."""
    imgui.text_disabled("Panes (drag a tab to move one, an edge to resize)")
    for pane in PANES:
        if pane == "lesson" and not lesson:
            continue
        shown = pane not in state.panes.hidden
        if imgui.menu_item(f"  {TITLES[pane]}", "", shown, not state.scene_only)[0]:
            state.panes.set_shown(pane, not shown)
    if imgui.menu_item("Reset pane layout", "", False, not state.scene_only)[0]:
        state.panes.reset()


def _scene_menu(state) -> None:
    if imgui.menu_item("Open file...", "Ctrl+O", False)[0]:
        state.show_open_dialog()
    imgui.separator()
    for path in sorted((ASSETS / "scenes").glob("*.toml")):
        if imgui.menu_item(f"Open {path.name}", "", False)[0]:
            state.ask_open(path)
    if imgui.menu_item("Reload", "", False, state.scene.source is not None)[0]:
        state.reload()
    imgui.separator()
    if imgui.menu_item("Save session", "Ctrl+S", False)[0]:
        state.ask_save_session()
    if imgui.menu_item(f"Open session ({SESSION_FILE})", "", False, SESSION_FILE.exists())[0]:
        state.ask_open(SESSION_FILE)
    if imgui.menu_item("Save frame as PNG", "", False)[0]:
        state.ask_frame_shot(f"raytree-frame-{time.strftime('%H%M%S')}.png")
    if imgui.menu_item("Save image as PNG", "", False)[0]:
        state.ask_save_image(f"raytree-image-{time.strftime('%H%M%S')}.png")


def open_dialog(state) -> None:
    """Open a scene file (.toml) or a session (.json) by its path."""
    if state.open_dialog and not imgui.is_popup_open(OPEN_DIALOG):
        imgui.open_popup(OPEN_DIALOG)
    opened, _ = imgui.begin_popup_modal(OPEN_DIALOG, None, imgui.WindowFlags_.always_auto_resize)
    if not opened:
        return
    imgui.text("Path of a scene file (.toml) or a session (.json):")
    imgui.set_next_item_width(480)
    if imgui.is_window_appearing():
        imgui.set_keyboard_focus_here()
    entered, text = imgui.input_text("##path", state.dialog_path, imgui.InputTextFlags_.enter_returns_true)
    state.set_dialog_path(text)
    if imgui.button("Open") or entered:
        state.ask_open(state.dialog_path)
        state.show_open_dialog(False)
        imgui.close_current_popup()
    imgui.same_line()
    if imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape):
        state.show_open_dialog(False)
        imgui.close_current_popup()
    imgui.end_popup()


def help_window() -> None:
    imgui.set_next_window_pos(imgui.ImVec2(imgui.get_io().display_size.x / 2, imgui.get_io().display_size.y / 2),
                              imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    imgui.begin("Keys", None, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse)
    for key, what in KEYS:
        imgui.text(f"{key:>26}   {what}")
    imgui.separator()
    imgui.text_disabled("ray colours: primary, reflected, transmitted, shadow, blocked shadow;")
    imgui.text_disabled("dash styles: solid, dashed, dash-dot, dotted: no meaning rests on colour alone")
    imgui.end()
