"""Lessons in the viewer: every step of every lesson snapshots offscreen (EGL) with its
Markdown drawn, and a lesson plays in a real GLFW window under Xvfb with the presenter keys."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("moderngl")
from lessons import lesson_paths  # noqa: E402
from lessons.format import load_lesson  # noqa: E402
from viewer import lesson_panel  # noqa: E402
from viewer.app import layout_for  # noqa: E402
from viewer.lesson_cli import snapshot_lesson  # noqa: E402

from conftest import gl_target  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIZE = (1024, 576)


def text_pixels(rgb, rect) -> int:
    """Pixels much brighter than the dark theme's panel background: drawn text."""
    x, y, w, h = (int(v) for v in rect)
    return int((rgb[y:y + h, x:x + w].astype(int).min(axis=2) > 170).sum())


@pytest.fixture(scope="module")
def egl():
    with gl_target((64, 64)):
        pass                                      # skips unless EGL on llvmpipe works here


@pytest.mark.slow
@pytest.mark.parametrize("path", lesson_paths(), ids=lambda p: p.stem)
def test_every_step_of_every_lesson_snapshots_offscreen(egl, tmp_path, path):
    from PIL import Image

    lesson = load_lesson(path)
    pngs = snapshot_lesson(lesson, tmp_path, SIZE)
    assert [p.name for p in pngs] == [f"{lesson.name}-step{k:02d}.png" for k in range(1, len(lesson.steps) + 1)]
    lay = layout_for(*SIZE, lesson=True)
    panel = lay.lesson
    for png in pngs:
        rgb = np.asarray(Image.open(png).convert("RGB"))
        assert rgb.shape == (SIZE[1], SIZE[0], 3)
        assert text_pixels(rgb, panel) > 1500, f"{png.name}: no step text in the lesson panel"
        x, y, w, h = (int(v) for v in lay.image)
        assert rgb[y + 40:y + h - 60, x + 10:x + w - 10].std() > 10, f"{png.name}: the image pane is empty"


def test_the_markdown_is_drawn_by_rich_md_in_the_egl_target(egl, tmp_path):
    """A heading in Markdown is drawn larger than body text: the panel's first text line
    is taller with rich_md than a plain imgui.text line would be."""
    from PIL import Image

    lesson = load_lesson(lesson_paths()[0])
    png = snapshot_lesson(lesson, tmp_path, (1600, 900), steps=[1])[0]
    rgb = np.asarray(Image.open(png).convert("RGB"))
    panel = layout_for(1600, 900, lesson=True).lesson
    x, y, w, h = (int(v) for v in panel)
    rows = np.flatnonzero((rgb[y:y + h, x:x + w].astype(int).min(axis=2) > 200).sum(axis=1) > 0)
    runs = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)      # text lines, top to bottom
    tallest = max(len(r) for r in runs)
    assert tallest >= 16, f"no heading-sized line (tallest text line {tallest} px)"
    assert text_pixels(rgb, panel) > 4000


def test_a_lesson_plays_in_a_window_with_the_presenter_keys(xvfb_display, tmp_path):
    """`raytree lesson 04` under Xvfb: →, Space, ← and PageDown move through the steps; Ctrl+Q
    quits and says where the lesson was left."""
    for tool in ("xdotool", "import"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} not installed (apt-get install -y xdotool imagemagick)")
    from PIL import Image

    env = dict(os.environ, DISPLAY=xvfb_display)
    shot = tmp_path / "lesson.png"
    proc = subprocess.Popen([sys.executable, "-m", "viewer.cli", "lesson", "04", "--size", "1280x720",
                             "--seconds", "240", "--screenshot", str(shot)],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", "raytree"],
                               env=env, capture_output=True, text=True, timeout=60)
        assert found.returncode == 0, found.stderr
        window = found.stdout.split()[0]
        lay = layout_for(1280, 720, lesson=True)
        x, y, w, h = lay.scene
        subprocess.run(["xdotool", "mousemove", "--window", window, str(int(x + w / 2)), str(int(y + h / 2))],
                       env=env, check=True)
        deadline = time.monotonic() + 120         # the first run on a machine compiles the kernel
        while True:
            grab = tmp_path / "grab.png"
            subprocess.run(["import", "-window", window, str(grab)], env=env, check=True, timeout=30)
            panel = lay.lesson
            if text_pixels(np.asarray(Image.open(grab).convert("RGB")), panel) > 1500:
                break
            assert time.monotonic() < deadline, "the lesson panel never showed"
            time.sleep(0.5)
        for key in ("Right", "space", "Left", "Next"):     # 1 → 2 → 3 → 2 → 3
            subprocess.run(["xdotool", "key", key], env=env, check=True)
            time.sleep(0.6)
        subprocess.run(["xdotool", "key", "ctrl+q"], env=env, check=True)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert "04-pixels-to-rays: left at step 3 of 5" in stderr, stderr
    rgb = np.asarray(Image.open(shot).convert("RGB"))
    assert rgb.shape == (720, 1280, 3)
