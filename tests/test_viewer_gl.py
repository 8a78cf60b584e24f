"""The GL foundation of the viewer (viewer/gl): one frame drawn offscreen (EGL) and in a window.

Offscreen tests pin the backend: Mesa llvmpipe through EGL, else they skip.
Window tests start their own Xvfb and skip when it (or xdotool) is not installed.
The GL context is made in one place, ``gl_target``, which checks ``ctx.error``
before and after.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

moderngl = pytest.importorskip("moderngl")
imgui = pytest.importorskip("imgui_bundle").imgui

from viewer.gl import demo  # noqa: E402

from conftest import gl_target  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIZE = (640, 360)


def render_demo(size=SIZE, scale=1.0, frames=3):
    """Draw the demo frame ``frames`` times; return (rgb, frame) with the widget rects."""
    frame = demo.DemoFrame()
    with gl_target(size, scale) as target:
        for _ in range(frames):
            target.draw_frame(frame)
        return target.read_rgb(), frame


def ndc_pixel(x, y, size=SIZE):
    """(row, col) of clip-space point (x, y), top row first."""
    w, h = size
    return int((1 - y) / 2 * h), int((x + 1) / 2 * w)


def region(rgb, rect, scale=1.0):
    """Pixels of an ImGui rect (x0, y0, x1, y1) given in points."""
    x0, y0, x1, y1 = (int(round(v * scale)) for v in rect)
    return rgb[y0:y1, x0:x1].astype(int)


@pytest.fixture(scope="module")
def demo_image():
    return render_demo()


# Clip-space points: inside both triangles, far only, near only, neither.
OVERLAP, FAR_ONLY, NEAR_ONLY, BACKGROUND = (0.65, 0.0), (0.9, 0.7), (0.3, -0.6), (-0.1, -0.9)


def check_triangles(rgb, size=SIZE):
    assert tuple(rgb[ndc_pixel(*NEAR_ONLY, size)]) == demo.NEAR_RGB
    assert tuple(rgb[ndc_pixel(*FAR_ONLY, size)]) == demo.FAR_RGB
    # The near triangle is drawn first: only the depth test keeps it on top.
    assert tuple(rgb[ndc_pixel(*OVERLAP, size)]) == demo.NEAR_RGB
    clear = np.round(np.array(demo.CLEAR) * 255)
    assert np.abs(rgb[ndc_pixel(*BACKGROUND, size)] - clear).max() <= 1


def check_checker(rgb, rect, scale=1.0):
    """Each of the 8x8 cells has its colour, top-left cell white (the uv flip works)."""
    x0, y0, x1, y1 = (v * scale for v in rect)
    cell_w, cell_h = (x1 - x0) / 8, (y1 - y0) / 8
    for i in range(8):
        for j in range(8):
            pixel = rgb[int(y0 + (i + 0.5) * cell_h), int(x0 + (j + 0.5) * cell_w)]
            assert tuple(pixel) == demo.CHECKER_RGB[(i + j) % 2], (i, j)


def test_demo_triangles_with_depth_test(demo_image):
    rgb, _ = demo_image
    assert rgb.shape == (360, 640, 3) and rgb.dtype == np.uint8
    check_triangles(rgb)


def test_imgui_window_text_and_button_are_drawn(demo_image):
    rgb, frame = demo_image
    clear = np.round(np.array(demo.CLEAR) * 255)
    window = region(rgb, frame.rects["window"])
    assert (np.abs(window - clear).max(axis=2) > 3).mean() > 0.9  # background drawn
    text = region(rgb, frame.rects["text"])
    assert (text.min(axis=2) > 200).sum() > 20       # white glyph pixels ...
    assert (text.max(axis=2) < 80).sum() > 20        # ... on the dark window background
    button = region(rgb, frame.rects["button"]).reshape(-1, 3).mean(axis=0)
    assert button[2] > button[0] + 30                # ImGui's blue button colour


def test_app_texture_shown_with_imgui_image(demo_image):
    rgb, frame = demo_image
    x0, y0, x1, y1 = frame.rects["image"]
    assert (x1 - x0, y1 - y0) == (96, 96)
    check_checker(rgb, frame.rects["image"])


def test_hidpi_scale_doubles_pixels_not_points(demo_image):
    _, frame1 = demo_image
    rgb2, frame2 = render_demo(size=(1280, 720), scale=2.0)
    # layout in points is unchanged (text advances, rounded at the baked pixel size, within 1 point)
    assert frame2.rects.keys() == frame1.rects.keys()
    for key, rect in frame1.rects.items():
        assert np.allclose(frame2.rects[key], rect, atol=1.0), key
    check_triangles(rgb2, size=(1280, 720))
    check_checker(rgb2, frame2.rects["image"], scale=2.0)
    text = region(rgb2, frame2.rects["text"], scale=2.0)
    assert (text.min(axis=2) > 200).sum() > 80       # glyphs rasterised at 2x


def test_font_atlas_made_through_texture_protocol():
    with gl_target() as target:
        target.draw_frame(demo.DemoFrame())
        textures = list(imgui.get_platform_io().textures)
        assert textures, "ImGui asked for no texture (font atlas)"
        for tex in textures:
            assert tex.status == imgui.ImTextureStatus.ok
            assert tex.tex_id in target.renderer.textures
            assert target.renderer.textures[tex.tex_id].size == (tex.width, tex.height)


def test_button_click_through_io_events_offscreen():
    frame = demo.DemoFrame()
    with gl_target() as target:
        target.draw_frame(frame)
        x0, y0, x1, y1 = frame.rects["button"]
        target.io.add_mouse_pos_event((x0 + x1) / 2, (y0 + y1) / 2)
        target.draw_frame(frame)
        target.io.add_mouse_button_event(0, True)
        target.draw_frame(frame)
        target.io.add_mouse_button_event(0, False)
        target.draw_frame(frame)
        assert frame.clicks == 1


# --- a real GLFW window under Xvfb ----------------------------------------------------------


def run_demo(display, *args):
    env = dict(os.environ, DISPLAY=display)
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.Popen([sys.executable, "-m", "viewer.gl.demo", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_window_screenshot_under_xvfb(xvfb_display, tmp_path, demo_image):
    from PIL import Image

    out = tmp_path / "window.png"
    proc = run_demo(xvfb_display, "--frames", "5", "--screenshot", str(out))
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    rgb = np.asarray(Image.open(out).convert("RGB"))
    assert rgb.shape == (360, 640, 3)
    check_triangles(rgb)
    # Same drawing code, same driver family: the window matches the offscreen frame.
    offscreen, _ = demo_image
    assert (np.abs(rgb.astype(int) - offscreen).max(axis=2) > 1).mean() < 0.001


def test_window_input_and_resize_under_xvfb(xvfb_display, tmp_path):
    """xdotool clicks the button, resizes the window, presses Esc; the last frame fills it."""
    from PIL import Image

    if shutil.which("xdotool") is None:
        pytest.skip("xdotool not installed (apt-get install -y xdotool)")
    env = dict(os.environ, DISPLAY=xvfb_display)
    out = tmp_path / "resized.png"
    proc = run_demo(xvfb_display, "--screenshot", str(out))
    try:
        wid = subprocess.run(["xdotool", "search", "--sync", "--name", "raytree GL demo"],
                             env=env, capture_output=True, text=True, timeout=30).stdout.split()[0]
        time.sleep(0.5)  # let the first frames lay the panel out
        _, frame = render_demo(frames=1)
        x0, y0, x1, y1 = frame.rects["button"]
        centre = [str(int((x0 + x1) / 2)), str(int((y0 + y1) / 2))]
        # No window manager: keys go to the window under the pointer, so it stays there.
        for cmd in (["mousemove", "--window", wid, *centre], ["click", "1"],
                    ["windowsize", wid, "900", "500"], ["key", "Escape"]):
            subprocess.run(["xdotool", *cmd], env=env, check=True, timeout=10)
            time.sleep(0.4)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert "clicks: 1" in stdout
    rgb = np.asarray(Image.open(out).convert("RGB"))
    assert rgb.shape == (500, 900, 3)
    check_triangles(rgb, size=(900, 500))  # viewport follows the new framebuffer size


def test_an_edit_that_keeps_the_objects_keeps_their_buffers_and_takes_the_new_colours():
    """A material slider on a mesh scene: the objects are the same (viewer.edits keeps
    them), so their vertex buffers stay; the edited colour reaches the uniforms; a moved
    light changes the scene's extent, so only the plane (drawn around it) is made anew."""
    import tracer
    from viewer.edits import with_light, with_material
    from viewer.gl.scene_renderer import SceneRenderer

    knot = tracer.load_scene(Path(tracer.DEFAULT_SCENE).parent / "knot.toml")
    name = knot.objects[0].material
    assert name in knot.materials
    with gl_target((64, 64)) as target:
        renderer = SceneRenderer(target.ctx)
        try:
            renderer.set_scene(knot)
            before = [mesh["vao"] for mesh in renderer.meshes]
            renderer.set_scene(with_material(knot, name, color=(0.1, 0.9, 0.2)))
            assert [mesh["vao"] for mesh in renderer.meshes] == before
            assert renderer.meshes[0]["uniforms"]["color"] == (0.1, 0.9, 0.2)
            far = with_light(knot, 0, position=(0.0, 60.0, 0.0))
            renderer.set_scene(far)
            kept = [mesh["vao"] is old for mesh, old in zip(renderer.meshes, before)]
            planes = [tracer.shapes.of(o.shape).bounds(o.shape) is None for o in far.objects]
            assert kept == [not plane for plane in planes] and any(planes)
        finally:
            renderer.release()
