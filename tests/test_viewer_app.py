"""The whole viewer frame: offscreen through EGL (`raytree snapshot`) and in a real GLFW
window under Xvfb, with a pixel clicked and its ray tree drawn."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("moderngl")
import tracer  # noqa: E402
from viewer.app import Viewer, layout_for  # noqa: E402
from viewer.cli import take_snapshot  # noqa: E402
from viewer.state import ViewerState  # noqa: E402

from conftest import HeldTrace, gl_target  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PRIMARY = np.array([0x56, 0xB4, 0xE9])      # the dark theme's primary-ray colour


def colour_count(rgb, rect, colour, tolerance=12):
    x, y, w, h = (int(v) for v in rect)
    block = rgb[y:y + h, x:x + w].astype(int)
    return int((np.abs(block - colour).max(axis=2) <= tolerance).sum())


@pytest.fixture(scope="module")
def snapshots(tmp_path_factory):
    with gl_target((64, 64)):
        pass                                          # skips unless EGL on llvmpipe works here
    out = tmp_path_factory.mktemp("snap")
    scene = tracer.load_scene()
    plain = take_snapshot(scene, out / "plain.png", (1600, 900))
    picked = take_snapshot(scene, out / "picked.png", (1600, 900), pixel=(100, 150))
    return plain.rgb, picked.rgb, picked


def test_the_snapshot_draws_the_scene_the_frame_and_the_filled_image(snapshots):
    plain, _, _ = snapshots
    assert plain.shape == (900, 1600, 3)
    lay = layout_for(1600, 900)
    image_pane = lay.image
    # The traced image fills the image pane: sky blue and the red checker squares are there.
    sky = (np.array([0.35, 0.6, 0.95]) * 255).round()
    assert colour_count(plain, image_pane, sky, 3) > 10_000
    assert colour_count(plain, image_pane, (230, 26, 26), 40) > 5_000
    # The 3D pane shows the checkered floor (as the GL preview draws it).
    assert colour_count(plain, lay.scene, (230, 26, 26), 60) > 2_000


def test_a_selected_pixel_draws_its_ray_tree_in_3d(snapshots):
    plain, picked, shot = snapshots
    lay = layout_for(1600, 900)
    assert shot.tree is not None and shot.tree.pixel == (100, 150)
    before = colour_count(plain, lay.scene, PRIMARY)
    after = colour_count(picked, lay.scene, PRIMARY)
    assert after > before + 50, (before, after)           # the primary ray is drawn
    # ... and the tree diagram has its nodes, where it was empty before.
    assert colour_count(picked, lay.diagram, PRIMARY) > colour_count(plain, lay.diagram, PRIMARY) + 20


def test_a_frame_never_waits_for_a_tree_and_shows_it_once_traced(monkeypatch, whitted):
    """The tree is held on the worker: frames go on being drawn, saying "tracing"; the
    frame after it is released polls it in and draws it."""
    held = HeldTrace([(30, 20)])
    with gl_target((800, 450)) as target:
        state = ViewerState(whitted.with_settings(width=64, height=48))
        viewer = Viewer(state)
        try:
            assert state.wait_idle(120) and state.wait_image(60)
            monkeypatch.setattr("viewer.jobs.trace_pixel", held)
            target.draw_frame(viewer.frame)
            empty = target.read_rgb()
            assert viewer.renderer.draft_when_moving         # a window: many lines drawn lighter while moving
            state.select_pixel((30, 20))
            held.wait_entered((30, 20))
            for _ in range(3):
                target.draw_frame(viewer.frame)        # returns while the tree is held
            assert state.tracing and state.tree is None and viewer.frame_interval() == 1 / 30   # soon, to show it
            held.release((30, 20))
            deadline = time.monotonic() + 30
            while state.tree is None:                  # the frame itself polls the worker
                assert time.monotonic() < deadline, "the tree never arrived"
                time.sleep(0.01)
                target.draw_frame(viewer.frame)
            target.draw_frame(viewer.frame)
            drawn = target.read_rgb()
        finally:
            viewer.close()
            state.close()
    lay = layout_for(800, 450)
    assert colour_count(drawn, lay.diagram, PRIMARY) > colour_count(empty, lay.diagram, PRIMARY) + 20
    assert colour_count(drawn, lay.scene, PRIMARY) > colour_count(empty, lay.scene, PRIMARY) + 20


def test_snapshot_command_writes_a_png(tmp_path):
    run = subprocess.run([sys.executable, "-m", "viewer.cli", "snapshot", str(tracer.DEFAULT_SCENE), "-o",
                          str(tmp_path), "--size", "800x450", "--pixel", "5", "6"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    from PIL import Image
    assert Image.open(tmp_path / "whitted.png").size == (800, 450)
    bad = subprocess.run([sys.executable, "-m", "viewer.cli", "snapshot", str(tracer.DEFAULT_SCENE), "-o",
                          str(tmp_path), "--pixel", "999", "0"], capture_output=True, text=True)
    assert bad.returncode == 2 and "outside the 320x240 image" in bad.stderr


def test_view_without_a_display_says_so():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    run = subprocess.run([sys.executable, "-m", "viewer.cli", "view"], capture_output=True, text=True, env=env)
    assert run.returncode == 2 and "no display" in run.stderr and "Traceback" not in run.stderr


def test_the_window_opens_and_a_click_shows_the_ray_tree(xvfb_display, tmp_path):
    """`raytree view` in a real GLFW window: once the image shows, xdotool clicks it; the
    pixel's ray tree appears; Ctrl+Q quits, saving the last frame."""
    for tool in ("xdotool", "import"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} not installed (apt-get install -y xdotool imagemagick)")
    from PIL import Image

    env = dict(os.environ, DISPLAY=xvfb_display)
    shot = tmp_path / "window.png"
    lay = layout_for(1280, 720)
    sky = (np.array([0.35, 0.6, 0.95]) * 255).round()
    proc = subprocess.Popen([sys.executable, "-m", "viewer.cli", "view", "--size", "1280x720",
                             "--seconds", "240", "--screenshot", str(shot)],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", "raytree"],
                               env=env, capture_output=True, text=True, timeout=60)
        assert found.returncode == 0, found.stderr
        window = found.stdout.split()[0]
        deadline = time.monotonic() + 120             # the first run on a machine compiles the kernel
        while True:
            grab = tmp_path / "grab.png"
            subprocess.run(["import", "-window", window, str(grab)], env=env, check=True, timeout=30)
            if colour_count(np.asarray(Image.open(grab).convert("RGB")), lay.image, sky, 3) > 5_000:
                break
            assert time.monotonic() < deadline, "the image never showed"
            time.sleep(0.5)
        x, y, w, h = lay.image
        subprocess.run(["xdotool", "mousemove", "--window", window, str(int(x + w / 2)), str(int(y + h / 2)),
                        "click", "1"], env=env, check=True)
        time.sleep(1.5)
        subprocess.run(["xdotool", "key", "ctrl+q"], env=env, check=True)   # XTEST: to the window under the pointer
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    rgb = np.asarray(Image.open(shot).convert("RGB"))
    assert rgb.shape == (720, 1280, 3)
    assert colour_count(rgb, lay.image, sky, 3) > 5_000
    assert colour_count(rgb, lay.diagram, PRIMARY) > 20, "no ray tree after the click"


def test_135_fast_up_presses_in_the_window_stop_when_the_keys_stop(xvfb_display, tmp_path):
    """Through GLFW's callbacks and the key queue: 135 Up presses from xdotool step the
    pixel a few times, and it stands still once the keys stop (it went on for 50 s)."""
    if shutil.which("xdotool") is None:
        pytest.skip("xdotool not installed (apt-get install -y xdotool)")
    import json

    env = dict(os.environ, DISPLAY=xvfb_display)
    proc = subprocess.Popen([sys.executable, "-m", "viewer.cli", "view", str(tracer.DEFAULT_SCENE), "--size", "1280x720",
                             "--pixel", "160", "200", "--seconds", "120"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    session = tmp_path / "raytree-session.json"

    def saved_pixel():
        session.unlink(missing_ok=True)
        subprocess.run(["xdotool", "key", "ctrl+s"], env=env, check=True)
        deadline = time.monotonic() + 30
        while not session.exists():
            assert time.monotonic() < deadline, "Ctrl+S wrote no session"
            time.sleep(0.1)
        return json.loads(session.read_text())["pixel"]

    try:
        found = subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", "raytree"],
                               env=env, capture_output=True, text=True, timeout=60)
        assert found.returncode == 0, found.stderr
        window = found.stdout.split()[0]
        subprocess.run(["xdotool", "mousemove", "--window", window, "5", "400"], env=env, check=True)
        time.sleep(2)
        assert saved_pixel() == [160, 200]
        subprocess.run(["xdotool", "key", "--delay", "4", *["Up"] * 135], env=env, check=True)
        time.sleep(2)
        first = saved_pixel()
        time.sleep(3)
        second = saved_pixel()
        subprocess.run(["xdotool", "key", "ctrl+q"], env=env, check=True)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    print(f"after 135 Up presses: pixel {first}, 3 s later {second}")
    assert first == second, f"the pixel went on stepping: {first} then {second}"
    assert first[0] == 160 and 200 - 135 < first[1] < 200, first


def test_the_controls_plot_how_much_each_pass_changed_the_image():
    """16 jittered samples: the Rendering section plots one point per pass after the first
    and the one-level line (implot); with one sample there is one point, and the line."""
    from viewer.panels import PLOT_LINE
    from viewer.snapshot import Options, snap_scene

    with gl_target((64, 64)):
        pass                                          # skips unless EGL on llvmpipe works here
    scene = tracer.load_scene().with_settings(width=96, height=72)
    line = (np.array(PLOT_LINE["light"][:3]) * 255).round()
    counts = {}
    for spp in (1, 16):
        shot = snap_scene(scene.with_settings(samples_per_pixel=spp, sampler="jitter"), Options((1600, 900), theme="light"))
        controls = layout_for(1600, 900).controls
        counts[spp] = colour_count(shot.rgb, controls, line, 30)
        assert counts[spp] > 100, f"no one-level line at spp {spp}"
    marker = np.array([0x4C, 0x72, 0xB0])          # implot's first colour (light), the changes' line
    assert colour_count(shot.rgb, controls, marker, 40) > 50


def test_number_fields_drop_decimals_for_large_coordinates_so_they_fit():
    from viewer.panels import number_format

    assert number_format((0.0, 1.0, 3.0)) == "%.3f" and number_format((-9999.9, 0.0, 1.0)) == "%.3f"
    assert number_format((99999.0, 100000.0, 100002.0)) == "%.1f"
    assert number_format((1e15, 0.0, 0.0)) == "%.4g" and number_format(()) == "%.3f"
    far = tracer.load_scene(tracer.loader.ASSETS / "scenes" / "far-away.toml")
    for v in far.camera.vrp:      # "100002.0": 8 characters, as "9999.000" (which fits)
        assert len(number_format(far.camera.vrp) % v) <= len("-9999.000")


def test_a_wide_tree_opens_at_its_root(tmp_path):
    """A deep glass tree is thousands of points wide, its root in the middle: the diagram
    opens scrolled to the root (the primary ray's node), not at a blank left edge."""
    with gl_target((64, 64)):
        pass
    deep = tracer.load_scene(ROOT / "assets" / "scenes" / "glass.toml").with_settings(max_depth=44, min_contribution=0.0)
    shot = take_snapshot(deep, tmp_path / "deep.png", (1600, 900), pixel=(120, 160))
    rays = sum(1 for _ in shot.tree.walk())
    assert rays > 2000                                     # wide: far more leaves than the pane holds
    assert colour_count(shot.rgb, layout_for(1600, 900).diagram, PRIMARY) > 20
