"""The viewer's state without GL: edits, refusals, undo/redo, selection, reload on change."""

import dataclasses
import time

import numpy as np
import pytest

import tracer
from viewer.app import Viewer
from viewer.panels import _with_camera
from viewer.picking import step_pixel


@pytest.fixture
def viewer(whitted):
    v = Viewer(whitted.with_settings(width=64, height=48))
    yield v
    v.close()


def test_a_degenerate_camera_keeps_the_last_valid_view_and_says_why(viewer):
    before = viewer.scene
    viewer.edit(lambda s: _with_camera(s, up=tuple(s.camera.n)))      # up ∥ n
    assert viewer.scene is before
    assert "parallel" in viewer.message and "up" in viewer.message
    viewer.edit(lambda s: _with_camera(s, vrp=(0.0, 1.5, 3.0)))
    assert viewer.message == "" and viewer.scene.camera.vrp == (0.0, 1.5, 3.0)


def test_only_what_an_edit_touches_is_rebuilt(viewer):
    viewer._geometry_dirty = viewer._frame_dirty = False
    viewer.edit(lambda s: s.with_settings(max_depth=2))
    assert not viewer._geometry_dirty and not viewer._frame_dirty      # no mesh, no frame lines
    viewer.edit(lambda s: _with_camera(s, vrp=(0.0, 1.2, 3.0)))
    assert not viewer._geometry_dirty and viewer._frame_dirty
    viewer._frame_dirty = False
    viewer.edit(lambda s: dataclasses.replace(s, lights=s.lights[:1]))
    assert viewer._geometry_dirty and viewer._frame_dirty


def test_undo_and_redo_walk_the_edits(viewer):
    first = viewer.scene
    viewer.edit(lambda s: s.with_settings(max_depth=2))
    time.sleep(0.45)                                    # two separate edits, not one drag
    viewer.edit(lambda s: s.with_settings(max_depth=1))
    viewer.undo()
    assert viewer.scene.render.max_depth == 2
    viewer.undo()
    assert viewer.scene is first
    viewer.redo()
    assert viewer.scene.render.max_depth == 2


def test_a_dragged_slider_is_one_undo_step(viewer):
    first = viewer.scene
    for depth in (4, 3, 2, 1):                          # edits within a fraction of a second
        viewer.edit(lambda s, depth=depth: s.with_settings(max_depth=depth))
    assert viewer.scene.render.max_depth == 1
    viewer.undo()
    assert viewer.scene is first


def test_selecting_a_pixel_traces_its_tree_and_edits_retrace_it(viewer):
    viewer.select_pixel((20, 30))
    assert viewer.tree.pixel == (20, 30) and viewer.rays[0].kind == "primary"
    image = tracer.render(viewer.scene).image
    np.testing.assert_allclose(viewer.tree.color, image[30, 20], atol=1e-9)
    viewer.edit(lambda s: s.with_settings(max_depth=0))
    assert all(r.depth == 0 for r in viewer.rays)
    viewer.edit(lambda s: s.with_settings(width=10, height=8))         # the pixel is kept inside
    assert viewer.pixel == (9, 7)


def test_arrow_keys_step_and_stop_at_the_edges():
    assert step_pixel(0, 0, "left", 5, 4) == (0, 0)
    assert step_pixel(0, 0, "right", 5, 4) == (1, 0)
    assert step_pixel(4, 3, "down", 5, 4) == (4, 3)
    assert step_pixel(2, 2, "up", 5, 4) == (2, 1)


def test_the_image_converges_to_the_render(viewer):
    assert viewer.progressive.wait(60)
    np.testing.assert_array_equal(viewer.progressive.image, tracer.render(viewer.scene).image)


def test_the_scene_reloads_when_its_file_changes(tmp_path, whitted):
    path = tmp_path / "scene.toml"
    text = tracer.DEFAULT_SCENE.read_text()
    path.write_text(text)
    v = Viewer(tracer.load_scene(path))
    try:
        path.write_text(text.replace("max_depth  = 5", "max_depth  = 2"))
        future = time.time() + 5
        import os
        os.utime(path, (future, future))
        v._watch_checked = 0.0
        v.reload_if_changed()
        assert v.scene.render.max_depth == 2
        path.write_text("[[object]]\nshape = 'sphere'\nradius = -1\n")
        os.utime(path, (future + 5, future + 5))
        v._watch_checked = 0.0
        v.reload_if_changed()                                          # a broken file: keep the scene, say why
        assert v.scene.render.max_depth == 2 and "radius must be > 0" in v.message
    finally:
        v.close()
