"""The viewer's Controls panel (camera, rendering, lights, materials) and the image
pane's progress line.

Each function draws for a :class:`viewer.state.ViewerState` and changes it only through
its public methods; a slider passes its label as the edit's ``gesture``, so a drag is
one undo step. A value typed into a slider (Ctrl+click) is clamped to the slider's
range; every edit is then checked as a scene file is, and a refusal is said in the
panel's last lines, whose height never changes: the fields above never move.
"""

from __future__ import annotations

import math

import numpy as np
from imgui_bundle import imgui, implot

from viewer.docking import window_name
from viewer.explain import rgb
from viewer.glyphs import shown

FIXED = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
         | imgui.WindowFlags_.no_docking)
SAMPLES = [1, 4, 9, 16]      # k × k grids (slide 31)
MATERIAL_SLIDERS = (("ka", 0.0, 1.0), ("kd", 0.0, 1.0), ("ks", 0.0, 1.0), ("kr", 0.0, 1.0), ("kt", 0.0, 1.0),
                    ("ior", 0.01, 2.5), ("shininess", 0.0, 256.0))
CLAMP = imgui.SliderFlags_.always_clamp      # Ctrl+click typing stays in the slider's range
WIDEST_LABELS = ("window wl wr wb wt", "min_contribution", "samples per pixel", "L0 intensity")
PLOT_LINE = {"dark": (0.9, 0.6, 0.2, 1.0), "light": (0.75, 0.3, 0.0, 1.0)}   # the one-level line
REFUSAL_LINES = 5                            # the panel's last lines, kept for a refusal
REFUSAL_COLOUR = {"dark": imgui.ImVec4(1.0, 0.45, 0.3, 1.0), "light": imgui.ImVec4(0.75, 0.15, 0.0, 1.0)}


def begin_panel(state, pane: str, rect, title: str | None = None, flags: int = 0) -> None:
    """Begin ``pane``'s window: docked where the arrangement has it (``rect`` None; its tab's
    close button hides it, the View menu shows it again), or fixed at ``rect`` (x, y, w, h)."""
    name = window_name(pane, title)
    if rect is None:
        docked = is_docked(pane)
        if docked:                               # the frame's clear is its fill (app.pane_fill)
            imgui.push_style_color(imgui.Col_.window_bg, (0.0, 0.0, 0.0, 0.0))
        _, still_open = imgui.begin(name, True, flags | imgui.WindowFlags_.no_collapse)
        if docked:
            imgui.pop_style_color()
        if not still_open:
            state.panes.set_shown(pane, False)
        return
    x, y, w, h = rect
    imgui.set_next_window_pos((x, y))
    imgui.set_next_window_size((w, h))
    imgui.begin(f"{name} alone", None, FIXED | flags)    # not the docked window: that keeps its place


def is_docked(pane: str) -> bool:
    """Whether ``pane``'s window was in a dock node last frame. A docked pane draws no
    background of its own: the panes tile the frame, whose clear colour is what their
    fill would be (CPU-rendered GL fills ~150 million pixels a second, and the panes'
    backgrounds were a million of them a frame). A floating one keeps its fill."""
    window = imgui.internal.find_window_by_name(f"###{pane}")
    return window is not None and window.dock_node is not None and window.dock_id != 0


def controls(state, rect) -> None:
    begin_panel(state, "controls", rect)
    footer = REFUSAL_LINES * imgui.get_text_line_height_with_spacing() + imgui.get_style().item_spacing.y
    imgui.begin_child("fields", (0, -footer))
    imgui.push_item_width(field_width())
    _fields(state)
    imgui.pop_item_width()
    imgui.end_child()
    refusal_line(state)
    imgui.end()


def field_width() -> float:
    """The fields' width: what the widest label leaves, but never less than 62% of the panel
    (the numbers come first; ImGui's default is 65%)."""
    avail = imgui.get_content_region_avail().x
    label = max(imgui.calc_text_size(text).x for text in WIDEST_LABELS) + imgui.get_style().item_inner_spacing.x
    return max(avail - label - imgui.get_style().scrollbar_size, 0.62 * avail)


def refusal_line(state) -> None:
    """Why the last change was not taken, in the space left at the panel's foot (the
    whole text in a tooltip if it is longer)."""
    imgui.begin_child("refusal", (0, 0), 0, imgui.WindowFlags_.no_scrollbar)
    if state.message:
        imgui.push_style_color(imgui.Col_.text, REFUSAL_COLOUR[state.theme])
        imgui.text_wrapped(shown(f"Not applied: {state.message}"))
        imgui.pop_style_color()
        if imgui.is_window_hovered():
            imgui.begin_tooltip()
            imgui.push_text_wrap_pos(imgui.get_font_size() * 40)
            imgui.text_unformatted(shown(state.message))
            imgui.pop_text_wrap_pos()
            imgui.end_tooltip()
    else:
        imgui.text_disabled("Every edit is checked as a scene file is.")
    imgui.end_child()


def _fields(state) -> None:
    if imgui.collapsing_header("Camera: the VCS (slides 2-12)", imgui.TreeNodeFlags_.default_open):
        _camera(state)
    if imgui.collapsing_header("Rendering (slides 24, 30-31)", imgui.TreeNodeFlags_.default_open):
        _rendering(state)
    if state.scene.lights and imgui.collapsing_header("Lights"):
        for k, light in enumerate(state.scene.lights):
            changed, p = imgui.drag_float3(f"L{k} position", list(light.position), 0.05, 0.0, 0.0,
                                           number_format(light.position))
            if changed:
                state.set_light(k, f"L{k} position", position=typed(light.position, p))
            changed, c = imgui.color_edit3(f"L{k} intensity", list(light.intensity))
            if changed:
                state.set_light(k, f"L{k} intensity", intensity=typed(light.intensity, c))
    if state.scene.materials and imgui.collapsing_header("Materials"):
        for name, m in state.scene.materials.items():
            if imgui.tree_node(f"{name}"):
                _material(state, name, m)
                imgui.tree_pop()
    if imgui.collapsing_header("Convergence (slides 30-31)", imgui.TreeNodeFlags_.default_open):
        convergence_plot(state.progressive.progress, state.theme)


def _camera(state) -> None:
    cam = state.scene.camera
    _camera_field(state, "VRP r", "vrp", cam.vrp)
    _camera_field(state, "VPN n", "vpn", cam.vpn)
    # Dragged, not a slider: a slider's handle would sit on the digits; double-click to type.
    changed, (phi, theta) = imgui.drag_float2("phi, theta", list(state.angles), 0.5, -360.0, 360.0, "%.1f°", CLAMP)
    if changed:
        state.set_angles(decimal(phi), decimal(theta), "phi, theta")
    _camera_field(state, "up", "up", cam.up)
    changed, window = imgui.input_float4("window wl wr wb wt", imgui.ImVec4(*cam.window), number_format(cam.window),
                                         imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_camera(window=typed(cam.window, (window.x, window.y, window.z, window.w)))
    _camera_field(state, "eye (VCS)", "eye", cam.eye)
    imgui.text_disabled("derived: u = n x v, M rows u, v, n")
    for name, row in zip("uvn", cam.M):
        imgui.text(f"  {name} = {rgb(row, 3)}")
    imgui.text(f"  eye (WCS) = e M + r = {rgb(cam.eye_world, 1 if max(map(abs, cam.eye_world)) >= 1e4 else 3)}")


def number_format(values) -> str:
    """Three decimals, fewer for large numbers, so that a field still shows them whole (a
    scene 100,000 units out showed "100000.00" cut off)."""
    biggest = max((abs(float(v)) for v in values), default=0.0)
    return "%.3f" if biggest < 1e4 else "%.1f" if biggest < 1e6 else "%.4g"


def _camera_field(state, label: str, key: str, value) -> None:
    changed, x = imgui.input_float3(label, list(value), number_format(value), imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_camera(**{key: typed(value, x)})


def typed(old, new) -> tuple:
    """The boxes of a field hold float32: a box the user did not change keeps its value,
    a changed one takes what was typed (see :func:`decimal`)."""
    return tuple(float(o) if np.float32(o) == np.float32(n) else decimal(n) for o, n in zip(old, new))


def decimal(x: float) -> float:
    """The shortest decimal a float32 box or slider holds, as the float64 it reads as:
    2.4 typed stays 2.4, not 2.4000000953674316."""
    return float(str(np.float32(x)))


def _rendering(state) -> None:
    r, img = state.scene.render, state.scene.image
    changed, size = imgui.input_int2("width, height", [img.width, img.height], imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_render(width=int(size[0]), height=int(size[1]))
    changed, depth = imgui.slider_int("max_depth", r.max_depth, 0, 12, "%d", CLAMP)
    if changed:
        state.set_render("max_depth", max_depth=depth)
    changed, tau = imgui.slider_float("min_contribution", r.min_contribution, 0.0, 0.5, "%.3f", CLAMP)
    if changed:
        state.set_render("min_contribution", min_contribution=decimal(tau))
    current = SAMPLES.index(r.samples_per_pixel) if r.samples_per_pixel in SAMPLES else 0
    changed, k = imgui.combo("samples per pixel", current, [f"{n} ({math.isqrt(n)}x{math.isqrt(n)})" for n in SAMPLES])
    if changed:
        state.set_render(samples_per_pixel=SAMPLES[k])
    changed, jitter = imgui.checkbox("jittered samples", r.sampler == "jitter")
    if changed:
        state.set_render(sampler="jitter" if jitter else "grid")


def convergence_plot(progress, theme: str) -> None:
    """How much each pass changed the image as shown (8-bit levels, RMS, log scale) while it
    converges: once under one level, more samples change little a student could see."""
    changes = progress.changes
    imgui.push_style_color(imgui.Col_.text, imgui.get_style_color_vec4(imgui.Col_.text_disabled))
    imgui.text_wrapped("how much each pass changed the image, in 8-bit levels (RMS):")   # wraps, never cut
    imgui.pop_style_color()
    height = 7 * imgui.get_text_line_height_with_spacing()
    flags = implot.Flags_.no_legend | implot.Flags_.no_menus | implot.Flags_.no_box_select | implot.Flags_.no_mouse_text
    if not implot.begin_plot("##convergence", (-1, height), flags):
        return
    rms = [max(c.rms, 1e-2) for c in changes]
    implot.setup_axes("pass", "")
    implot.setup_axis_scale(implot.ImAxis_.y1, implot.Scale_.log10)
    # fixed limits (a few passes, then all of them; one level and every point in view)
    last = max(len(changes) + 2, 5)
    implot.setup_axis_limits(implot.ImAxis_.x1, 1.0, float(last), implot.Cond_.always)
    step = max(1, last // 8)                         # whole passes, at most about 8 ticks
    implot.setup_axis_ticks(implot.ImAxis_.x1, [float(k) for k in range(step, last + 1, step)])
    implot.setup_axis_limits(implot.ImAxis_.y1, min([0.5, *rms]) / 2, max([2.0, *rms]) * 2, implot.Cond_.always)
    implot.setup_axis_format(implot.ImAxis_.x1, "%g")
    one = implot.Spec()
    one.flags, one.line_color, one.line_weight = implot.InfLinesFlags_.horizontal, imgui.ImVec4(*PLOT_LINE[theme]), 2.0
    implot.plot_inf_lines("one level", np.array([1.0]), one)
    implot.plot_text("1 level", 2.0, 1.0, (imgui.calc_text_size("1 level").x / 2 + 4, -imgui.get_text_line_height() / 2))
    if changes:
        xs = np.arange(2, len(changes) + 2, dtype=np.float64)        # pass 1 (coarse) has no before
        ys = np.array(rms)
        line = implot.Spec()
        line.marker, line.marker_size, line.line_weight = implot.Marker_.circle, 3.0, 2.0
        implot.plot_line("RMS change", xs, ys, line)
        if implot.is_plot_hovered():
            k = int(round(implot.get_plot_mouse_pos().x)) - 2
            if 0 <= k < len(changes):
                c = changes[k]
                imgui.set_tooltip(f"pass {k + 2} ({c.name}): RMS {c.rms:.2f} levels, largest {c.largest}")
    implot.end_plot()


def _material(state, name: str, m) -> None:
    changed, c = imgui.color_edit3("color Od", list(m.color))
    if changed:
        state.set_material(name, f"{name} color", color=typed(m.color, c))
    for key, low, top in MATERIAL_SLIDERS:
        changed, x = imgui.slider_float(key, getattr(m, key), low, top, "%.3f", CLAMP)
        if changed:
            state.set_material(name, f"{name} {key}", **{key: decimal(x)})


def progress_line(state, timing: bool = True) -> None:
    """The image's progress bar, and the pixel on show (or the one being traced); ``timing``
    False (snapshots) leaves out the figures the clock decides (rays per second, seconds left)."""
    p = state.progressive.progress
    if getattr(p, "error", None):
        imgui.text_wrapped(shown(f"tracer error: {p.error}"))
        return
    left = "done" if p.done else f"{p.seconds_left:.1f} s left" if p.seconds_left is not None and timing else ""
    rate = f"{p.rays_per_second / 1e6:.1f} Mrays/s  " if timing else ""
    overlay = f"{p.pass_name}  {100 * p.fraction:.0f}%  {rate}{left}"
    if p.state == "starting":            # as short as a narrow or projected pane needs (the bar cuts text)
        long = "loading the tracer (its first run on a machine compiles it: about 30 s)"
        fits = imgui.calc_text_size(long).x + 2 * imgui.get_style().frame_padding.x <= imgui.get_content_region_avail().x
        overlay = long if fits else "loading the tracer (first run: ~30 s)"
    imgui.progress_bar(p.fraction, imgui.ImVec2(-1, 0), overlay)
    if state.tracing and state.pixel is not None:
        imgui.text_wrapped(f"tracing pixel ({state.pixel[0]}, {state.pixel[1]})...   arrows: step the pixel")
    elif state.pixel is not None and state.tree is not None:
        i, j = state.tree.pixel
        imgui.text_wrapped(f"pixel ({i}, {j})  I = {rgb(state.tree.color)}   arrows: step the pixel")
    else:
        imgui.text_disabled("click a pixel to see its ray tree")
