"""The viewer's ImGui panels: menus, controls, the inspector, the tree diagram, labels, help.

Each function draws one panel for a :class:`viewer.app.Viewer` and changes it only
through ``viewer.edit`` / ``viewer.select_pixel`` and friends.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
from imgui_bundle import imgui

import tracer
from tracer.camera import angles_to_vpn
from tracer.loader import ASSETS
from tracer.output import write_image
from viewer.diagram import MAX_LEVELS, layout
from viewer.explain import formula_lines, num, rgb
from viewer.lines import SOLID, LineSet
from viewer.orbit import project
from viewer.session import load_session, save_session
from viewer.style import RAY_COLOURS

SESSION_FILE = Path("raytree-session.json")
FIXED = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse)


def _u32(rgba) -> int:
    return imgui.color_convert_float4_to_u32(imgui.ImVec4(*rgba))


def _panel(title: str, rect) -> None:
    x, y, w, h = rect
    imgui.set_next_window_pos((x, y))
    imgui.set_next_window_size((w, h))
    imgui.begin(title, None, FIXED)


# ---- menu ------------------------------------------------------------------------------

def menu_bar(v) -> None:
    if not imgui.begin_main_menu_bar():
        return
    if imgui.begin_menu("Scene"):
        if imgui.menu_item("Open file...", "Ctrl+O", False)[0]:
            v.open_dialog = True
        imgui.separator()
        for path in sorted((ASSETS / "scenes").glob("*.toml")):
            if imgui.menu_item(f"Open {path.name}", "", False)[0]:
                v.open_scene(path)
        if imgui.menu_item("Reload", "", False, v.scene.source is not None)[0]:
            v.open_scene(v.scene.source)
        imgui.separator()
        if imgui.menu_item("Save session", "Ctrl+S", False)[0]:
            save_session_now(v)
        if imgui.menu_item(f"Open session ({SESSION_FILE})", "", False, SESSION_FILE.exists())[0]:
            open_session_now(v)
        if imgui.menu_item("Save frame as PNG", "", False)[0]:
            v.frame_shot = Path(f"raytree-frame-{time.strftime('%H%M%S')}.png")
        if imgui.menu_item("Save image as PNG", "", False)[0]:
            path = Path(f"raytree-image-{time.strftime('%H%M%S')}.png")
            write_image(path, v.progressive.image, v.scene.render.gamma)
            v.status = f"saved {path}"
        imgui.end_menu()
    if imgui.begin_menu("View"):
        if imgui.menu_item("View from the eye", "V", False)[0]:
            v.view_from_eye()
        if imgui.menu_item("Reset view", "R", False)[0]:
            v.reset_view()
        if imgui.menu_item("Projector theme (light)", "", v.theme == "light")[0]:
            set_theme(v, "light" if v.theme == "dark" else "dark")
        if imgui.menu_item("Larger text", "Ctrl+=", False)[0]:
            v.font_scale = min(3.0, v.font_scale * 1.15)
        if imgui.menu_item("Smaller text", "Ctrl+-", False)[0]:
            v.font_scale = max(0.6, v.font_scale / 1.15)
        if imgui.menu_item("Blackout", "B", v.blackout)[0]:
            v.blackout = not v.blackout
        imgui.end_menu()
    if imgui.begin_menu("Edit"):
        if imgui.menu_item("Undo", "Ctrl+Z", False, bool(v.undo_stack))[0]:
            v.undo()
        if imgui.menu_item("Redo", "Ctrl+Y", False, bool(v.redo_stack))[0]:
            v.redo()
        if imgui.menu_item("Reset all", "", False)[0]:
            v.set_scene(v.initial_scene, refit=True)
            v.select_pixel(None)
        imgui.end_menu()
    if imgui.menu_item("Help (?)", "", v.show_help)[0]:
        v.show_help = not v.show_help
    name = v.scene.source.name if v.scene.source else "scene"
    imgui.text_disabled(f"   {name}   {v.status}")
    imgui.end_main_menu_bar()


def open_dialog(v) -> None:
    """Open a scene file (.toml) or a session (.json) by its path."""
    if v.open_dialog:
        imgui.open_popup("Open a scene or a session")
        v.open_dialog = False
    opened, _ = imgui.begin_popup_modal("Open a scene or a session", None, imgui.WindowFlags_.always_auto_resize)
    if not opened:
        return
    imgui.text("Path of a scene file (.toml) or a session (.json):")
    imgui.set_next_item_width(480)
    if imgui.is_window_appearing():
        imgui.set_keyboard_focus_here()
    entered, v.open_path = imgui.input_text("##path", v.open_path, imgui.InputTextFlags_.enter_returns_true)
    if imgui.button("Open") or entered:
        path = Path(v.open_path).expanduser()
        if path.suffix.lower() == ".json":
            open_session_now(v, path)
        else:
            v.open_scene(path)
        imgui.close_current_popup()
    imgui.same_line()
    if imgui.button("Cancel") or imgui.is_key_pressed(imgui.Key.escape):
        imgui.close_current_popup()
    imgui.end_popup()


def set_theme(v, theme: str) -> None:
    v.theme = theme
    (imgui.style_colors_light if theme == "light" else imgui.style_colors_dark)()
    v._frame_dirty = v._lines_dirty = True


def save_session_now(v) -> None:
    save_session(SESSION_FILE, v.scene, v.pixel, {"yaw": v.orbit.yaw, "pitch": v.orbit.pitch})
    v.status = f"saved {SESSION_FILE.resolve()}"


def open_session_now(v, path: Path = SESSION_FILE) -> None:
    try:
        session = load_session(path)
    except (ValueError, tracer.SceneError) as error:
        v.message = str(error)
        return
    v.set_scene(session["scene"], refit=True)
    v.select_pixel(session["pixel"])
    v.status = f"opened {path}"


# ---- controls --------------------------------------------------------------------------

def controls(v, rect) -> None:
    _panel("Controls", rect)
    if v.message:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.45, 0.3, 1.0))
        imgui.text_wrapped(f"Not applied: {v.message}")
        imgui.pop_style_color()
    scene = v.scene
    cam = scene.camera
    if imgui.collapsing_header("Camera: the VCS (slides 2-12)", imgui.TreeNodeFlags_.default_open):
        _camera_field(v, "VRP r", "vrp", cam.vrp)
        _camera_field(v, "VPN n", "vpn", cam.vpn)
        phi = math.degrees(math.acos(max(-1.0, min(1.0, cam.n[2]))))
        theta = math.degrees(math.atan2(cam.n[1], cam.n[0]))
        changed, (phi2, theta2) = imgui.slider_float2("phi, theta", [phi, theta], -180.0, 180.0, "%.1f")
        if changed:
            v.edit(lambda s: _with_camera(s, vpn=angles_to_vpn(phi2, theta2)))
        _camera_field(v, "up", "up", cam.up)
        changed, window = imgui.input_float4("window wl wr wb wt", imgui.ImVec4(*cam.window), "%.3f",
                                             imgui.InputTextFlags_.enter_returns_true)
        if changed:
            v.edit(lambda s: _with_camera(s, window=(window.x, window.y, window.z, window.w)))
        _camera_field(v, "eye (VCS)", "eye", cam.eye)
        imgui.text_disabled("derived: u = n x v, M rows u, v, n")
        for name, row in zip("uvn", cam.M):
            imgui.text(f"  {name} = {rgb(row, 3)}")
        imgui.text(f"  eye (WCS) = e M + r = {rgb(cam.eye_world, 3)}")
    if imgui.collapsing_header("Rendering (slides 24, 30-31)", imgui.TreeNodeFlags_.default_open):
        r, img = scene.render, scene.image
        changed, size = imgui.input_int2("width, height", [img.width, img.height], imgui.InputTextFlags_.enter_returns_true)
        if changed:
            v.edit(lambda s: s.with_settings(width=int(size[0]), height=int(size[1])))
        changed, depth = imgui.slider_int("max_depth", r.max_depth, 0, 12)
        if changed:
            v.edit(lambda s: s.with_settings(max_depth=depth))
        changed, tau = imgui.slider_float("min_contribution", r.min_contribution, 0.0, 0.5, "%.3f")
        if changed:
            v.edit(lambda s: s.with_settings(min_contribution=tau))
        options = [1, 4, 9, 16]
        current = options.index(r.samples_per_pixel) if r.samples_per_pixel in options else 0
        changed, k = imgui.combo("samples per pixel", current, [f"{n} ({int(math.isqrt(n))}x{int(math.isqrt(n))})" for n in options])
        if changed:
            v.edit(lambda s: s.with_settings(samples_per_pixel=options[k]))
        changed, jitter = imgui.checkbox("jittered samples", r.sampler == "jitter")
        if changed:
            v.edit(lambda s: s.with_settings(sampler="jitter" if jitter else "grid"))
    if scene.lights and imgui.collapsing_header("Lights"):
        for k, light in enumerate(scene.lights):
            changed, p = imgui.drag_float3(f"L{k} position", list(light.position), 0.05)
            if changed:
                v.edit(lambda s, k=k, p=p: _with_light(s, k, position=tuple(p)))
            changed, c = imgui.color_edit3(f"L{k} intensity", list(light.intensity))
            if changed:
                v.edit(lambda s, k=k, c=c: _with_light(s, k, intensity=tuple(c)))
    if scene.materials and imgui.collapsing_header("Materials"):
        for name, m in scene.materials.items():
            if imgui.tree_node(f"{name}"):
                changed, c = imgui.color_edit3("color Od", list(m.color))
                if changed:
                    v.edit(lambda s, name=name, c=c: _with_material(s, name, color=tuple(c)))
                for key, top in (("ka", 1.0), ("kd", 1.0), ("ks", 1.0), ("kr", 1.0), ("kt", 1.0), ("ior", 2.5), ("shininess", 256.0)):
                    changed, x = imgui.slider_float(key, getattr(m, key), 0.01 if key == "ior" else 0.0, top, "%.3f")
                    if changed:
                        v.edit(lambda s, name=name, key=key, x=x: _with_material(s, name, **{key: x}))
                imgui.tree_pop()
    imgui.end()


def _camera_field(v, label: str, key: str, value) -> None:
    changed, x = imgui.input_float3(label, list(value), "%.3f", imgui.InputTextFlags_.enter_returns_true)
    if changed:
        v.edit(lambda s: _with_camera(s, **{key: tuple(x)}))


def _with_camera(scene, **changes):
    """A new camera is checked on construction: up ∥ n raises CameraError and the edit is refused."""
    return dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, **changes))


def _with_light(scene, k, **changes):
    lights = list(scene.lights)
    lights[k] = dataclasses.replace(lights[k], **changes)
    return dataclasses.replace(scene, lights=tuple(lights))


def _with_material(scene, name, **changes):
    materials = dict(scene.materials)
    materials[name] = dataclasses.replace(materials[name], **changes)
    return dataclasses.replace(scene, materials=materials)


# ---- progress --------------------------------------------------------------------------

def progress_line(v, p) -> None:
    if getattr(p, "error", None):
        imgui.text_wrapped(f"tracer error: {p.error}")
        return
    left = "done" if p.done else f"{p.seconds_left:.1f} s left" if p.seconds_left is not None else ""
    overlay = f"{p.pass_name}  {100 * p.fraction:.0f}%  {p.rays_per_second / 1e6:.1f} Mrays/s  {left}"
    if p.state == "starting":
        overlay = "loading the tracer (its first run on a machine compiles it: about 20 s)"
    imgui.progress_bar(p.fraction, imgui.ImVec2(-1, 0), overlay)
    if v.pixel is not None and v.tree is not None:
        imgui.text(f"pixel ({v.pixel[0]}, {v.pixel[1]})  I = {rgb(v.tree.color)}   arrows: step the pixel")
    else:
        imgui.text_disabled("click a pixel to see its ray tree")


# ---- 3D labels and row / column rays ---------------------------------------------------

LEGEND = (("primary", "solid"), ("reflected", "dashed"), ("transmitted", "dash-dot"),
          ("shadow", "dotted"), ("blocked", "dotted, past the blocker"))


def legend(v, rect) -> None:
    """Which colour and dash is which ray: no meaning rests on colour alone."""
    x, y, w, h = rect
    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[v.theme]
    line = imgui.get_text_line_height() + 2
    top = y + h - line * len(LEGEND) - 6
    for k, (kind, dash) in enumerate(LEGEND):
        yy = top + k * line + line / 2
        pattern = {"solid": [(0, 28)], "dashed": [(0, 10), (16, 26)], "dash-dot": [(0, 12), (17, 19), (24, 28)]}
        for a, b in pattern.get(dash, [(q, q + 2) for q in range(0, 28, 5)]):
            draw.add_line((x + 10 + a, yy), (x + 10 + b, yy), _u32(colours[kind]), 2.5)
        draw.add_text((x + 46, yy - line / 2 + 1), _u32(colours[kind]), f"{kind} ({dash})")


def scene_labels(v, rect) -> None:
    legend(v, rect)
    x, y, w, h = rect
    labels = v.frame_labels + v.marker_labels if hasattr(v, "frame_labels") else []
    if not labels:
        return
    points = np.array([label.position for label in labels], dtype=np.float64)
    xy, _, visible = project(points, v.view, v.proj, (x, y, w, h))
    draw = imgui.get_window_draw_list()
    for label, (px, py), ok in zip(labels, xy, visible):
        if ok:
            draw.add_text((px + 4, py - 8), _u32(label.color), label.text)


def row_or_column_rays(v) -> LineSet:
    """All primary rays of the selected pixel's row or column (up to 64 of them)."""
    W, H = v.scene.image.width, v.scene.image.height
    i, j = v.pixel
    pixels = [(k, j) for k in range(W)] if v.line_mode == "row" else [(i, k) for k in range(H)]
    step = max(1, len(pixels) // 64)
    casting = dataclasses.replace(v.scene.with_settings(max_depth=0, samples_per_pixel=1), lights=())
    starts, ends = [], []
    for p in pixels[::step]:
        root = tracer.trace_pixel(casting, *p).samples[0]
        starts.append(root.origin)
        ends.append(root.hit.point if root.hit else np.add(root.origin, np.multiply(root.direction, v.radius)))
    colour = RAY_COLOURS[v.theme]["primary"]
    return LineSet.of(starts, ends, (*colour[:3], 0.6), "primary-row", SOLID, 1.0)


# ---- inspector -------------------------------------------------------------------------

def inspector(v, rect) -> None:
    _panel("Inspector: the ray tree, number by number", rect)
    if v.tree is None:
        imgui.text_wrapped("Click a pixel in the image (or step with the arrow keys) to trace it. "
                           "Its rays appear in the 3D pane and here, with the slide formulas filled in.")
        imgui.end()
        return
    for kind in ("primary", "reflected", "transmitted", "shadow", "normal"):
        changed, on = imgui.checkbox(kind, kind in v.show)
        if changed:
            (v.show.add if on else v.show.discard)(kind)
            v._lines_dirty = True
        imgui.same_line()
    imgui.new_line()
    changed, w = imgui.slider_float("prune rays below weight", v.min_weight, 0.0, 0.5, "%.3f")
    if changed:
        v.min_weight, v._lines_dirty = w, True
    modes = ["pixel", "row", "column"]
    changed, k = imgui.combo("draw primary rays of", modes.index(v.line_mode), ["this pixel", "its row", "its column"])
    if changed:
        v.line_mode, v._lines_dirty = modes[k], True
    if v.tree.truncated:
        imgui.text_colored(imgui.ImVec4(1, 0.6, 0.2, 1), "recording stopped at the ray cap")
    imgui.begin_child("rays")
    hovered = None
    for index, ray in enumerate(v.rays):
        hovered = _ray_node(v, index, ray) or hovered
    imgui.end_child()
    if hovered != v.hovered:
        v.hovered, v._lines_dirty = hovered, True
    imgui.end()


def _ray_node(v, index: int, ray) -> int | None:
    what = ray.hit.object_name if ray.hit else "sky"
    label = f"{'  ' * ray.depth}{ray.kind}{' (TIR)' if ray.tir else ''} -> {what}   w {num(ray.weight)}   I {rgb(ray.color, 3)}###ray{index}"
    flags = imgui.TreeNodeFlags_.span_avail_width | (imgui.TreeNodeFlags_.selected if index == v.selected_ray else 0)
    opened = imgui.tree_node_ex(label, flags)
    hovered = index if imgui.is_item_hovered() else None
    if imgui.is_item_clicked():
        v.selected_ray, v._lines_dirty = index, True
    if opened:
        imgui.text(f"depth {ray.depth}, weight {num(ray.weight)}, origin {rgb(ray.origin)}, direction {rgb(ray.direction)}")
        if ray.hit:
            h = ray.hit
            imgui.text(f"t = {num(h.t, 4)}  point {rgb(h.point)}  normal {rgb(h.normal)}  "
                       f"{'entering' if h.entering else 'leaving'} {h.object_name}  kr = {num(h.kr)}, kt = {num(h.kt)}")
        for line in formula_lines(ray, v.scene):
            imgui.text(line)
        if ray.stop:
            imgui.text_disabled(f"stop: {ray.stop}")
        imgui.tree_pop()
    return hovered


# ---- the tree diagram ------------------------------------------------------------------

def diagram(v, rect) -> None:
    _panel("Ray tree (slides 21-23)", rect)
    if v.tree is None:
        imgui.text_disabled("the ray tree of the selected pixel is drawn here")
        imgui.end()
        return
    root = v.tree.samples[0]
    try:
        d = layout(root, v.rays)
    except ValueError:
        imgui.text_wrapped(f"this tree is deeper than {MAX_LEVELS} levels: see the inspector's list")
        imgui.end()
        return
    origin = imgui.get_cursor_screen_pos()
    avail = imgui.get_content_region_avail()
    pad = 40.0
    width, height = max(avail.x - 2 * pad, 1), max(avail.y - 2 * pad, 1)
    dy = height / max(d.levels - 1, 1)

    def at(x, level):
        return (origin.x + pad + x * width, origin.y + pad / 2 + level * dy)

    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[v.theme]
    text = _u32(imgui.get_style_color_vec4(imgui.Col_.text))
    for parent, child, label in d.edges:
        a, b = at(d.nodes[parent].x, d.nodes[parent].level), at(d.nodes[child].x, d.nodes[child].level)
        draw.add_line(a, b, _u32(colours[d.nodes[child].kind]), 2.0)
        draw.add_text(((a[0] + b[0]) / 2 + 4, (a[1] + b[1]) / 2 - 8), text, label)
    mouse = imgui.get_mouse_pos()
    for leaf in d.leaves:
        a, b = at(d.nodes[leaf.parent].x, d.nodes[leaf.parent].level), at(leaf.x, leaf.level)
        colour = colours["blocked"] if leaf.blocked else colours["shadow"]
        draw.add_line(a, b, _u32(colour), 1.0)
        draw.add_text((b[0] - 7, b[1] + 2), _u32(colour), leaf.label)
        if imgui.is_window_hovered() and abs(mouse.x - b[0]) < 10 and abs(mouse.y - b[1] - 8) < 10:
            imgui.set_tooltip(f"shadow ray to {leaf.label}: S = {num(leaf.transmittance)}"
                              + (" (blocked)" if leaf.blocked else " (lit)"))
    clicked = imgui.is_mouse_clicked(imgui.MouseButton_.left) and imgui.is_window_hovered()
    for tag, node in d.nodes.items():
        c = at(node.x, node.level)
        selected = tag in (v.selected_ray, v.hovered)
        draw.add_circle_filled(c, 7.0 if selected else 5.0, _u32(colours[node.kind]))
        draw.add_text((c[0] + 8, c[1] - 7), text, node.label)
        if clicked and (mouse.x - c[0]) ** 2 + (mouse.y - c[1]) ** 2 < 100:
            v.selected_ray, v._lines_dirty = tag, True
    imgui.end()


# ---- help ------------------------------------------------------------------------------

KEYS = [
    ("click", "inspect a pixel's ray tree"), ("arrows", "step the selected pixel"),
    ("drag / right-drag / wheel", "orbit / pan / zoom the 3D pane"), ("V", "view from the eye"),
    ("R", "reset the view"), ("F", "fullscreen"), ("B", "blackout"), ("Ctrl+= / Ctrl+-", "text size"),
    ("Ctrl+Z / Ctrl+Y", "undo / redo"), ("Ctrl+S", "save the session"), ("Ctrl+O", "open a scene or session"),
    ("Esc", "clear the selection"),
    ("Ctrl+Q", "quit"),
    ("?", "this help"),
]


def help_window(v) -> None:
    imgui.set_next_window_pos(imgui.ImVec2(imgui.get_io().display_size.x / 2, imgui.get_io().display_size.y / 2),
                              imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    imgui.begin("Keys", None, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse)
    for key, what in KEYS:
        imgui.text(f"{key:>26}   {what}")
    imgui.separator()
    imgui.text_disabled("ray colours: primary, reflected, transmitted, shadow, blocked shadow;")
    imgui.text_disabled("dash styles: solid, dashed, dash-dot, dotted: no meaning rests on colour alone")
    imgui.end()
