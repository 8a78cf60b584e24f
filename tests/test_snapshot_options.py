"""`raytree snapshot`'s options for slides: --scale, --pane, --view, --expand, --theme, and
what it refuses (docs/cli.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("moderngl")
import tracer  # noqa: E402
from viewer.app import pane_layout  # noqa: E402
from viewer.snapshot import Options, parse_expand, parse_view, snap_scene  # noqa: E402

import snapshot_check as check  # noqa: E402

SCENE = tracer.load_scene().with_settings(width=160, height=120)


def colour_count(rgb, rect, colour, tolerance=12) -> int:
    x, y, w, h = rect
    return int((np.abs(rgb[y:y + h, x:x + w].astype(int) - colour).max(axis=2) <= tolerance).sum())


def raytree(capsys, *args) -> tuple[int, str]:
    """`raytree snapshot ARGS` in this process: (exit status, stderr)."""
    from viewer.cli import main

    status = main(["snapshot", *args])
    return status, capsys.readouterr().err


@pytest.fixture(scope="module")
def drawn():
    if check.backend().tier != "pixels":
        pytest.skip(f"pixel checks on Mesa llvmpipe only ({check.backend().renderer or check.backend().why})")


def test_views_and_rays_are_parsed_as_a_teacher_writes_them():
    assert parse_view("eye") == "eye" and parse_view("200,30") == (200.0, 30.0)
    assert parse_view("200,30,12.5") == (200.0, 30.0, 12.5)
    for bad in ("200", "a,b", "1,2,0", "1,2,3,4", "nan,1"):
        with pytest.raises(ValueError, match="YAW,PITCH"):
            parse_view(bad)
    assert parse_expand("3") == 3 and parse_expand("primary/reflected") == ("primary", "reflected")
    for bad in ("reflected", "primary/shadow", "-1"):
        with pytest.raises(ValueError, match="primary/reflected"):
            parse_expand(bad)


def test_a_pane_alone_fills_the_frame():
    lay = pane_layout("tree", 800, 450)
    assert lay.diagram == (0, 0, 800, 450) and lay.scene == lay.inspector == (0, 0, 0, 0)
    assert pane_layout("lesson", 800, 450).lesson == (0, 0, 800, 450)


def test_view_expand_and_theme_reach_the_state():
    from viewer.geometry import scene_extent
    from viewer.style import FRAME_COLOUR

    shot = snap_scene(SCENE, Options((800, 450), pixel=(50, 75), view=(200.0, 30.0, 12.0),
                                     expand=("primary", "transmitted"), theme="light"), draw=False)
    kinds = shot.data["tree.kind"]
    assert kinds[0] == "primary" and "transmitted" in kinds
    assert shot.data["inspector.formula"][0].startswith("I = ka·Ia·Od")
    # the observer 12 from the scene's centre, at yaw 200°, pitch 30° (up = y: e₁ = z, e₂ = x)
    view = shot.data["view"].astype(np.float64)
    eye = -view[:3, :3].T @ view[:3, 3]
    yaw, pitch = np.radians(200.0), np.radians(30.0)
    d = np.array([np.cos(pitch) * np.sin(yaw), np.sin(pitch), np.cos(pitch) * np.cos(yaw)])
    assert np.allclose(eye, scene_extent(SCENE, lights=False)[0] + 12.0 * d, atol=1e-5)
    window = shot.data["frame.kinds"] == "window"
    assert np.allclose(shot.data["frame.colors"][window], FRAME_COLOUR["light"])       # the projector theme


def test_the_observer_at_the_eye():
    from viewer.orbit import view_from_eye

    shot = snap_scene(SCENE, Options((800, 450), view="eye"), draw=False)
    assert np.allclose(shot.data["view"], view_from_eye(SCENE.camera).view_matrix())


def test_scale_draws_bigger_text_and_thicker_lines_in_the_same_size(drawn):
    options = Options((800, 450), pixel=(50, 75), pane="scene")
    plain, scaled = snap_scene(SCENE, options), snap_scene(SCENE, dataclasses.replace(options, scale=2.0))
    assert scaled.rgb.shape == plain.rgb.shape == (450, 800, 3)
    # the transmitted rays leaving to the top left (above the legend): as long, twice as thick
    green = np.array([0x00, 0x9E, 0x73])
    ratio = colour_count(scaled.rgb, (0, 0, 330, 240), green) / colour_count(plain.rgb, (0, 0, 330, 240), green)
    assert 1.6 < ratio < 2.6, ratio
    # the tree pane's title bar, and its text, twice as tall
    def title_rows(shot):
        column = shot.rgb[:100, 700].astype(int)         # right of the title text
        return int((np.abs(column - column[4]).max(axis=1) == 0).sum())
    trees = [snap_scene(SCENE, dataclasses.replace(options, pane="tree", scale=s)) for s in (1.0, 2.0)]
    assert 1.8 < title_rows(trees[1]) / title_rows(trees[0]) < 2.2, [title_rows(t) for t in trees]


def test_the_command_writes_one_pane_and_refuses_what_makes_no_sense(tmp_path, capsys, drawn):
    status, err = raytree(capsys, str(tracer.DEFAULT_SCENE), "-o", str(tmp_path), "--size", "640x360", "--scale", "1.5",
                          "--pixel", "100", "150", "--expand", "primary/transmitted", "--pane", "inspector",
                          "--theme", "light")
    assert status == 0, err
    assert check.read_png(tmp_path / "whitted-inspector.png").shape == (360, 640, 3)
    refusals = {
        ("--expand", "0"): "give --pixel I J too",
        ("--pixel", "100", "150", "--expand", "primary/reflected/reflected"): "has no reflected ray: it hits nothing",
        ("--pixel", "100", "150", "--expand", "40"): "has rays 0..",
        ("--view", "1,2,x"): "YAW,PITCH[,DISTANCE]",
        ("--scale", "3", "--size", "640x480"): "at least 320x240 are needed",
        ("--pane", "lesson"): "--pane lesson is for a lesson",
    }
    for args, says in refusals.items():
        status, err = raytree(capsys, str(tracer.DEFAULT_SCENE), "-o", str(tmp_path), *args)
        assert status == 2 and says in err and len(err.strip().splitlines()) == 1, (args, err)
    status, err = raytree(capsys, "07", "-o", str(tmp_path), "--view", "eye")
    assert status == 2 and "each step of lesson 07-shadows sets its own" in err
