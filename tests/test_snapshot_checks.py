"""The snapshot comparisons are alive: each small bug below fails them, for its own reason,
and the same frame taken twice passes them (docs/snapshots.md).

The bugs are put in with monkeypatch or an edited scene, and each frame is compared with a
baseline taken here with the same code as tests/test_snapshots.py: tier 1 (the numbers) on
every machine, tier 2 (the pixels) where the frame is drawn on Mesa llvmpipe.
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib

import numpy as np
import pytest

pytest.importorskip("moderngl")
import tracer  # noqa: E402
from viewer.snapshot import Options, snap_scene  # noqa: E402

import snapshot_check as check  # noqa: E402

OPTIONS = Options((800, 450), pixel=(100, 150))
WHITTED = tomllib.loads(tracer.DEFAULT_SCENE.read_text())


def scene_from(data: dict) -> tracer.Scene:
    return tracer.parse_scene(copy.deepcopy(data), str(tracer.DEFAULT_SCENE))


def take(scene: tracer.Scene, options: Options = OPTIONS):
    return snap_scene(scene, options, draw=check.backend().tier == "pixels")


@pytest.fixture(scope="module")
def baseline():
    return take(scene_from(WHITTED))


def pixel_diff(shot, baseline) -> check.PixelDiff:
    if shot.rgb is None:
        pytest.skip(f"tier 2 is checked on Mesa llvmpipe only ({check.backend().renderer or check.backend().why})")
    return check.compare_pixels(shot.rgb, baseline.rgb, baseline.data["layout"])


def keys(reasons: list[str]) -> set[str]:
    return {r.split(":")[0] for r in reasons}


def test_the_same_frame_taken_again_passes_both_tiers(baseline):
    again = take(scene_from(WHITTED))
    assert check.compare_data(again.data, baseline.data) == []
    if again.rgb is not None:
        assert not check.compare_pixels(again.rgb, baseline.rgb), "the same frame drew different pixels"
        assert np.array_equal(again.rgb, baseline.rgb)            # measured: exactly equal


def test_a_removed_ray_segment_fails(monkeypatch, baseline):
    """One reflected segment fewer in the 3D pane: the rays layer counts one segment less,
    and the pixels differ in the scene pane only."""
    from viewer.overlay import TreeSegments

    original = TreeSegments.lines

    def one_fewer(self, *args, **kwargs):
        lines = original(self, *args, **kwargs)
        first = lines.kinds.index("reflected")
        return lines.select(np.arange(len(lines)) != first)
    monkeypatch.setattr(TreeSegments, "lines", one_fewer)
    shot = take(scene_from(WHITTED))
    reasons = check.compare_data(shot.data, baseline.data)
    assert keys(reasons) and all(k.startswith("rays.") for k in keys(reasons)), reasons
    assert any("-1 'reflected'" in r for r in reasons if r.startswith("rays.kinds")), reasons
    diff = pixel_diff(shot, baseline)
    assert diff.count > 20 and diff.panes["scene"] == diff.count, diff.reason()


def test_an_object_moved_by_two_pixels_fails(baseline):
    """The glass ball moved along u by what is 2 pixels of the traced image (320 wide) at
    its depth: the image and the tree change, and the pixels of both the image pane and the
    3D pane."""
    scene = scene_from(WHITTED)
    cam = scene.camera
    ball = next(k for k, o in enumerate(WHITTED["object"]) if o.get("name") == "glass ball")
    centre = np.array(WHITTED["object"][ball]["center"])
    du, _ = cam.pixel_step(scene.image.width, scene.image.height)
    depth = float(np.dot(centre - cam.eye_world, cam.n))               # along n, from the eye
    shift = 2 * du * depth / abs(cam.eye[2])                            # similar triangles
    moved = copy.deepcopy(WHITTED)
    moved["object"][ball]["center"] = (centre + shift * np.asarray(cam.u)).tolist()
    shot = take(scene_from(moved))
    reasons = check.compare_data(shot.data, baseline.data)
    assert {"image.u8", "image.rows", "image.cols", "tree.ray_color"} <= keys(reasons), reasons
    diff = pixel_diff(shot, baseline)
    assert diff.panes["image"] > 50 and diff.panes["scene"] > 10, diff.reason()


def test_a_changed_material_colour_fails(baseline):
    """The floor's yellow checker colour, green 0.85 → 0.87: every yellow square of the image
    and the 3D preview changes by a few 8-bit steps."""
    changed = copy.deepcopy(WHITTED)
    changed["material"]["floor"]["checker"]["color2"] = [0.95, 0.87, 0.1]
    shot = take(scene_from(changed))
    reasons = check.compare_data(shot.data, baseline.data)
    assert {"image.u8", "image.rows", "image.cols"} <= keys(reasons), reasons
    assert not any(k.startswith(("rays.", "frame.", "labels.")) for k in keys(reasons)), reasons
    diff = pixel_diff(shot, baseline)
    assert diff.panes["image"] > 1000 and diff.panes["scene"] > 1000, diff.reason()


def test_a_missing_glyph_fails(monkeypatch, tmp_path, baseline):
    """The font without its arrow → (the inspector's "primary → glass ball"): the numbers
    are the same, the pixels differ in the inspector only."""
    from fontTools.ttLib import TTFont

    from viewer import fonts

    font = TTFont(fonts.REGULAR)
    for table in font["cmap"].tables:
        table.cmap.pop(0x2192, None)
    font.save(tmp_path / "no-arrow.ttf")
    monkeypatch.setattr(fonts, "REGULAR", tmp_path / "no-arrow.ttf")
    shot = take(scene_from(WHITTED))
    assert check.compare_data(shot.data, baseline.data) == []
    diff = pixel_diff(shot, baseline)
    assert diff.count > 10 and diff.panes["inspector"] == diff.count, diff.reason()


def test_no_figure_of_the_clock_reaches_the_frame(monkeypatch, baseline):
    """A tracer reported ten times faster draws the same snapshot; the viewer's own frame
    (timing on) would show it: the control that the figure is really hidden."""
    from tracer.progressive import ProgressiveRenderer

    real = ProgressiveRenderer.progress

    def faster(self):
        p = real.fget(self)
        return dataclasses.replace(p, rays_per_second=10 * p.rays_per_second + 1e6, seconds_elapsed=999.0)
    monkeypatch.setattr(ProgressiveRenderer, "progress", property(faster))
    shot = take(scene_from(WHITTED))
    assert check.compare_data(shot.data, baseline.data) == []
    assert not pixel_diff(shot, baseline)
    from viewer import panels

    progress_line = panels.progress_line
    monkeypatch.setattr(panels, "progress_line", lambda state, timing=True: progress_line(state, True))
    timed = pixel_diff(take(scene_from(WHITTED)), baseline)
    assert timed.count > 20 and timed.panes["image"] == timed.count, timed.reason()    # "10.6 Mrays/s"


def test_a_failure_writes_actual_golden_and_diff_side_by_side(tmp_path):
    golden = np.zeros((40, 60, 3), np.uint8)
    actual = golden.copy()
    actual[10:12, 20:25] = 200
    diff = check.compare_pixels(actual, golden, [(0, 0, 30, 40), (30, 0, 30, 40), (0, 0, 0, 0), (0, 0, 0, 0),
                                                 (0, 0, 0, 0)])
    assert diff.count == 10 and diff.box == (20, 10, 24, 11) and diff.panes["scene"] == 10
    written = check.write_failure("case", actual, golden, tmp_path)
    assert [p.name for p in written] == ["case.actual.png", "case.golden.png", "case.diff.png", "case.side-by-side.png"]
    side = check.read_png(tmp_path / "case.side-by-side.png")
    assert side.shape == (40, 3 * 60 + 16, 3)
    assert (check.read_png(tmp_path / "case.diff.png")[10, 20] == (255, 0, 255)).all()


def test_the_number_tolerances_are_tight():
    base = {"x": np.array([1.0, 2.0]), "image.u8": np.full((2, 2, 3), 100, np.uint8), "kinds": np.array(["a", "b"])}
    near = {"x": np.array([1.0 + 5e-10, 2.0]), "image.u8": base["image.u8"] + 1, "kinds": np.array(["a", "b"])}
    assert check.compare_data(near, base) == []
    far = {"x": np.array([1.0 + 1e-8, 2.0]), "image.u8": base["image.u8"] + 2, "kinds": np.array(["a"])}
    assert keys(check.compare_data(far, base)) == {"x", "image.u8", "kinds"}


def test_the_smoke_check_refuses_a_blank_frame_and_a_frame_without_its_tree():
    rng = np.random.default_rng(1)
    frame = rng.integers(0, 256, (450, 800, 3), dtype=np.uint8)
    assert check.smoke(frame, (800, 450)) == []
    assert "blank" in check.smoke(np.full_like(frame, 30), (800, 450))[0]
    assert "800x450" in check.smoke(frame[:400], (800, 450))[0]
    scene_pane = (0, 0, 300, 300)
    assert "ray tree" in check.smoke(frame, (800, 450), frame.copy(), scene_pane)[0]
    with_tree = frame.copy()
    with_tree[100:120, 0:300] = frame[100:120, 0:300] ^ 0x80
    assert check.smoke(with_tree, (800, 450), frame, scene_pane) == []
