"""Every way into the viewer passes the scene file's checks: an edit in a panel, a scene
set by a script, a session file. A refusal keeps the last valid state and says why, in
the loader's words (issue 13, "what broke" 1 and 2)."""

import math

import numpy as np
import pytest

import tracer
from tracer.writer import scene_to_dict
from viewer.state import ViewerState


@pytest.fixture
def state(whitted):
    s = ViewerState(whitted.with_settings(width=64, height=48))
    assert s.wait_idle(120)
    yield s
    s.close()


def file_message(scene, table, key, value):
    """What the loader says about a scene file holding ``value`` at ``table``'s ``key``."""
    data = scene_to_dict(scene)
    (data[table] if not isinstance(table, tuple) else data[table[0]][table[1]])[key] = value
    with pytest.raises(tracer.SceneError) as refused:
        tracer.parse_scene(data, "edit")
    return str(refused.value)


BAD_EDITS = [   # (what the issue typed, the state method and its arguments, the scene-file table)
    ("VRP x typed as 1e308 (inf in a float field)", "set_camera", {"vrp": (math.inf, 1.0, 3.0)}, "camera"),
    ("nan for VRP z", "set_camera", {"vrp": (0.0, 1.0, math.nan)}, "camera"),
    ("wl > wr", "set_camera", {"window": (1.0, -1.0, -0.75, 0.75)}, "camera"),
    ("wl = wr", "set_camera", {"window": (1.0, 1.0, -0.75, 0.75)}, "camera"),
    ("nan in the eye", "set_camera", {"eye": (0.0, math.nan, -7.0)}, "camera"),
    ("zero vpn", "set_camera", {"vpn": (0.0, 0.0, 0.0)}, "camera"),
    ("ior 0", "set_material", {"ior": 0.0}, ("material", "glass")),
    ("ior -1", "set_material", {"ior": -1.0}, ("material", "glass")),
    ("nan shininess", "set_material", {"shininess": math.nan}, ("material", "glass")),
    ("negative ka", "set_material", {"ka": -0.5}, ("material", "glass")),
    ("width 0", "set_render", {"width": 0}, "image"),
    ("samples 5", "set_render", {"samples_per_pixel": 5}, "render"),
    ("negative min_contribution", "set_render", {"min_contribution": -1.0}, "render"),
]


@pytest.mark.parametrize("what, method, changes, table", BAD_EDITS, ids=[b[0] for b in BAD_EDITS])
def test_an_edit_a_scene_file_would_refuse_is_refused_with_the_same_message(state, what, method, changes, table):
    before, image = state.scene, state.progressive.version
    args = ("glass",) if method == "set_material" else ()
    assert not getattr(state, method)(*args, **changes)
    assert state.scene is before and not state.can_undo            # the last valid scene stays
    (key, value), = changes.items()
    assert state.message == file_message(before, table, key, list(value) if isinstance(value, tuple) else value)
    assert state.message.startswith("edit: ")


def test_a_nan_light_position_is_refused_and_the_image_stays_finite(state):
    assert state.wait_image(60)
    assert not state.set_light(0, position=(math.nan, 7.0, -2.0))
    assert "light 0: position must be a finite number, got nan" in state.message
    assert state.wait_image(60) and np.isfinite(state.progressive.image).all()
    assert np.isfinite(state.orbit.view_matrix()).all()


def test_up_parallel_to_n_is_refused_as_in_a_file(state):
    n = tuple(state.scene.camera.n)
    assert not state.set_camera(up=n)
    assert state.message == file_message(state.scene, "camera", "up", list(n))
    assert "parallel" in state.message


def test_a_valid_edit_after_a_refusal_is_taken_and_clears_the_message(state):
    assert not state.set_camera(vrp=(0.0, math.nan, 3.0))
    assert state.set_camera(vrp=(0.0, 1.5, 3.0))
    assert state.message == "" and state.scene.camera.vrp == (0.0, 1.5, 3.0)


def test_an_edit_keeps_what_it_did_not_touch(state):
    before = state.scene
    state.set_camera(vrp=(0.0, 1.5, 3.0))
    assert state.scene.objects is before.objects and state.scene.materials is before.materials
    assert state.scene.render is before.render and state.scene.image is before.image
    state.set_material("glass", ior=1.33)
    assert state.scene.materials["glass"].ior == 1.33
    assert state.scene.materials["mirror"] is before.materials["mirror"]


def test_a_script_s_scene_is_checked_too(state, whitted):
    import dataclasses
    bad = dataclasses.replace(whitted, camera=dataclasses.replace(whitted.camera, vrp=(math.nan, 0.0, 0.0)))
    before = state.scene
    assert not state.set_scene(bad)
    assert state.scene is before and "vrp must be a finite number, got nan" in state.message


def test_the_loader_s_size_and_work_limits_apply_to_edits(state):
    """Width 100000 took 5.2 GB in 18 s. The viewer asks the loader: whatever limit the
    loader sets on a file's image size applies to an edit, with the loader's message."""
    data = scene_to_dict(state.scene)
    data["image"]["width"] = 100_000
    try:
        tracer.parse_scene(data, "edit")
    except tracer.SceneError as refused:
        assert not state.set_render(width=100_000)
        assert state.message == str(refused) and state.scene.image.width == 64
    else:
        pytest.xfail("this tracer's loader has no image-size limit yet (issue 11 adds them); "
                     "the viewer refuses what the loader refuses")
