"""The viewer's state with no GL context: edits and refusals, undo/redo, the selection and
its ray tree traced on the worker, revisions, sessions, reload on change."""

import dataclasses
import os
import subprocess
import sys
import time

from pathlib import Path

import numpy as np
import pytest

import tracer
from viewer.edits import with_camera
from viewer.history import History
from viewer.picking import step_pixel
from viewer.state import ViewerState

from conftest import HeldTrace


@pytest.fixture
def state(whitted):
    s = ViewerState(whitted.with_settings(width=64, height=48))
    assert s.wait_idle(120)                  # the ray-tree kernel is loaded (compiled) first
    yield s
    s.close()


@pytest.fixture
def held(monkeypatch):
    """``held(*pixels)`` puts a HeldTrace holding those pixels in the viewer's jobs."""
    def install(*hold):
        trace = HeldTrace(hold)
        monkeypatch.setattr("viewer.jobs.trace_pixel", trace)
        return trace
    return install


def revisions(s):
    return s.geometry_revision, s.frame_revision, s.lines_revision


def test_importing_the_state_loads_no_gl_window_or_gui():
    code = ("import sys, viewer.state; "
            "print(sorted(m for m in ('moderngl', 'glfw', 'imgui_bundle') if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]"


# ---- edits, refusals, undo ---------------------------------------------------------------

def test_a_degenerate_camera_keeps_the_last_valid_view_and_says_why(state):
    before, marks = state.scene, revisions(state)
    assert not state.set_camera(up=tuple(state.scene.camera.n))       # up ∥ n
    assert state.scene is before and revisions(state) == marks and not state.can_undo
    assert "parallel" in state.message and "up" in state.message
    assert state.set_camera(vrp=(0.0, 1.5, 3.0))
    assert state.message == "" and state.scene.camera.vrp == (0.0, 1.5, 3.0)


def test_a_refused_setting_keeps_the_scene_and_names_the_key(state):
    before = state.scene
    assert not state.set_render(width=0)
    assert state.scene is before and "width" in state.message
    assert not state.edit(lambda s: with_camera(s, vpn=(0.0, 0.0, 0.0)))
    assert state.scene is before and "vpn must not be the zero vector" in state.message   # the loader's words


def test_undo_and_redo_walk_the_edits(state):
    first = state.scene
    state.set_render(max_depth=2)
    state.set_render(max_depth=1)                  # no gesture: two separate steps, however fast
    state.undo()
    assert state.scene.render.max_depth == 2
    state.undo()
    assert state.scene is first and not state.can_undo
    state.redo()
    assert state.scene.render.max_depth == 2 and state.can_redo
    state.set_render(max_depth=3)                  # a new edit forgets the redo steps
    assert not state.can_redo


def test_a_dragged_slider_is_one_undo_step(state):
    first = state.scene
    for depth in (4, 3, 2, 1):                     # one gesture, edits a fraction of a second apart
        state.set_render("max_depth", max_depth=depth)
    state.set_render("min_contribution", min_contribution=0.1)     # another slider: another step
    state.undo()
    assert state.scene.render.max_depth == 1
    state.undo()
    assert state.scene is first


def test_history_merges_only_within_the_pause_and_keeps_its_cap():
    now = [0.0]
    h = History(limit=3, merge_seconds=0.4, clock=lambda: now[0])
    for k, t in enumerate((0.0, 0.3, 0.6, 1.5)):   # 1.5 comes after a pause: a new drag
        now[0] = t
        h.remember(f"scene {k}", "slider")
    assert h.undo_stack == ["scene 0", "scene 3"]
    for k in range(4, 9):
        h.remember(f"scene {k}")
    assert h.undo_stack == ["scene 6", "scene 7", "scene 8"]


def test_reset_all_returns_to_the_scene_as_opened(state):
    first = state.scene
    state.set_render(max_depth=1)
    state.set_camera(vrp=(0.0, 1.5, 3.0))
    state.select_pixel((3, 4))
    state.rotate_view(200, 0)
    state.reset_all()
    assert state.scene is first and state.pixel is None and state.tree is None
    assert state.orbit.yaw == pytest.approx(215.0)
    state.undo()                                    # reset all is one undo step
    assert state.scene.camera.vrp == (0.0, 1.5, 3.0)


# ---- revisions ---------------------------------------------------------------------------

def test_revisions_go_up_when_and_only_when_their_part_changes(state):
    g, f, l = revisions(state)
    state.set_render(max_depth=2)
    assert revisions(state) == (g, f, l)           # no mesh, no frame; no tree to redraw
    state.set_camera(vrp=(0.0, 1.2, 3.0))
    assert revisions(state) == (g, f + 1, l)
    state.edit(lambda s: dataclasses.replace(s, lights=s.lights[:1]))
    assert revisions(state) == (g + 1, f + 2, l)
    state.set_theme("light")
    state.set_theme("light")
    assert revisions(state) == (g + 1, f + 3, l + 1)


def test_what_is_shown_moves_the_lines_revision_once_per_real_change(state):
    state.select_pixel((20, 30))
    assert state.wait_idle(30)
    lines = state.lines_revision
    state.set_visible("shadow", False)
    state.set_visible("shadow", False)
    state.set_min_weight(0.1)
    state.set_min_weight(0.1)
    state.hover_ray(1)
    state.hover_ray(1)
    state.select_ray(1)                            # the highlight is still ray 1 (hovered)
    assert state.lines_revision == lines + 3
    assert "shadow" not in state.ray_lines().kinds
    with pytest.raises(ValueError, match="'primary'"):
        state.set_visible("sparkle", True)
    with pytest.raises(ValueError, match="not in the tree"):
        state.select_ray(len(state.rays))


# ---- the selection, traced on the worker -------------------------------------------------

def test_a_selected_pixel_s_tree_arrives_from_the_worker(state, held):
    trace = held()
    state.select_pixel((20, 30))
    assert state.tree is None and state.tracing    # nothing traced in the caller
    lines = state.lines_revision
    assert state.wait_idle(30)
    assert not state.tracing and state.lines_revision == lines + 1
    assert state.tree.pixel == (20, 30) and state.rays[0].kind == "primary"
    assert trace.calls == [(20, 30)] and "MainThread" not in trace.threads
    np.testing.assert_allclose(state.tree.color, tracer.render(state.scene).image[30, 20], atol=1e-9)


def test_edits_retrace_the_pixel_and_keep_it_inside_the_image(state):
    state.select_pixel((60, 40))
    state.set_render(max_depth=0)
    assert state.wait_idle(30)
    assert state.rays and all(r.depth == 0 for r in state.rays)
    state.set_render(width=10, height=8)
    assert state.pixel == (9, 7) and state.wait_idle(30) and state.tree.pixel == (9, 7)
    with pytest.raises(ValueError, match="outside the 10x8 image"):
        state.select_pixel((10, 0))


def test_a_superseded_request_s_answer_is_dropped(state, held):
    trace = held((1, 1), (2, 2))
    state.select_pixel((1, 1))
    trace.wait_entered((1, 1))
    state.select_pixel((2, 2))                     # while (1, 1) is being traced
    trace.release((1, 1))
    trace.wait_entered((2, 2))                     # (1, 1)'s answer is in by now
    lines = state.lines_revision
    state.poll()
    assert state.tree is None and state.tracing and state.dropped == 1
    assert state.lines_revision == lines           # nothing new to draw
    trace.release((2, 2))
    assert state.wait_idle(30)
    assert state.tree.pixel == (2, 2) and state.dropped == 1


def test_a_burst_of_selections_traces_the_one_in_flight_and_the_newest(state, held):
    trace = held((0, 0))
    state.select_pixel((0, 0))
    trace.wait_entered((0, 0))
    for k in range(100):                           # arrow keys held down: only the newest pixel counts
        state.step_pixel("right" if k < 60 else "down")
    newest = (60, 40)
    assert state.pixel == newest
    trace.release((0, 0))
    assert state.wait_idle(30)
    assert trace.calls == [(0, 0), newest] and state.tree.pixel == newest


def test_clearing_the_selection_drops_the_tree_on_its_way(state, held):
    trace = held((5, 5))
    state.select_pixel((5, 5))
    trace.wait_entered((5, 5))
    state.escape()
    assert state.pixel is None and not state.tracing
    trace.release((5, 5))
    assert state.wait_idle(30)
    assert state.tree is None and state.dropped == 1


def test_a_failed_trace_says_why_and_stops_tracing(state, monkeypatch):
    def broken(scene, i, j, **kwargs):
        raise RuntimeError("kernel on fire")
    monkeypatch.setattr("viewer.jobs.trace_pixel", broken)
    state.select_pixel((1, 2))
    assert state.wait_idle(30)
    assert not state.tracing and state.tree is None and "kernel on fire" in state.message


def test_row_and_column_rays_are_traced_off_the_frame(state, held):
    trace = held()
    state.select_pixel((10, 20))
    state.set_line_mode("row")
    assert "primary-row" not in state.ray_lines().kinds          # not traced in the caller
    assert state.wait_idle(30)
    assert "MainThread" not in trace.threads
    row = state.ray_lines().select([k == "primary-row" for k in state.ray_lines().kinds])
    assert len(row) == 64                                        # every pixel of the 64-wide row
    np.testing.assert_allclose(row.starts, np.broadcast_to(state.scene.camera.eye_world, (64, 3)), atol=1e-12)
    assert sorted(trace.calls) == sorted([(10, 20)] + [(i, 20) for i in range(64)])   # the tree, the row
    before = len(trace.calls)
    state.step_pixel("right")                                    # along the row: the same rays
    assert state.wait_idle(30)
    assert trace.calls[before:] == [(11, 20)]
    state.set_line_mode("column")
    assert state.wait_idle(30)
    kinds = state.ray_lines().kinds
    assert kinds.count("primary-row") == 48
    state.set_line_mode("pixel")
    assert "primary-row" not in state.ray_lines().kinds


def test_escape_closes_the_help_first_then_clears_the_selection(state):
    state.select_pixel((4, 4))
    state.toggle_help()
    state.escape()
    assert not state.show_help and state.pixel == (4, 4)
    state.escape()
    assert state.pixel is None


# ---- the image, sessions, the scene file -------------------------------------------------

def test_the_image_converges_to_the_render(state):
    assert state.wait_image(60)
    np.testing.assert_array_equal(state.progressive.image, tracer.render(state.scene).image)


def test_a_session_round_trip_brings_back_scene_pixel_and_view(state, whitted, tmp_path):
    state.set_render(max_depth=2)
    state.set_camera(vrp=(0.0, 1.5, 3.0))
    state.select_pixel((7, 9))
    state.rotate_view(40, 10)
    state.zoom_view(2)
    path = state.save_session(tmp_path / "s.json")
    assert str(path.resolve()) in state.status
    other = ViewerState(whitted)
    try:
        other.open_session(path)
        assert other.message == "" and other.scene.render.max_depth == 2
        assert other.scene.camera.vrp == (0.0, 1.5, 3.0) and other.scene.image == state.scene.image
        assert other.pixel == (7, 9) and other.wait_idle(30) and other.tree.pixel == (7, 9)
        np.testing.assert_allclose(other.tree.color, tracer.trace_pixel(state.scene, 7, 9).color, atol=1e-12)
        for key in ("yaw", "pitch", "distance"):
            assert getattr(other.orbit, key) == pytest.approx(getattr(state.orbit, key))
        np.testing.assert_allclose(other.orbit.target, state.orbit.target)
        before = other.scene
        (tmp_path / "bad.json").write_text("{}")
        other.open_path(tmp_path / "bad.json")
        assert other.scene is before and "not a raytree session" in other.message
    finally:
        other.close()


def test_the_scene_reloads_when_its_file_changes(tmp_path):
    path = tmp_path / "scene.toml"
    text = tracer.DEFAULT_SCENE.read_text()
    path.write_text(text)
    s = ViewerState(tracer.load_scene(path))
    try:
        s.reload_if_changed()
        assert s.scene.render.max_depth == 5                        # unchanged: nothing reloaded
        path.write_text(text.replace("max_depth  = 5", "max_depth  = 2"))
        future = time.time() + 5
        os.utime(path, (future, future))
        s.reload_if_changed()
        assert s.scene.render.max_depth == 2 and s.initial_scene is s.scene
        path.write_text("[[object]]\nshape = 'sphere'\nradius = -1\n")
        os.utime(path, (future + 5, future + 5))
        s.reload_if_changed()                                        # a broken file: keep the scene, say why
        assert s.scene.render.max_depth == 2 and "radius must be > 0" in s.message
    finally:
        s.close()


def test_arrow_keys_step_and_stop_at_the_edges():
    assert step_pixel(0, 0, "left", 5, 4) == (0, 0)
    assert step_pixel(0, 0, "right", 5, 4) == (1, 0)
    assert step_pixel(4, 3, "down", 5, 4) == (4, 3)
    assert step_pixel(2, 2, "up", 5, 4) == (2, 1)


def test_projector_mode_is_one_switch_and_gives_back_what_it_found():
    state = ViewerState(tracer.load_scene().with_settings(width=32, height=24))
    try:
        state.larger_text()
        before = (state.theme, state.font_scale, state.line_scale)
        lines = state.lines_revision
        state.set_projector(True)
        assert (state.theme, state.line_scale) == ("light", 2.0) and state.font_scale >= 1.5
        assert state.lines_revision > lines                      # the rays are drawn again, thicker
        state.set_projector(False)
        assert (state.theme, state.font_scale, state.line_scale) == before
        state.toggle_scene_only()
        assert state.scene_only
    finally:
        state.close()


def test_the_layout_follows_the_text_size_and_can_give_the_3d_pane_the_window():
    from viewer.app import layout_for
    from viewer.docking import SPLITTER

    plain, large = layout_for(1600, 900), layout_for(1600, 900, text_scale=1.5)
    assert large.controls[2] > plain.controls[2] and large.controls[2] <= 0.45 * 1600
    # the three side by side fill the width, less the two splitters between them
    assert large.scene[0] + large.scene[2] + large.image[2] + large.controls[2] + 2 * SPLITTER == 1600
    only = layout_for(1600, 900, scene_only=True)
    assert only.scene[2] == 1600 and only.scene[1] + only.scene[3] == 900 and only.image[2] == 0


def test_an_edit_of_the_other_tables_keeps_the_objects_and_still_checks_everything():
    """A slider on the knot scene (96k triangles) does not write the mesh out and read it
    back: the edited scene holds the very same objects, its warnings are the loader's for
    the edited scene, and a refusal names the key as before."""
    from tracer.table import SceneError
    from viewer.edits import with_camera, with_light, with_material, with_settings

    knot = tracer.load_scene(Path(tracer.DEFAULT_SCENE).parent / "knot.toml")
    name = next(iter(knot.materials))
    for edited in (with_material(knot, name, kd=0.3), with_camera(knot, eye=(0.0, 0.0, -6.0)),
                   with_light(knot, 0, position=(1.0, 5.0, 2.0)), with_settings(knot, max_depth=2)):
        assert edited.objects is knot.objects
        assert all(w.startswith("edit: ") for w in edited.warnings)
    assert with_material(knot, name, kd=0.3).materials[name].kd == 0.3
    bright = with_material(knot, name, ka=0.9, kd=0.9)     # the loader's surprises, on the edited scene
    assert any("gives back more light than it receives" in w for w in bright.warnings)
    with pytest.raises(SceneError, match=r"^edit: \[camera\]: window must have wl < wr"):
        with_camera(knot, window=(1.0, -1.0, -0.75, 0.75))


def test_checked_objects_must_still_name_a_defined_material_with_the_loader_s_words():
    from tracer.loader import parse_scene
    from tracer.table import SceneError
    from tracer.writer import scene_to_dict

    scene = tracer.load_scene()
    name = scene.objects[0].material
    messages = []
    for tables, objects in ((scene_to_dict(scene, objects=False), scene.objects), (scene_to_dict(scene), None)):
        del tables["material"][name]
        with pytest.raises(SceneError) as caught:
            parse_scene(tables, "s.toml", objects)
        messages.append(str(caught.value))
    assert messages[0] == messages[1] and f"material names no material '{name}'" in messages[0]
