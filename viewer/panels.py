"""The viewer's Controls panel (camera, rendering, lights, materials) and the image
pane's progress line.

Each function draws for a :class:`viewer.state.ViewerState` and changes it only through
its public methods; a slider passes its label as the edit's ``gesture``, so a drag is
one undo step.
"""

from __future__ import annotations

import math

from imgui_bundle import imgui

from tracer.camera import angles_to_vpn
from viewer.explain import rgb

FIXED = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse)
SAMPLES = [1, 4, 9, 16]      # k × k grids (slide 31)
MATERIAL_SLIDERS = (("ka", 1.0), ("kd", 1.0), ("ks", 1.0), ("kr", 1.0), ("kt", 1.0), ("ior", 2.5), ("shininess", 256.0))


def begin_panel(title: str, rect) -> None:
    x, y, w, h = rect
    imgui.set_next_window_pos((x, y))
    imgui.set_next_window_size((w, h))
    imgui.begin(title, None, FIXED)


def controls(state, rect) -> None:
    begin_panel("Controls", rect)
    if state.message:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.45, 0.3, 1.0))
        imgui.text_wrapped(f"Not applied: {state.message}")
        imgui.pop_style_color()
    if imgui.collapsing_header("Camera: the VCS (slides 2-12)", imgui.TreeNodeFlags_.default_open):
        _camera(state)
    if imgui.collapsing_header("Rendering (slides 24, 30-31)", imgui.TreeNodeFlags_.default_open):
        _rendering(state)
    if state.scene.lights and imgui.collapsing_header("Lights"):
        for k, light in enumerate(state.scene.lights):
            changed, p = imgui.drag_float3(f"L{k} position", list(light.position), 0.05)
            if changed:
                state.set_light(k, f"L{k} position", position=tuple(p))
            changed, c = imgui.color_edit3(f"L{k} intensity", list(light.intensity))
            if changed:
                state.set_light(k, f"L{k} intensity", intensity=tuple(c))
    if state.scene.materials and imgui.collapsing_header("Materials"):
        for name, m in state.scene.materials.items():
            if imgui.tree_node(f"{name}"):
                _material(state, name, m)
                imgui.tree_pop()
    imgui.end()


def _camera(state) -> None:
    cam = state.scene.camera
    _camera_field(state, "VRP r", "vrp", cam.vrp)
    _camera_field(state, "VPN n", "vpn", cam.vpn)
    phi = math.degrees(math.acos(max(-1.0, min(1.0, cam.n[2]))))
    theta = math.degrees(math.atan2(cam.n[1], cam.n[0]))
    changed, (phi2, theta2) = imgui.slider_float2("phi, theta", [phi, theta], -180.0, 180.0, "%.1f")
    if changed:
        state.set_camera("phi, theta", vpn=angles_to_vpn(phi2, theta2))
    _camera_field(state, "up", "up", cam.up)
    changed, window = imgui.input_float4("window wl wr wb wt", imgui.ImVec4(*cam.window), "%.3f",
                                         imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_camera(window=(window.x, window.y, window.z, window.w))
    _camera_field(state, "eye (VCS)", "eye", cam.eye)
    imgui.text_disabled("derived: u = n x v, M rows u, v, n")
    for name, row in zip("uvn", cam.M):
        imgui.text(f"  {name} = {rgb(row, 3)}")
    imgui.text(f"  eye (WCS) = e M + r = {rgb(cam.eye_world, 3)}")


def _camera_field(state, label: str, key: str, value) -> None:
    changed, x = imgui.input_float3(label, list(value), "%.3f", imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_camera(**{key: tuple(x)})


def _rendering(state) -> None:
    r, img = state.scene.render, state.scene.image
    changed, size = imgui.input_int2("width, height", [img.width, img.height], imgui.InputTextFlags_.enter_returns_true)
    if changed:
        state.set_render(width=int(size[0]), height=int(size[1]))
    changed, depth = imgui.slider_int("max_depth", r.max_depth, 0, 12)
    if changed:
        state.set_render("max_depth", max_depth=depth)
    changed, tau = imgui.slider_float("min_contribution", r.min_contribution, 0.0, 0.5, "%.3f")
    if changed:
        state.set_render("min_contribution", min_contribution=tau)
    current = SAMPLES.index(r.samples_per_pixel) if r.samples_per_pixel in SAMPLES else 0
    changed, k = imgui.combo("samples per pixel", current, [f"{n} ({math.isqrt(n)}x{math.isqrt(n)})" for n in SAMPLES])
    if changed:
        state.set_render(samples_per_pixel=SAMPLES[k])
    changed, jitter = imgui.checkbox("jittered samples", r.sampler == "jitter")
    if changed:
        state.set_render(sampler="jitter" if jitter else "grid")


def _material(state, name: str, m) -> None:
    changed, c = imgui.color_edit3("color Od", list(m.color))
    if changed:
        state.set_material(name, f"{name} color", color=tuple(c))
    for key, top in MATERIAL_SLIDERS:
        changed, x = imgui.slider_float(key, getattr(m, key), 0.01 if key == "ior" else 0.0, top, "%.3f")
        if changed:
            state.set_material(name, f"{name} {key}", **{key: x})


def progress_line(state, timing: bool = True) -> None:
    """The image's progress bar, and the pixel on show (or the one being traced); ``timing``
    False (snapshots) leaves out the figures the clock decides (rays per second, seconds left)."""
    p = state.progressive.progress
    if getattr(p, "error", None):
        imgui.text_wrapped(f"tracer error: {p.error}")
        return
    left = "done" if p.done else f"{p.seconds_left:.1f} s left" if p.seconds_left is not None and timing else ""
    rate = f"{p.rays_per_second / 1e6:.1f} Mrays/s  " if timing else ""
    overlay = f"{p.pass_name}  {100 * p.fraction:.0f}%  {rate}{left}"
    if p.state == "starting":
        overlay = "loading the tracer (its first run on a machine compiles it: about 20 s)"
    imgui.progress_bar(p.fraction, imgui.ImVec2(-1, 0), overlay)
    if state.tracing and state.pixel is not None:
        imgui.text(f"tracing pixel ({state.pixel[0]}, {state.pixel[1]})...   arrows: step the pixel")
    elif state.pixel is not None and state.tree is not None:
        i, j = state.tree.pixel
        imgui.text(f"pixel ({i}, {j})  I = {rgb(state.tree.color)}   arrows: step the pixel")
    else:
        imgui.text_disabled("click a pixel to see its ray tree")
